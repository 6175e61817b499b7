"""Verification of the elastic body against closed forms: shared by the tests and the report.

    python -m verification.fem_report --out results/fem

writes ``closed_form_errors.csv`` (errors per case, Poisson ratio and mesh size),
``convergence.png`` (L2 error against h) and ``cantilever.vtu`` (ParaView).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from reduced_model.fem.body import ElasticBody
from reduced_model.fem.solution import Solution
from reduced_model.fem.boundary import Displacement, Pressure, Roller, Traction
from verification.closed_forms import ThickCylinder, TimoshenkoCantilever

POISSON_RATIOS = (0.3, 0.49, 0.4999)


def cantilever(poisson_ratio: float) -> TimoshenkoCantilever:
    """L/D = 4 beam with P = 1 (Augarde & Deeks 2008 use L/D = 4); E = 1000 keeps the tip
    deflection of order one."""
    return TimoshenkoCantilever(length=48.0, depth=12.0, load=1.0, youngs_modulus=1000.0,
                                poisson_ratio=poisson_ratio)


def solve_cantilever(case: TimoshenkoCantilever, mesh_size: float) -> tuple[ElasticBody, Solution]:
    """Exact displacement prescribed on x = 0, exact parabolic shear on x = L."""
    body = ElasticBody(case.outline, youngs_modulus=case.youngs_modulus,
                       poisson_ratio=case.poisson_ratio, mesh_size=mesh_size)
    exact_left = Displacement(lambda x, y: case.displacement(x, y)[0],
                              lambda x, y: case.displacement(x, y)[1])
    return body, body.solve_static({3: exact_left, 1: Traction(0.0, case.end_shear)})


def relative_l2_error(body: ElasticBody, solution: Solution, exact) -> float:
    """||u_h - u||_L2 / ||u||_L2 with the displacement basis' own quadrature."""
    ub = body.displacement_basis
    uh = np.asarray(ub.interpolate(solution.u))
    x, y = np.asarray(ub.global_coordinates())
    ue = exact(x, y)
    dx = np.asarray(ub.dx)
    return float(np.sqrt(np.sum(((uh - ue) ** 2).sum(axis=0) * dx)
                         / np.sum((ue**2).sum(axis=0) * dx)))


def cantilever_tip_error(case: TimoshenkoCantilever, solution: Solution) -> float:
    exact_tip = case.displacement(case.length, 0.0)[1]
    tip = solution.displacement([[case.length, 0.0]])[0, 1]
    return float(abs(tip - exact_tip) / abs(exact_tip))


def thick_cylinder(poisson_ratio: float) -> ThickCylinder:
    return ThickCylinder(inner_radius=1.0, outer_radius=2.0, pressure=1.0, youngs_modulus=100.0,
                         poisson_ratio=poisson_ratio)


def solve_thick_cylinder(case: ThickCylinder, mesh_size: float, segments: int = 64):
    """Quarter ring, symmetry rollers on both axes, internal pressure on the inner arc."""
    outline, edges = case.quarter_outline(segments)
    body = ElasticBody(outline, youngs_modulus=case.youngs_modulus,
                       poisson_ratio=case.poisson_ratio, mesh_size=mesh_size)
    return body, body.solve_static({tuple(edges["x_axis"]): Roller(),
                                    tuple(edges["y_axis"]): Roller(),
                                    tuple(edges["inner"]): Pressure(case.pressure)})


def cylinder_radial_error(case: ThickCylinder, solution: Solution, segments: int = 64) -> float:
    """Max relative error of u_r over radii a..b cos(pi / (4 segments)) and five angles."""
    angles = np.linspace(0.1, np.pi / 2 - 0.1, 5)
    worst = 0.0
    outer = case.outer_radius * np.cos(np.pi / (4 * segments))
    for r in np.linspace(case.inner_radius * (1 + 1e-9), outer, 5):
        points = r * np.column_stack([np.cos(angles), np.sin(angles)])
        radial = np.sum(solution.displacement(points) * points / r, axis=1)
        exact = case.radial_displacement(r)
        worst = max(worst, float(np.max(np.abs(radial - exact)) / exact))
    return worst


def convergence_figure(sizes_mm, curves: dict, png: Path) -> None:
    """The cantilever's relative L2 error against the element size for each Poisson ratio,
    with the h^3 slope of P2 displacements; h in the cantilever's own length unit (it is 48
    long and 12 deep, E = 1000 in the same units: the closed form has no physical scale)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    sizes = np.asarray(sizes_mm, float)
    for nu, errors in curves.items():
        ax.loglog(sizes, errors, "o-", label=f"ν = {nu}")
    first = next(iter(curves.values()))
    ax.loglog(sizes[[0, -1]], 0.5 * first[0] * (sizes[[0, -1]] / sizes[0]) ** 3, "k--",
              label="slope h³")
    ax.xaxis.set_major_locator(FixedLocator(sizes))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(lambda v, _: f"{v:g}"))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("element size h (length units of the beam: 48 long, 12 deep)")
    ax.set_ylabel("relative L2 displacement error")
    ax.set_title("Timoshenko cantilever, Taylor–Hood P2–P1", fontsize=10)
    fig.legend(loc="outside right upper", fontsize=8, frameon=False)
    fig.savefig(png, dpi=120)
    plt.close(fig)


def run(out: Path) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    rows, curves = [], {}
    for nu in POISSON_RATIOS:
        case = cantilever(nu)
        sizes, errors = [6.0, 3.0, 1.5, 0.75], []
        for h in sizes:
            body, solution = solve_cantilever(case, h)
            errors.append(relative_l2_error(body, solution, case.displacement))
            rows.append({"case": "timoshenko_cantilever", "poisson_ratio": nu, "mesh_size": h,
                         "unknowns": body.n_dofs, "l2_error": errors[-1],
                         "point_error": cantilever_tip_error(case, solution)})
            print(f"cantilever nu={nu} h={h}: L2 error {errors[-1]:.2e}, "
                  f"tip error {rows[-1]['point_error']:.2e}", flush=True)
            if nu == 0.4999 and h == 1.5:
                solution.to_meshio().write(out / "cantilever.vtu")
        curves[nu] = errors
        ccase = thick_cylinder(nu)
        for h in [0.2, 0.1]:
            body, solution = solve_thick_cylinder(ccase, h)
            rows.append({"case": "thick_cylinder", "poisson_ratio": nu, "mesh_size": h,
                         "unknowns": body.n_dofs, "l2_error": "",
                         "point_error": cylinder_radial_error(ccase, solution)})
    convergence_figure(sizes, curves, out / "convergence.png")
    with open(out / "closed_form_errors.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/fem"))
    args = parser.parse_args(argv)
    run(args.out)
    print(f"wrote {args.out}/closed_form_errors.csv, convergence.png, cantilever.vtu")


if __name__ == "__main__":
    main()
