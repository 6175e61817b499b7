"""The store of reductions (reduced_model.dynamics.reduction_cache): a stored reduction is the
computed one bit for bit, any change of its inputs misses, a broken or unwritable store is no
error, and a run that finds its reduction gives the same series."""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from reduced_model.dynamics import reduction_cache as store
from reduced_model.io.case import load_case
from reduced_model.dynamics.reduction import craig_bampton
from reduced_model.runner import run_case
from test_reduction import chain

#: A cutoff of the 40-mass chain (unit masses and springs) that keeps its lowest few
#: fixed-interface modes (test_reduction.py).
CUTOFF_HZ = 0.2
N = 40


def inputs(stiffness: float = 1.0):
    M, K = chain(N, stiffness)
    return M, 0.01 * K, K, np.array([N - 1]), np.ones(N, bool)


def same(a, b) -> bool:
    return all(np.array_equal(getattr(a, k), getattr(b, k)) for k in
               ("M", "D", "K", "basis", "boundary", "mode_frequencies_hz")) and \
        a.first_dropped_hz == b.first_dropped_hz and a.cutoff_hz == b.cutoff_hz


def test_a_stored_reduction_is_the_computed_one_bit_for_bit(tmp_path):
    computed = craig_bampton(*inputs(), CUTOFF_HZ)
    first = store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    second = store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    assert not first.from_cache and second.from_cache
    assert same(computed, first) and same(computed, second)
    assert len(list(tmp_path.glob("cb-*"))) == 1


@pytest.mark.parametrize("change", ["cutoff", "stiffness", "boundary", "mass"])
def test_any_change_of_the_inputs_misses(tmp_path, change):
    store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    M, D, K, boundary, moving = inputs(1.0 + 1e-15 if change == "stiffness" else 1.0)
    cutoff = CUTOFF_HZ * (1 + 1e-12) if change == "cutoff" else CUTOFF_HZ
    if change == "boundary":
        boundary = np.array([N - 2])
    if change == "mass":
        M = M.tolil()
        M[3, 3] = 1.0 + 2.0**-50  # one ulp-scale change in one entry
        M = M.tocsr()
    again = store.cached_craig_bampton(M, D, K, boundary, moving, cutoff, directory=tmp_path)
    assert not again.from_cache
    assert same(again, craig_bampton(M, D, K, boundary, moving, cutoff))
    assert len(list(tmp_path.glob("cb-*"))) == 2


@pytest.mark.parametrize("name", ["reduction.py", "factor_solve.py", "block_product.py",
                                  "factorization.py"])
def test_the_key_follows_the_reduction_code(monkeypatch, tmp_path, name):
    """A change to the reduction, its factorization or its block solves is another key."""
    key = store.reduction_key(*inputs(), CUTOFF_HZ)
    source = tmp_path / name
    source.write_text("# another version\n")
    sources = [str(source) if Path(s).name == name else s for s in store.REDUCTION_SOURCES]
    assert sources != list(store.REDUCTION_SOURCES)
    monkeypatch.setattr(store, "REDUCTION_SOURCES", tuple(sources))
    assert store.reduction_key(*inputs(), CUTOFF_HZ) != key


@pytest.mark.parametrize("name", ["timeint.py", "step_kernel.py"])
def test_a_level_s_file_follows_the_code_of_its_inverse(monkeypatch, tmp_path, name):
    """A change to the level's matrix or inverse (dense_inverse, its mirror) is another file
    of the level, so an inverse kept by other code is not read."""
    coefficients = (1e-3, 0.1, 0.2)
    before = store.LevelStore.name(coefficients)
    source = tmp_path / name
    source.write_text("# another version\n")
    sources = [str(source) if Path(s).name == name else s for s in store.LEVEL_SOURCES]
    assert sources != list(store.LEVEL_SOURCES)
    monkeypatch.setattr(store, "LEVEL_SOURCES", tuple(sources))
    assert store.LevelStore.name(coefficients) != before


def test_a_broken_entry_is_recomputed_and_replaced(tmp_path):
    store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    entry, = tmp_path.glob("cb-*")
    (entry / "basis.npy").write_bytes(b"\x93NUMPY broken")
    again = store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    assert not again.from_cache and same(again, craig_bampton(*inputs(), CUTOFF_HZ))
    assert store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path).from_cache


def test_an_entry_of_another_shape_is_not_used(tmp_path):
    computed = store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=tmp_path)
    entry, = tmp_path.glob("cb-*")
    np.save(entry / "basis.npy", computed.basis[:-1])
    assert store.load(entry, N, np.array([N - 1])) is None
    assert not entry.exists()


