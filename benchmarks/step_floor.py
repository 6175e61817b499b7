"""The reduced step against its floor, one core: how far the compiled step
(reduced_model/dynamics/step_kernel.py) is from the work it cannot avoid.

On the paper's baseline, every 25th step of a run is replayed: the whole kernel step, and
its floor, the reduced matrices' products that step takes whatever the code (M, D, K and the
level's inverse on the state, one S = A^-1[R, R] product per load iterate and the predictor,
W = A^-1[:, R]'s modal rows on the load), as the kernel takes them (the symmetric matrices
from their lower triangles), and the same by NumPy's general product on whole matrices; then
one face load (stations, the paper flow, the pressure at the face's quadrature points, the
load map) and one flow evaluation on the face's stations alone. Prints the ratio step /
floor: the gap to the floor as a number. Then a new velum's largest solve, its constraint
modes -K_II^-1 K_IR (one block as wide as the face's unknowns), through SuperLU's own solve
and through its factors in compiled code (reduced_model/dynamics/factor_solve.py, what the
reduction uses); and its mass matrix times its basis (the projection V^T M V's sparse
product) by scipy and in compiled code (reduced_model/dynamics/block_product.py, what the
reduction uses).
Run: .venv/bin/python benchmarks/step_floor.py [--json [PATH]]
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from reduced_model.dynamics import compiled_step, step_kernel  # noqa: E402
from reduced_model.io.case import load_case  # noqa: E402
from reduced_model.runner import run_case  # noqa: E402

from report import Report, arguments  # noqa: E402

CASES = Path(__file__).resolve().parents[1] / "cases" / "paper"


def best_s(fn, number: int, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - start) / number)
    return min(times)


def captured_steps() -> list[tuple]:
    """The kernel's arguments and load iterations of every step of the baseline's run."""
    steps = []
    kernel_step = step_kernel.step

    class Recording:
        def __getattr__(self, name):
            return getattr(step_kernel, name)

        @staticmethod
        def step(*args):
            out = kernel_step(*args)
            steps.append((args, int(out[8])))
            return out

    original = compiled_step.CompiledStep.__init__

    def recording_init(self, *args, **kwargs):
        original(self, *args, **kwargs)
        self.kernel = Recording()

    compiled_step.CompiledStep.__init__ = recording_init
    try:
        run_case(load_case(CASES / "baseline.yaml"))
    finally:
        compiled_step.CompiledStep.__init__ = original
    return steps


def constraint_modes_s() -> tuple[float, float, int]:
    """(SuperLU's solve, solve_many) of the baseline velum's constraint modes, best of 7 (s),
    and the block's width."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from reduced_model.dynamics.coupling import CoupledModel
    from reduced_model.dynamics.factor_solve import solve_many
    from reduced_model.runner import build_geometry, build_parameters

    case = load_case(CASES / "baseline.yaml")
    model = CoupledModel(build_geometry(case), build_parameters(case))
    _, _, K, _ = model.solid.matrices(model.params.density_kg_m3, model.params.damping_ratio)
    boundary = model.solid.face_operators().R
    interior = np.setdiff1d(np.arange(K.shape[0]), boundary)
    K = sp.csr_matrix(K)
    lu = spla.splu(K[interior][:, interior].tocsc())
    block = K[interior][:, boundary].toarray()
    solve_many(lu, block)  # compiled and loaded
    return best_s(lambda: lu.solve(block), 1, 7), best_s(lambda: solve_many(lu, block), 1, 7), \
        block.shape[1]


def mass_product_s() -> tuple[float, float, tuple[int, int], int]:
    """(scipy's, sparse_times_block's) product of the baseline velum's mass matrix on its
    moving unknowns and its Craig-Bampton basis there, best of 7 (s); the basis' shape and
    the matrix's nonzeros."""
    import scipy.sparse as sp

    from reduced_model.dynamics.block_product import sparse_times_block
    from reduced_model.dynamics.coupling import CoupledModel
    from reduced_model.runner import build_geometry, build_parameters

    case = load_case(CASES / "baseline.yaml")
    model = CoupledModel(build_geometry(case), build_parameters(case))
    M, _, _, moving = model.solid.matrices(model.params.density_kg_m3,
                                           model.params.damping_ratio)
    moving = np.flatnonzero(moving)
    M_moving = sp.csr_matrix(M)[moving][:, moving]
    V = np.ascontiguousarray(model.reduced_system().basis[moving])
    if not np.array_equal(sparse_times_block(M_moving, V), M_moving @ V):
        raise SystemExit("sparse_times_block is not scipy's product bit for bit")
    return best_s(lambda: M_moving @ V, 1, 7), best_s(lambda: sparse_times_block(M_moving, V),
                                                      1, 7), V.shape, M_moving.nnz


def main():
    args = arguments(__doc__.splitlines()[0])
    report = Report("step_floor", "The reduced step against its floor (one core)")
    run_case(load_case(CASES / "baseline.yaml"))  # compiled and loaded
    steps = captured_steps()
    kernel, floor, loads, flows = [], [], [], []
    general = []
    for arguments_, iterations in steps[::25]:
        M, D, K, inverse = arguments_[:4]
        u, f_n = arguments_[5], arguments_[8]
        dp, p_other, face, settings = arguments_[20:24]
        kernel.append(best_s(lambda: step_kernel.step(*arguments_), 20))
        n, n_sub = M.shape[0], len(f_n)
        x, f = np.ones(n), np.ones(n_sub)
        products = iterations + 1  # the load iterates and the predictor
        floor.append(best_s(lambda: [step_kernel.symmetric_product(X, n, x)
                                     for X in (M, D, K, inverse)]
                            + [step_kernel.rows_product(inverse, n_sub, n, f)]
                            + [step_kernel.symmetric_product(inverse, n_sub, f)
                               for _ in range(products)], 20))
        W, S = np.ascontiguousarray(inverse[:, :n_sub]), np.ascontiguousarray(
            inverse[:n_sub, :n_sub])
        general.append(best_s(lambda: (M @ x, D @ x, K @ x, inverse @ x, W[n_sub:] @ f)
                              + tuple(S @ f for _ in range(products)), 20))
        sub = np.ascontiguousarray(u[: len(f_n)])
        loads.append(best_s(lambda: step_kernel.face_load(sub, dp, p_other, face, settings),
                            200))
        stations = step_kernel.face_stations(sub, *face[:6], face[7])
        flows.append(best_s(lambda: step_kernel.paper_flow(*stations, dp, *settings), 500))
    step_us, floor_us = 1e6 * np.mean(kernel), 1e6 * np.mean(floor)
    print(f"baseline: {len(steps)} steps, {len(kernel)} replayed")
    print(f"  kernel step             {step_us:7.1f} us")
    general_us = 1e6 * np.mean(general)
    print(f"  its matrix products     {floor_us:7.1f} us (the floor: lower triangles)")
    print(f"  the same, general       {general_us:7.1f} us (NumPy's A @ x on whole matrices)")
    print(f"  ratio step / floor      {step_us / floor_us:7.2f}")
    print(f"  one face load           {1e6 * np.mean(loads):7.1f} us (a Python call each)")
    print(f"  one paper flow, stations {1e6 * np.mean(flows):6.1f} us (a Python call each)")
    report.add("kernel step, mean over the replayed steps", step_us, "us")
    report.add("its matrix products (the floor)", floor_us, "us",
               note="M, D, K, A^-1 on the state; S per load iterate and the predictor; W's "
                    "modal rows; symmetric products from the lower triangles, as the kernel")
    report.add("the same products by NumPy's general A @ x", general_us, "us",
               note="the whole matrices read: what the symmetric products save")
    report.add("ratio step / floor", step_us / floor_us, "")
    report.add("one face load from Python", 1e6 * np.mean(loads), "us")
    report.add("one paper flow on the face's stations from Python", 1e6 * np.mean(flows), "us")
    superlu_s, ours_s, width = constraint_modes_s()
    print(f"constraint modes of a new velum ({width} right-hand sides): SuperLU's solve "
          f"{1e3 * superlu_s:.1f} ms, through its factors compiled {1e3 * ours_s:.1f} ms")
    report.add(f"constraint modes, {width} right-hand sides: SuperLU's solve", 1e3 * superlu_s,
               "ms")
    report.add(f"constraint modes, {width} right-hand sides: its factors, compiled "
               "(factor_solve.solve_many)", 1e3 * ours_s, "ms", note="what the reduction uses")
    scipy_s, ours_s, shape, nonzeros = mass_product_s()
    print(f"mass matrix ({nonzeros} nonzeros) times the basis {shape}: scipy "
          f"{1e3 * scipy_s:.2f} ms, compiled {1e3 * ours_s:.2f} ms (the same bits)")
    report.add(f"mass matrix times the basis {shape[0]} x {shape[1]}: scipy", 1e3 * scipy_s,
               "ms")
    report.add(f"mass matrix times the basis {shape[0]} x {shape[1]}: compiled "
               "(block_product.sparse_times_block)", 1e3 * ours_s, "ms",
               note="what the reduction uses; the same bits")
    report.write(args.json)


if __name__ == "__main__":
    main()
