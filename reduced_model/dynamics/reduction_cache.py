"""A persistent store of Craig-Bampton reductions, keyed by what they are computed from.

A reduction (reduced_model.dynamics.reduction.craig_bampton) is a pure function of the full
model's M, D and K, the boundary unknowns, the unknowns with mass, the cutoff, the code of
``reduction.py`` and the numerical libraries doing it (numpy's and scipy's versions, the BLAS
library, its kernel and threads). The key is the SHA-256 of all of
those (the matrices' own arrays, bit for bit), so a stored reduction is used only where the
same computation would give it again: a change of mesh, material, density, damping, outline,
cutoff or of the reduction's code misses, and a run that finds one integrates the very same
matrices it would have built (the series are the same bit for bit). What repeats a velum —
a sweep over the drive (pmax, frequency, duration), a rerun with other outputs, the tests —
skips the reduction's constraint-mode solves and eigenvalue problem, about 0.15 s of the
baseline's 0.17 s build (docs/theory/reduced-order.md).

A run finds its reduction without making the matrices where it can: :func:`cached_reduction`
looks it up by what the matrices are made from (the velum's outline, material, mesh size,
density, damping and cutoff: ``in-*`` links to the entries), together with the source of every
module of this package and the versions of Python and the libraries that mesh and assemble
(:func:`code_signature`). A change of any of them misses, and the run then assembles, keys
its reduction by the matrices as above and links it again. Beside each reduction the entry
keeps the time integrator's level inverses (:class:`LevelStore`), also pure functions of it
(and of the code that computes them, :data:`LEVEL_SOURCES`).

Where: ``$REDUCED_MODEL_CACHE`` (a directory; ``off`` switches the store off; ``memory``
keeps the last MEMORY_ENTRIES reductions of this process only, what a sampled study's worker
uses: its velums are new, but a Saltelli design repeats each base sample's velum in the rows
that change only the flow or the drive), else ``$XDG_CACHE_HOME/reduced_model``, else
``~/.cache/reduced_model``. Each entry is a directory of ``.npy`` files: the reduction's,
which appear whole, and its level inverses, each added under another name and renamed (13 MB
for the baseline with its nine levels). The oldest entries by last use go once the store is
past CACHE_BYTES. A store that cannot be written or an entry that cannot be read is no error:
the reduction is computed as without it.
"""

from __future__ import annotations

import collections
import dataclasses
import functools
import hashlib
import os
import pickle
import shutil
import sys
from pathlib import Path

import numpy as np
import scipy
import scipy.sparse as sp

from reduced_model.dynamics import reduction
from reduced_model.dynamics.reduction import ReducedSystem, craig_bampton

#: The environment variable naming the store's directory (or ``off``).
CACHE_ENVIRONMENT = "REDUCED_MODEL_CACHE"
#: Bytes the store may hold before its least recently used entries go: about 75 baselines (a
#: sweep cycling through more velums than it holds would find none of them: LRU).
CACHE_BYTES = 1e9
#: The entries' layout; a change of it misses every older entry.
FORMAT = 1
#: The value of ``$REDUCED_MODEL_CACHE`` that keeps reductions in this process's memory only.
MEMORY = "memory"
#: Reductions the memory store holds (8 MB each for the baseline), the least recently used
#: going first.
MEMORY_ENTRIES = 4
_memory: collections.OrderedDict[str, ReducedSystem] = collections.OrderedDict()
_built: collections.OrderedDict[str, object] = collections.OrderedDict()


#: The values of ``$REDUCED_MODEL_CACHE`` that switch the store off.
OFF = ("off", "0", "false", "no", "")


def memory_only() -> bool:
    """Whether ``$REDUCED_MODEL_CACHE`` asks for the memory store (:data:`MEMORY`)."""
    return os.environ.get(CACHE_ENVIRONMENT, "").strip().lower() == MEMORY


def switched_off() -> bool:
    """Whether ``$REDUCED_MODEL_CACHE`` switches the store off (:data:`OFF`)."""
    chosen = os.environ.get(CACHE_ENVIRONMENT)
    return chosen is not None and chosen.strip().lower() in OFF


