"""The finite-strain (neo-Hookean) velum: its verification errors and its speed.

Prints, one core:
- the cantilever elastica under a dead end load (Bisshopp & Drucker 1945; exact by shooting)
  at PL^2/EI = 1, 2, 5, 10 on three meshes: tip deflection errors and Newton iterations;
- the small-load check (neo-Hookean against linear at 1e-4 of the elastica's load);
- the area change at nu = 0.4999 under a 69 deg tip rotation;
- the paper's baseline with velum.material=neo_hookean, best of 3: solver time (bar <= 10 s),
  steps, Newton iterations per step, Jacobian factorizations; and the linear baseline's time
  in the same process (its own bar lives in benchmarks/reduced_baseline.py).
Run: .venv/bin/python benchmarks/finite_strain.py [--json [PATH]]
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_hyperelastic import cantilever_tip, elastica_tip  # noqa: E402

from reduced_model.io.case import load_case  # noqa: E402
from reduced_model.fem import Clamped, ElasticBody, Traction  # noqa: E402
from reduced_model.runner import run_case  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from report import Report, arguments  # noqa: E402


def elastica(report):
    print("cantilever elastica, L = 1, h = 0.02, nu = 0.3, plane strain (errors of the tip "
          "deflection v and shortening u against the exact elastica):")
    for alpha in (1, 2, 5, 10):
        v_exact, u_exact = elastica_tip(alpha)
        cells = []
        for mesh in (0.02, 0.01, 0.005):
            v, u = cantilever_tip(alpha, mesh)
            cells.append(f"h {mesh:g}: v {(v - v_exact) / v_exact:+.2%} "
                         f"u {(u - u_exact) / u_exact:+.2%}")
            report.add(f"elastica PL²/EI = {alpha}, element {mesh:g}: tip deflection error",
                       100 * abs(v - v_exact) / v_exact, "%", bar=1.0,
                       note="Bisshopp & Drucker 1945, exact by shooting")
        print(f"  PL^2/EI = {alpha:2d} (v/L = {v_exact:.5f}, u/L = {u_exact:.5f}): "
              + "; ".join(cells))


def small_and_volume(report):
    outline = [[0, 0], [1, 0], [1, 0.1], [0, 0.1]]
    for nu in (0.3, 0.4999):
        load = 5 * 1e6 / (1 - nu**2) * 0.1**3 / 12
        nh = ElasticBody(outline, 1e6, nu, 0.025, material="neo_hookean")
        lin = ElasticBody(outline, 1e6, nu, 0.025)
        small = {3: Clamped(), 1: Traction(0.0, -1e-4 * load / 0.1)}
        d_nh = nh.solve_static(small).displacement([[1, 0.05]])[0, 1]
        d_lin = lin.solve_static(small).displacement([[1, 0.05]])[0, 1]
        big = nh.solve_static({3: Clamped(), 1: Traction(0.0, -load / 0.1)}, load_steps=10)
        change = nh.volume(big.dofs) / nh.volume() - 1
        report.add(f"ν = {nu}: small load, neo-Hookean against linear",
                   100 * abs(d_nh - d_lin) / abs(d_lin), "%", bar=0.1)
        report.add(f"ν = {nu}: area change at PL²/EI = 5", 100 * abs(change), "%", bar=0.5)
        print(f"  nu = {nu}: small load neo-Hookean vs linear {(d_nh - d_lin) / d_lin:+.1e}; "
              f"area change at PL^2/EI = 5: {change:+.1e}; Newton its per load step "
              f"{big.newton_iterations}")


def baseline(report):
    best = None
    for _ in range(3):
        result = run_case(load_case(ROOT / "cases/paper/baseline.yaml",
                                    overrides=["velum.material=neo_hookean"]))
        if best is None or result.run.wall_time_s < best.run.wall_time_s:
            best = result
    s = best.run.stats
    steps = s.accepted + s.rejected
    print(f"baseline, neo-Hookean: solver {best.run.wall_time_s:.2f} s (bar 10 s), "
          f"{s.accepted} + {s.rejected} steps, {s.newton_iterations} Newton iterations "
          f"({s.newton_iterations / steps:.2f} per step), {s.jacobians} Jacobian "
          f"factorizations, {best.classification}")
    report.add("baseline, neo-Hookean: solver wall_time_s", best.run.wall_time_s, "s", bar=10.0,
               note=f"best of 3; {s.newton_iterations / steps:.2f} Newton iterations a step")
    linear = min((run_case(load_case(ROOT / "cases/paper/baseline.yaml"))
                  for _ in range(3)), key=lambda r: r.run.wall_time_s)
    print(f"baseline, linear (craig_bampton): solver {linear.run.wall_time_s:.2f} s, "
          f"{linear.classification}")


if __name__ == "__main__":
    args = arguments(__doc__.splitlines()[0])
    report = Report("finite_strain", "The finite-strain velum: verification and speed")
    start = time.perf_counter()
    elastica(report)
    print("small loads and incompressibility (cantilever L = 1, h = 0.1):")
    small_and_volume(report)
    baseline(report)
    print(f"({time.perf_counter() - start:.0f} s)")
    report.write(args.json)