def test_an_unwritable_store_computes_without_it(tmp_path):
    blocked = tmp_path / "not_a_directory"
    blocked.write_text("a file where the store would be")
    system = store.cached_craig_bampton(*inputs(), CUTOFF_HZ, directory=blocked / "store")
    assert not system.from_cache and same(system, craig_bampton(*inputs(), CUTOFF_HZ))
    assert [p.name for p in tmp_path.iterdir()] == ["not_a_directory"]


@pytest.mark.parametrize("value", ["off", "OFF", "0", ""])
def test_the_store_can_be_switched_off(monkeypatch, value):
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, value)
    assert store.cache_directory() is None


def test_the_default_store_is_the_users_cache(monkeypatch, tmp_path):
    monkeypatch.delenv(store.CACHE_ENVIRONMENT, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert store.cache_directory() == tmp_path / "reduced_model"


def test_the_least_recently_used_entries_go_past_the_limit(tmp_path):
    sizes = []
    for k, stiffness in enumerate((1.0, 2.0, 3.0)):
        store.cached_craig_bampton(*inputs(stiffness), CUTOFF_HZ, directory=tmp_path)
        entry = max(tmp_path.glob("cb-*"), key=lambda e: e.stat().st_mtime_ns)
        sizes.append(store._size(entry))
    entries = sorted(tmp_path.glob("cb-*"), key=lambda e: e.stat().st_mtime_ns)
    # the first one used again: the second is now the least recently used
    assert store.cached_craig_bampton(*inputs(1.0), CUTOFF_HZ, directory=tmp_path).from_cache
    store.trim(tmp_path, limit_bytes=sum(sizes) - 1)
    left = set(tmp_path.glob("cb-*"))
    assert entries[1] not in left and entries[0] in left and entries[2] in left


def series_digest(result) -> str:
    digest = hashlib.sha256()
    for r in result.run.records:
        digest.update(np.array([r.t_s, r.dp_pa, r.flow.flow_m3s]).tobytes())
        digest.update(r.dofs.tobytes())
    return digest.hexdigest()


def test_a_run_that_finds_its_reduction_gives_the_same_series(monkeypatch, tmp_path):
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, str(tmp_path))
    case = load_case("cases/paper/baseline.yaml", overrides=["drive.duration_s=0.03"])
    first, second = run_case(case), run_case(case)
    assert not first.run.reduced.from_cache and second.run.reduced.from_cache
    assert series_digest(first) == series_digest(second)
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, "off")
    without = run_case(case)
    assert not without.run.reduced.from_cache
    assert series_digest(without) == series_digest(first)


def test_the_memory_store_keeps_a_process_s_last_reductions_and_writes_nothing(
        tmp_path, monkeypatch):
    """``REDUCED_MODEL_CACHE=memory`` (a sampled study's workers): the same computation is
    found in this process's memory, bit for bit and read-only; a change of the inputs misses;
    the oldest goes past MEMORY_ENTRIES; no file is written."""
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, store.MEMORY)
    monkeypatch.setattr(store, "_memory", type(store._memory)())
    monkeypatch.chdir(tmp_path)
    assert store.cache_directory() is None and store.memory_only()
    first = store.cached_craig_bampton(*inputs(), CUTOFF_HZ)
    second = store.cached_craig_bampton(*inputs(), CUTOFF_HZ)
    assert not first.from_cache and second.from_cache
    assert same(first, craig_bampton(*inputs(), CUTOFF_HZ)) and same(first, second)
    with pytest.raises(ValueError):
        second.K[0, 0] = 0.0
    for k in range(store.MEMORY_ENTRIES):
        assert not store.cached_craig_bampton(*inputs(2.0 + k), CUTOFF_HZ).from_cache
    assert not store.cached_craig_bampton(*inputs(), CUTOFF_HZ).from_cache  # evicted
    assert len(store._memory) == store.MEMORY_ENTRIES
    assert not any(tmp_path.iterdir())


def test_remembered_objects_are_built_once_a_process_only_with_the_memory_store(monkeypatch):
    built = []

    def build(tag):
        built.append(tag)
        return [tag]

    monkeypatch.setattr(store, "_built", type(store._built)())
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, "off")
    assert store.remembered(("a", 1.0), lambda: build("a")) is not \
        store.remembered(("a", 1.0), lambda: build("a"))
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, store.MEMORY)
    first = store.remembered(("a", np.arange(3.0)), lambda: build("a"))
    assert store.remembered(("a", np.arange(3.0)), lambda: build("b")) is first
    assert store.remembered(("a", np.arange(3.0) + [0, 0, 2**-50]),
                            lambda: build("c")) is not first  # any change of the inputs
    for k in range(store.MEMORY_ENTRIES):
        store.remembered(("other", k), lambda: build("d"))
    assert store.remembered(("a", np.arange(3.0)), lambda: build("e")) is not first
    assert built == ["a", "a", "a", "c", "d", "d", "d", "d", "e"]