def cache_directory() -> Path | None:
    """The store's directory, None when ``$REDUCED_MODEL_CACHE`` is ``off`` or ``memory``
    (or there is no home directory to keep it in)."""
    chosen = os.environ.get(CACHE_ENVIRONMENT)
    if chosen is not None:
        return None if chosen.strip().lower() in (*OFF, MEMORY) else Path(chosen)
    base = os.environ.get("XDG_CACHE_HOME")
    if not base:
        try:
            base = Path.home() / ".cache"
        except RuntimeError:  # no home directory to be found: no store
            return None
    return Path(base) / "reduced_model"


def _blas_signature() -> str:
    """The BLAS libraries in use: their kind, version, kernel architecture and threads (a
    product's sums may round differently with another kernel or more threads)."""
    from threadpoolctl import threadpool_info

    return ";".join(sorted(
        f"{lib.get('internal_api')} {lib.get('version')} {lib.get('architecture')} "
        f"{lib.get('num_threads')}" for lib in threadpool_info()
        if lib.get("user_api") == "blas"))


#: The sources a reduction's answer comes from: the reduction, its factorization, its block
#: solves and products (found by path: importing those two would import Numba).
REDUCTION_SOURCES = tuple(str(Path(reduction.__file__).parents[1] / name) for name in (
    "dynamics/reduction.py", "dynamics/factor_solve.py", "dynamics/block_product.py",
    "fem/factorization.py"))


#: The sources a level's inverse comes from beside its reduction: the level's matrix and
#: dense_inverse (timeint.py) and the mirror of dpotri's triangle (step_kernel.py).
LEVEL_SOURCES = tuple(str(Path(reduction.__file__).parents[1] / name) for name in (
    "dynamics/timeint.py", "dynamics/step_kernel.py"))


@functools.lru_cache(maxsize=4)
def _sources_digest(paths: tuple[str, ...]) -> str:
    """SHA-256 (hex) of the files ``paths`` (read once a process)."""
    digest = hashlib.sha256()
    for path in paths:
        digest.update(_code(path))
    return digest.hexdigest()


@functools.lru_cache(maxsize=4)
def _code(path: str) -> bytes:
    """A source file of the reduction's (read once a process)."""
    return Path(path).read_bytes()


def reduction_key(M, D, K, boundary, displacement, cutoff_hz: float, rayleigh=None) -> str:
    """SHA-256 (hex) of a reduction's inputs (``rayleigh``: craig_bampton's), the reduction's
    sources (:data:`REDUCTION_SOURCES`), the versions of numpy and scipy and the BLAS in use
    (:func:`_blas_signature`)."""
    digest = hashlib.sha256()

    def add(array):
        array = np.ascontiguousarray(array)
        digest.update(f"{array.dtype.str}{array.shape}".encode())
        digest.update(array.tobytes())

    digest.update(f"format {FORMAT} numpy {np.__version__} scipy {scipy.__version__} "
                  f"blas {_blas_signature()} cutoff {float(cutoff_hz)!r} "
                  f"batch {reduction.WEYL_FACTOR!r} {reduction.WEYL_SPARE} "
                  f"max {reduction.MAX_MODES} "
                  f"rayleigh {None if rayleigh is None else tuple(map(float, rayleigh))!r}"
                  .encode())
    for source in REDUCTION_SOURCES:
        digest.update(_code(source))
    for matrix in (M, D, K):
        matrix = sp.csr_matrix(matrix)
        matrix.sort_indices()
        for array in (matrix.indptr, matrix.indices, matrix.data):
            add(array)
    add(np.asarray(boundary, dtype=np.int64))
    add(np.asarray(displacement, dtype=bool))
    return digest.hexdigest()


#: The arrays of an entry, one ``.npy`` file each (read without a zip archive's checksums:
#: 6 ms less for the baseline's 6.3 MB basis).
ARRAYS = ("M", "D", "K", "basis", "boundary", "mode_frequencies_hz", "scalars")


