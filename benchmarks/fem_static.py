"""Time to mesh, assemble and solve a 30 x 5 mm plane-strain body with about 5,000 unknowns.

The bar: assembly plus solve under 0.2 s on one core for about 5,000 unknowns.
Run: .venv/bin/python benchmarks/fem_static.py [--json [PATH]]
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import time  # noqa: E402

import numpy as np  # noqa: E402

from reduced_model.fem import Clamped, ElasticBody, Pressure  # noqa: E402

from report import Report, arguments  # noqa: E402

OUTLINE_M = np.array([[0.0, 0.0], [0.030, 0.0], [0.030, 0.005], [0.0, 0.005]])
CONDITIONS = {3: Clamped(), 0: Pressure(100.0)}


def one_run(mesh_size_m):
    t0 = time.perf_counter()
    body = ElasticBody(OUTLINE_M, youngs_modulus=10e3, poisson_ratio=0.49, mesh_size=mesh_size_m)
    t1 = time.perf_counter()
    body.stiffness_matrix  # assembled once and cached, as a time integration would
    t2 = time.perf_counter()
    solution = body.solve_static(CONDITIONS)  # loads, constraints, reduction, SuperLU solve
    t3 = time.perf_counter()
    assert np.all(np.isfinite(solution.dofs))
    return body.n_dofs, t1 - t0, t2 - t1, t3 - t2


def main():
    args = arguments(__doc__.splitlines()[0])
    report = Report("fem_static", "The elastic body: mesh, assemble and solve (one core)")
    print(f"{'mesh_size_mm':>12} {'unknowns':>9} {'mesh_s':>8} {'assemble_K_s':>12} "
          f"{'bc+solve_s':>10} {'assemble+solve_s':>16}")
    for mesh_size_m in [1.2e-3, 0.6e-3, 0.3e-3]:
        runs = [one_run(mesh_size_m) for _ in range(5)]
        n = runs[0][0]
        mesh_s, asm_s, solve_s = (min(r[k] for r in runs) for k in (1, 2, 3))
        print(f"{mesh_size_m * 1e3:12.2f} {n:9d} {mesh_s:8.3f} {asm_s:12.3f} {solve_s:10.3f} "
              f"{asm_s + solve_s:16.3f}")
        bar = 0.2 if 3000 < n < 8000 else None
        report.add(f"assembly + solve, {n} unknowns (element {mesh_size_m * 1e3:g} mm)",
                   asm_s + solve_s, "s", bar=bar, note="best of 5, one thread")
    print("(best of 5; one thread; the ~5,000-unknown row is the bar: < 0.2 s)")
    report.write(args.json)


if __name__ == "__main__":
    main()
