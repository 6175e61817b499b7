"""Checks shared by every test module."""

import resource

import pytest


@pytest.fixture(autouse=True, scope="module")
def stack_limit_kept():
    """No module may leave the process's stack limit changed: programs the later tests start
    (Snakemake jobs) inherit it, and an unlimited one crashed OpenBLAS in them
    (reduced_model.fem.mesh.gmsh_session)."""
    before = resource.getrlimit(resource.RLIMIT_STACK)
    yield
    assert resource.getrlimit(resource.RLIMIT_STACK) == before