def load(entry: Path, n_full: int, boundary: np.ndarray) -> ReducedSystem | None:
    """The entry (a directory) at ``entry``, None if it is missing or unreadable or does not
    fit a model of ``n_full`` unknowns with this ``boundary`` (then it is removed)."""
    if not entry.is_dir():
        return None
    try:
        data = {name: np.load(entry / f"{name}.npy", allow_pickle=False) for name in ARRAYS}
        dropped, cutoff = (float(x) for x in data["scalars"])
        system = ReducedSystem(
            M=data["M"], D=data["D"], K=data["K"], basis=data["basis"],
            boundary=data["boundary"], mode_frequencies_hz=data["mode_frequencies_hz"],
            first_dropped_hz=None if np.isnan(dropped) else dropped, cutoff_hz=cutoff,
            from_cache=True, levels=LevelStore(entry))
        m = system.size
        fits = (system.basis.shape == (n_full, m) and system.D.shape == (m, m)
                and system.K.shape == (m, m)
                and np.array_equal(system.boundary, np.asarray(boundary)))
    except (OSError, ValueError, EOFError):
        fits = False
    if not fits:
        shutil.rmtree(entry, ignore_errors=True)
        return None
    try:
        os.utime(entry)  # its last use, for the eviction
    except OSError:
        pass
    return system


def store(entry: Path, system: ReducedSystem) -> None:
    """Write ``system`` as the directory ``entry``, made whole under another name and renamed
    (a reader never sees a partial entry; of two runs storing the same, one keeps its own),
    then trim the store to CACHE_BYTES; nothing if the directory cannot be written."""
    temporary = entry.with_name(f".{entry.name}.{os.getpid()}.tmp")
    arrays = {"M": system.M, "D": system.D, "K": system.K, "basis": system.basis,
              "boundary": system.boundary, "mode_frequencies_hz": system.mode_frequencies_hz,
              "scalars": np.array([np.nan if system.first_dropped_hz is None
                                   else system.first_dropped_hz, system.cutoff_hz])}
    try:
        temporary.mkdir(parents=True, exist_ok=True)
        for name, array in arrays.items():
            np.save(temporary / f"{name}.npy", np.asarray(array), allow_pickle=False)
        os.rename(temporary, entry)
    except OSError:
        shutil.rmtree(temporary, ignore_errors=True)
        return
    trim(entry.parent)


def _size(entry: Path) -> int:
    return sum(f.stat().st_size for f in entry.iterdir())


def trim(directory: Path, limit_bytes: float = CACHE_BYTES) -> None:
    """Remove the least recently used entries until the store holds at most ``limit_bytes``."""
    entries = []
    for entry in directory.glob("cb-*"):
        try:
            entries.append((entry.stat().st_mtime, _size(entry), entry))
        except OSError:
            continue
    total = sum(size for _, size, _ in entries)
    removed = False
    for _, size, entry in sorted(entries, key=lambda e: e[0]):
        if total <= limit_bytes:
            break
        shutil.rmtree(entry, ignore_errors=True)
        total -= size
        removed = True
    if removed:
        for link in directory.glob("in-*"):
            if not link.exists():  # its entry is gone
                try:
                    link.unlink()
                except OSError:
                    pass


def cached_craig_bampton(M, D, K, boundary, displacement, cutoff_hz: float,
                         directory: Path | None = None, rayleigh=None) -> ReducedSystem:
    """:func:`reduced_model.dynamics.reduction.craig_bampton`, from the store when it holds the same
    computation (``directory``: the store's, :func:`cache_directory` by default; None and the
    store off: computed every time)."""
    if directory is None and memory_only():
        return _from_memory(M, D, K, boundary, displacement, cutoff_hz, rayleigh)
    directory = cache_directory() if directory is None else directory
    if directory is None:
        return craig_bampton(M, D, K, boundary, displacement, cutoff_hz, rayleigh)
    return _stored(directory, M, D, K, boundary, displacement, cutoff_hz, rayleigh)[0]