SHORT = ["drive.duration_s=0.03"]


def counting_matrices(monkeypatch):
    """Count VelumOperator.matrices calls (the assembly a run found by its inputs skips)."""
    from reduced_model.bodies.solid import VelumOperator

    calls = []
    original = VelumOperator.matrices

    def matrices(self, *args):
        calls.append(args)
        return original(self, *args)

    monkeypatch.setattr(VelumOperator, "matrices", matrices)
    return calls


def found_again_without_assembling(monkeypatch):
    """Run the short baseline twice with the store as the environment sets it: the second run
    makes no matrices, factorizes only the one step cut short to end at the duration (a
    one-off step size, not kept), and its series is the first's bit for bit. Returns (case,
    first result, the matrices calls counted since)."""
    case = load_case("cases/paper/baseline.yaml", overrides=SHORT)
    first = run_case(case)
    calls = counting_matrices(monkeypatch)
    second = run_case(case)
    assert calls == [] and second.run.reduced.from_cache
    assert first.run.stats.factorizations > 2 and second.run.stats.factorizations <= 1
    assert series_digest(first) == series_digest(second)
    return case, first, calls


def test_a_run_finds_its_reduction_and_levels_by_its_inputs_without_assembling(
        monkeypatch, tmp_path):
    """The second run of a velum reads its reduction through the link of what its matrices are
    made from: it makes no matrices and factorizes no level, and its series is the first run's
    bit for bit. Another velum misses; another version of the code misses the link and finds
    the entry again by its matrices."""
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, str(tmp_path))
    case, first, calls = found_again_without_assembling(monkeypatch)
    assert len(list(tmp_path.glob("in-*"))) == 1 and list(tmp_path.glob("cb-*/level-*.npy"))
    other = run_case(load_case("cases/paper/baseline.yaml",
                               overrides=SHORT + ["velum.youngs_modulus_pa=2.0e4"]))
    assert len(calls) == 1 and not other.run.reduced.from_cache
    monkeypatch.setattr(store, "code_signature", lambda: b"another version of the code")
    again = run_case(case)
    assert len(calls) == 2 and again.run.reduced.from_cache
    assert series_digest(again) == series_digest(first)


def test_a_link_whose_entry_is_gone_is_no_error_and_goes_with_the_trim(monkeypatch, tmp_path):
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, str(tmp_path))
    case = load_case("cases/paper/baseline.yaml", overrides=SHORT)
    first = run_case(case)
    for entry in tmp_path.glob("cb-*"):
        store.shutil.rmtree(entry)
    again = run_case(case)  # the link dangles: computed and stored again
    assert not again.run.reduced.from_cache
    assert series_digest(again) == series_digest(first)
    store.trim(tmp_path, limit_bytes=0)
    assert not list(tmp_path.glob("cb-*")) and not list(tmp_path.glob("in-*"))


def test_the_level_store_keeps_regular_levels_and_ignores_a_file_that_does_not_fit(tmp_path):
    built = []

    def build():
        built.append(1)
        return 2.0 * np.eye(3)

    levels = store.LevelStore(tmp_path)
    made, computed = levels.inverse((1e-3, 0.1, 0.2), 3, build)
    found, again = store.LevelStore(tmp_path).inverse((1e-3, 0.1, 0.2), 3, build)
    assert computed and not again and np.array_equal(made, found) and len(built) == 1
    store.LevelStore(tmp_path).inverse((3e-4, 0.1, 0.2), 3, build, keep=False)
    assert len(list(tmp_path.glob("level-*.npy"))) == 1  # a one-off step size is not kept
    np.save(tmp_path / f"{store.LevelStore.name((1e-3, 0.1, 0.2))}.npy", np.eye(2))
    assert store.LevelStore(tmp_path).inverse((1e-3, 0.1, 0.2), 3, build)[1]
    memory = store.LevelStore()
    kept, _ = memory.inverse((1e-3,), 3, build)
    again, computed = memory.inverse((1e-3,), 3, build)
    assert again is kept and not computed
    assert not list(tmp_path.glob(".*tmp"))


def test_the_memory_store_finds_a_velum_and_its_levels_without_assembling(monkeypatch):
    monkeypatch.setenv(store.CACHE_ENVIRONMENT, store.MEMORY)
    monkeypatch.setattr(store, "_memory", type(store._memory)())
    monkeypatch.setattr(store, "_built", type(store._built)())
    found_again_without_assembling(monkeypatch)
