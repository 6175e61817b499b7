"""Checks shared by every test module."""

import resource

import pytest

from reduced_model.dynamics.reduction_cache import CACHE_ENVIRONMENT


@pytest.fixture(autouse=True, scope="session")
def reduction_store(tmp_path_factory):
    """The reduced solver's store of reductions (reduced_model.dynamics.reduction_cache) in a
    directory of the test session's own, never the user's: the tests' runs of one velum share it
    (the stored path is the production one) and leave nothing behind."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENVIRONMENT, str(tmp_path_factory.mktemp("reductions")))
        yield


@pytest.fixture(autouse=True, scope="module")
def stack_limit_kept():
    """No module may leave the process's stack limit changed: programs the later tests start
    (Snakemake jobs) inherit it, and an unlimited one crashed OpenBLAS in them
    (reduced_model.fem.mesh.gmsh_session)."""
    before = resource.getrlimit(resource.RLIMIT_STACK)
    yield
    assert resource.getrlimit(resource.RLIMIT_STACK) == before


def pytest_collection_modifyitems(config, items):
    """Mark ``cfd`` every test that needs OpenFOAM (those skipped without it: the skip's reason
    names OpenFOAM), so that ``make check`` (``-m "not cfd and not slow"``) leaves them out."""
    for item in items:
        if any("OpenFOAM" in str(mark.kwargs.get("reason", ""))
               for mark in item.iter_markers("skipif")):
            item.add_marker(pytest.mark.cfd)