def _stored(directory: Path, M, D, K, boundary, displacement, cutoff_hz: float,
            rayleigh=None) -> tuple[ReducedSystem, Path]:
    """(the reduction, its entry's path) from the store in ``directory``, computed and
    stored where it is not there."""
    key = reduction_key(M, D, K, boundary, displacement, cutoff_hz, rayleigh)
    path = directory / f"cb-{key}"
    found = load(path, K.shape[0], boundary)
    if found is not None:
        return found, path
    system = craig_bampton(M, D, K, boundary, displacement, cutoff_hz, rayleigh)
    store(path, system)
    if path.is_dir():
        system = dataclasses.replace(system, levels=LevelStore(path))
    return system, path


@functools.lru_cache(maxsize=1)
def code_signature() -> bytes:
    """SHA-256 of the source and data files of this package (every module a velum's matrices
    may come from), the store's FORMAT, and the versions of Python and of the libraries that
    mesh, assemble and reduce (gmsh, scikit-fem, meshio, numpy, scipy, the BLAS in use). Read
    once a process."""
    import gmsh
    import meshio
    import skfem

    import reduced_model

    root = Path(reduced_model.__file__).resolve().parent
    digest = hashlib.sha256()
    digest.update(f"format {FORMAT} python {sys.version} numpy {np.__version__} scipy "
                  f"{scipy.__version__} skfem {skfem.__version__} gmsh {gmsh.__version__} "
                  f"meshio {meshio.__version__} blas {_blas_signature()}".encode())
    files = [p for p in root.rglob("*") if p.is_file() and "__pycache__" not in p.parts
             and p.suffix in (".py", ".yaml", ".csv")]
    for path in sorted(files):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.digest()


def input_key(inputs: tuple, code: bool = True) -> str:
    """SHA-256 (hex) of the pickle of ``inputs`` and, with ``code``, :func:`code_signature`."""
    digest = hashlib.sha256(pickle.dumps(inputs, protocol=4))
    if code:
        digest.update(code_signature())
    return digest.hexdigest()


def cached_reduction(inputs: tuple, matrices, cutoff_hz: float, n_full: int,
                     boundary: np.ndarray, rayleigh=None) -> ReducedSystem:
    """The reduction of the matrices ``matrices()`` returns ((M, D, K, boundary,
    displacement) of a model of ``n_full`` unknowns with this ``boundary``; ``rayleigh``:
    craig_bampton's), found by
    ``inputs`` (picklable: all they are made from) without making them where the store holds
    it (module docstring); otherwise :func:`cached_craig_bampton` of them, then linked from
    ``inputs``. With the memory store, kept by ``inputs`` in this process."""
    if memory_only():
        key = input_key((inputs, float(cutoff_hz)), code=False)
        found = key in _memory
        system = _kept(_memory, key, lambda: _shared(
            craig_bampton(*matrices(), cutoff_hz, rayleigh)))
        return dataclasses.replace(system, from_cache=True) if found else system
    directory = cache_directory()
    if directory is None:
        return craig_bampton(*matrices(), cutoff_hz, rayleigh)
    link = directory / f"in-{input_key((inputs, float(cutoff_hz)))}"
    try:
        target = os.readlink(link)
    except OSError:
        target = None
    if target is not None:
        found = load(directory / target, n_full, boundary)
        if found is not None:
            return found
    system, path = _stored(directory, *matrices(), cutoff_hz, rayleigh)
    if path.is_dir():
        _replace(link, lambda temporary: os.symlink(path.name, temporary))
    return system


def _replace(final: Path, make) -> None:
    """``make(temporary)`` under another name beside ``final``, then renamed onto it (a reader
    sees the old file or the new one, never part of one); nothing if the store cannot be
    written."""
    temporary = final.with_name(f".{final.name}.{os.getpid()}.tmp")
    try:
        make(temporary)
        os.replace(temporary, final)
    except OSError:
        try:
            temporary.unlink()
        except OSError:
            pass


class LevelStore:
    """The inverses of a reduced system's time-step levels (reduced_model.dynamics.timeint:
    A = c_m M + c_d D + c_k K of a step size and the scheme's parameters), kept with the
    reduction they belong to: in its entry's ``directory`` (``level-*.npy``) or, None, in
    this process's memory for as long as the system lives. A level's inverse is a pure
    function of the reduction and its coefficients, so a run that finds one integrates what
    it would have computed, bit for bit. A file that cannot be written or read is no error:
    the inverse is computed as without it."""

    def __init__(self, directory: Path | None = None):
        self.directory = directory
        self._kept: dict[str, np.ndarray] = {}

    @staticmethod
    def name(coefficients) -> str:
        """The file of a level: its coefficients and the code that computes its inverse
        (:data:`LEVEL_SOURCES`; a reduction's entry follows the reduction's code only)."""
        text = " ".join(float(c).hex() for c in coefficients) + " " + \
            _sources_digest(LEVEL_SOURCES)
        return "level-" + hashlib.sha256(text.encode()).hexdigest()[:32]

    def inverse(self, coefficients: tuple, size: int, build, keep: bool = True
                ) -> tuple[np.ndarray, bool]:
        """(the level's inverse (size, size), whether it was computed by ``build()`` here);
        with ``keep`` a computed one is kept for later runs (a one-off step size is not)."""
        name = self.name(coefficients)
        found = self._kept.get(name)
        if found is None and self.directory is not None:
            try:
                found = np.load(self.directory / f"{name}.npy", allow_pickle=False)
            except (OSError, ValueError, EOFError):
                found = None
            if found is not None and (found.shape != (size, size) or found.dtype != float):
                found = None
        if found is not None:
            return found, False
        made = build()
        if keep:
            self._keep(name, made)
        return made, True

    def _keep(self, name: str, inverse: np.ndarray) -> None:
        if self.directory is None:
            # kept writeable: the compiled step takes it as it takes a computed one (a
            # read-only array is another type to Numba, compiled once more); no run writes it
            self._kept[name] = inverse
            return

        def write(temporary):
            with open(temporary, "wb") as file:
                np.save(file, inverse, allow_pickle=False)

        _replace(self.directory / f"{name}.npy", write)


def _from_memory(M, D, K, boundary, displacement, cutoff_hz: float,
                 rayleigh=None) -> ReducedSystem:
    """The reduction from the memory store (:data:`MEMORY`), computed and kept where it is
    not there; its arrays are read-only, shared by every run that finds them."""
    key = reduction_key(M, D, K, boundary, displacement, cutoff_hz, rayleigh)
    found = key in _memory
    system = _kept(_memory, key, lambda: _shared(
        craig_bampton(M, D, K, boundary, displacement, cutoff_hz, rayleigh)))
    return dataclasses.replace(system, from_cache=True) if found else system


def _shared(system: ReducedSystem) -> ReducedSystem:
    """``system`` made to be shared by runs: its arrays read-only, a memory LevelStore."""
    system = dataclasses.replace(system, boundary=np.array(system.boundary),
                                 levels=LevelStore())
    for array in (system.M, system.D, system.K, system.basis, system.boundary,
                  system.mode_frequencies_hz):
        array.flags.writeable = False
    return system


def _kept(table: collections.OrderedDict, key: str, build):
    """``table[key]``, built and kept where it is not there; the least recently used entries
    go past MEMORY_ENTRIES."""
    if key in table:
        table.move_to_end(key)
        return table[key]
    made = table[key] = build()
    while len(table) > MEMORY_ENTRIES:
        table.popitem(last=False)
    return made


def remembered(inputs: tuple, build):
    """``build()``, or, while the memory store is on (:data:`MEMORY`), the object an earlier
    call with the same ``inputs`` built in this process (the last MEMORY_ENTRIES kept): a
    Saltelli group's runs then mesh and assemble their common velum once. ``inputs`` must be
    all that ``build`` depends on, picklable (its key is the SHA-256 of their pickle), and the
    object must not change after it is built."""
    if not memory_only():
        return build()
    return _kept(_built, hashlib.sha256(pickle.dumps(inputs, protocol=4)).hexdigest(), build)
