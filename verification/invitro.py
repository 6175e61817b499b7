"""The seed paper's in-vitro set-up (sec. 6, Figs. 6-7) run by the reduced solver
(cases/invitro/latex_cylinder.yaml; docs/invitro.md):

    python -m verification.invitro --out results/invitro [--jobs 2]

writes ``figure7.png`` / ``figure7.csv`` (the paper's Fig. 7 side by side: dp and flow against
time at a low effort and at the case's, about 1000 Pa, with the case's flow model and with the
viscous one), ``closed_form.md`` (the inflated thin
ring against its closed forms), ``pressure_gap_sweep/`` (the sweep of the water's pressure and
the gap, cases/invitro/pressure_gap_sweep.yaml) with ``limitation_map.png`` (the airflow left
over them, where the hypopnea begins) and ``invitro.md`` gathering the tables.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from reduced_model.io.case import load_case
from reduced_model.fem import ElasticBody, Pressure, Roller
from reduced_model.bodies.ring import DEFAULTS, quarter_ring, thin_ring_stretch
from reduced_model.runner import run_case
from reduced_model.studies.sweep import load_sweep, run_sweep

#: The in-vitro set-up's case files, in the project's folder (the working directory).
CASES = Path("cases") / "invitro"
CASE = CASES / "latex_cylinder.yaml"
SWEEP = CASES / "pressure_gap_sweep.yaml"
#: The two efforts of the paper's Fig. 7: low (the flow follows dp) and the case's own peak
#: (about 1000 Pa, where the latex collapses and the flow is limited).
LOW_EFFORT_PA = 100.0
#: Closed-form checks: the inflated free ring at these pressures, each material, on the
#: default mesh (two elements through the wall).
CLOSED_FORM_PRESSURES_PA = (1500.0, 8000.0)


#: The flow theory the CFD favours on the ring's shapes (docs/invitro.md: the paper's lets
#: through twice the CFD's flow there, the viscous one within 4-6 %), drawn beside the case's.
SECOND_FLOW_MODEL = "viscous"


def figure7_runs(low_effort_pa: float = LOW_EFFORT_PA) -> dict:
    """{"low": result, "high": result} of the case at the low effort and at its own, and
    the same with SECOND_FLOW_MODEL ("low_viscous", "high_viscous")."""
    runs = {}
    for suffix, extra in (("", []), (f"_{SECOND_FLOW_MODEL}", [f"flow.model={SECOND_FLOW_MODEL}"])):
        runs[f"low{suffix}"] = run_case(load_case(
            CASE, overrides=[f"drive.pmax_pa={low_effort_pa}", *extra]))
        runs[f"high{suffix}"] = run_case(load_case(CASE, overrides=extra))
    return runs


def _series(result) -> dict:
    records = result.run.records
    return {"t_s": np.array([r.t_s for r in records]),
            "dp_pa": np.array([r.dp_pa for r in records]),
            "flow_m3s": np.array([r.flow.flow_m3s for r in records]),
            "rigid_flow_m3s": np.array([r.rigid_flow_m3s for r in records]),
            "min_gap_m": np.array([r.flow.area_min_m2 for r in records])
            / result.model.params.flow.depth_m,
            "cavity_pressure_pa": np.array([r.cavity_pressure_pa for r in records])}


def write_figure7(runs: dict, png: Path, table: Path) -> None:
    """Dp (top) and flow (bottom) against time, low effort left, high right, as the paper's
    Fig. 7; the rigid (undeformed) ring's flow dotted."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(10, 6.6), sharex=True, layout="constrained")
    rows = []
    for col, key in enumerate(("low", "high")):
        result = runs[key]
        s = _series(result)
        m = result.measures
        axes[0, col].plot(s["t_s"], s["dp_pa"], "r-")
        axes[0, col].set_ylabel("Δp (Pa)")
        axes[0, col].set_title(f"{'Left' if col == 0 else 'Right'}: pmax = "
                               f"{result.case.get('drive.pmax_pa'):g} Pa, "
                               f"{result.classification}\nairflow left "
                               f"{m['volume_ratio']:.2f}, peak flow / rigid "
                               f"{m['flow_ratio']:.2f}", fontsize=9)
        model = result.case.get("flow.model")
        axes[1, col].plot(s["t_s"], s["flow_m3s"] * 1e3, "b-", label=f"deforming ring ({model})")
        axes[1, col].plot(s["t_s"], s["rigid_flow_m3s"] * 1e3, "b:", label="ring kept rigid")
        second = runs.get(f"{key}_{SECOND_FLOW_MODEL}")
        if second is not None:
            v = _series(second)
            axes[1, col].plot(v["t_s"], v["flow_m3s"] * 1e3, "g-",
                              label=f"deforming ring ({SECOND_FLOW_MODEL}, "
                              f"{second.classification})")
            axes[1, col].plot(v["t_s"], v["rigid_flow_m3s"] * 1e3, "g:",
                              label=f"kept rigid ({SECOND_FLOW_MODEL})")
            for k in range(len(v["t_s"])):
                rows.append({"run": f"{key}_{SECOND_FLOW_MODEL}",
                             **{name: float(x[k]) for name, x in v.items()}})
        axes[1, col].set_xlabel("t (s)")
        axes[1, col].set_ylabel("flow Φ (L/s)")
        axes[1, col].legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.2),
                            ncol=2, frameon=False)
        for k in range(len(s["t_s"])):
            rows.append({"run": key, **{name: float(v[k]) for name, v in s.items()}})
    fig.suptitle("The in-vitro set-up, reduced model (cf. the seed paper's Fig. 7): "
                 "latex ring, water enclosed at 500 Pa, gap 0.25 mm", fontsize=9)
    fig.savefig(png, dpi=140)
    plt.close(fig)
    with open(table, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def inflated_ring_check(material: str, pressure_pa: float,
                        mesh_size_m: float = DEFAULTS["mesh_size_m"]) -> dict:
    """The free inflated ring (a quarter held by symmetry, a roller on each cut) of the case's
    latex against the thin ring's membrane law (the mid-surface's hoop stretch) and T = p r
    (the hoop force, the reaction on the cut y = 0, against p times the inner radius the
    pressure acts on, deformed for the follower pressure of the neo-Hookean ring)."""
    R, t = DEFAULTS["radius_m"], DEFAULTS["thickness_m"]
    E, nu = DEFAULTS["youngs_modulus_pa"], DEFAULTS["poisson_ratio"]
    outline, _, inner, cut_y0, cut_x0 = quarter_ring(R, t, mesh_size_m)
    body = ElasticBody(outline, E, nu, mesh_size_m, material=material)
    solution = body.solve_static({inner: Pressure(pressure_pa), cut_y0: Roller(),
                                  cut_x0: Roller()},
                                 load_steps=1 if material == "linear" else 4)
    r_mid = R - t / 2
    angles = np.deg2rad(np.linspace(5, 85, 9))
    points = r_mid * np.column_stack([np.cos(angles), np.sin(angles)])
    stretch = np.linalg.norm(points + solution.displacement(points), axis=1) / r_mid
    expected = thin_ring_stretch(pressure_pa, E, nu, t, R, material)
    force = body.internal_force(solution.dofs)
    y_dofs = body.displacement_basis.get_dofs(body.edge_facets(cut_y0)).all("u^2")
    hoop = -float(force[y_dofs].sum())
    inner_point = np.array([[R - t, 0.0]])
    r_inner = R - t if material == "linear" else float(np.linalg.norm(
        inner_point + solution.displacement(inner_point)))
    return {"material": material, "pressure_pa": pressure_pa,
            "stretch_fe": float(np.mean(stretch) - 1), "stretch_closed_form": expected - 1,
            "stretch_error": float(np.abs((stretch - 1) / (expected - 1) - 1).max()),
            "hoop_force_n_per_m": hoop, "p_r_inner": pressure_pa * r_inner,
            "hoop_error": hoop / (pressure_pa * r_inner) - 1}


def closed_form_rows(mesh_size_m: float = DEFAULTS["mesh_size_m"]) -> list[dict]:
    """:func:`inflated_ring_check` for each material at CLOSED_FORM_PRESSURES_PA."""
    return [inflated_ring_check(material, pressure, mesh_size_m)
            for material in ("linear", "neo_hookean") for pressure in CLOSED_FORM_PRESSURES_PA]


def limitation_map(rows: list[dict], png: Path) -> None:
    """The airflow left (volume ratio) over the water's pressure and the gap, the hypopnea
    line (0.5) drawn: where the limitation begins."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = [r for r in rows if r["status"] == "ok"]
    p = np.array([float(r["ring.internal_pressure_pa"]) for r in ok])
    g = np.array([float(r["airway.min_gap_m"]) for r in ok]) * 1e3
    v = np.array([float(r["volume_ratio"]) for r in ok])
    fig, ax = plt.subplots(figsize=(6, 4.4))
    ps, gs = np.unique(p), np.unique(g)
    if len(ps) > 1 and len(gs) > 1 and len(ok) == len(ps) * len(gs):
        grid = np.full((len(gs), len(ps)), np.nan)
        for pi, gi, vi in zip(p, g, v):
            grid[np.searchsorted(gs, gi), np.searchsorted(ps, pi)] = vi
        filled = ax.contourf(ps, gs, grid, levels=np.linspace(0, 1, 11), cmap="viridis")
        fig.colorbar(filled, ax=ax, label="airflow left (volume ratio)")
        line = ax.contour(ps, gs, grid, levels=[0.5], colors="w", linewidths=2)
        ax.clabel(line, fmt={0.5: "hypopnea 0.5"}, fontsize=8)
    ax.scatter(p, g, c="k", s=12)
    for pi, gi, r in zip(p, g, ok):
        ax.annotate(r["classification"][:4], (pi, gi), fontsize=6, xytext=(3, 3),
                    textcoords="offset points", color="w")
    from matplotlib.ticker import NullFormatter

    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xticks(ps, [f"{v:g}" for v in ps])
    ax.set_yticks(gs, [f"{v:g}" for v in gs])
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.yaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("water pressure at rest, ring.internal_pressure_pa (Pa)")
    ax.set_ylabel("gap at rest, airway.min_gap_m (mm)")
    ax.set_title("In-vitro ring, dp rising to 1000 Pa: where the flow is limited", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=140)
    plt.close(fig)


def _table(rows, columns, formats) -> list[str]:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        lines.append("| " + " | ".join(f(r) for f in formats) + " |")
    return lines


def write_report(runs: dict, closed: list[dict], sweep_rows: list[dict], md: Path) -> None:
    lines = ["# The in-vitro set-up (seed paper, sec. 6): latex ring, reduced model", "",
             "Made by `python -m verification.invitro` (`snakemake invitro`, run by `make "
             "verify`); the model, its defaults and their sources: docs/invitro.md.", "",
             "## The inflated thin ring against its closed forms", "",
             "Free ring (a quarter held by symmetry), the case's latex, the default mesh. "
             "Stretch: the mid-surface's hoop stretch - 1 against the thin ring's membrane law "
             "(reduced_model.bodies.ring.thin_ring_stretch); hoop force: the reaction on the "
             "symmetry cut against T = p r, r the inner radius the pressure acts on (deformed for "
             "the follower pressure of the neo-Hookean ring).", ""]
    lines += _table(closed, ["material", "p (Pa)", "stretch FE", "closed form", "error",
                             "T FE (N/m)", "p r (N/m)", "error"],
                    [lambda r: r["material"], lambda r: f"{r['pressure_pa']:g}",
                     lambda r: f"{r['stretch_fe']:.5f}",
                     lambda r: f"{r['stretch_closed_form']:.5f}",
                     lambda r: f"{r['stretch_error']:.2%}",
                     lambda r: f"{r['hoop_force_n_per_m']:.4f}",
                     lambda r: f"{r['p_r_inner']:.4f}", lambda r: f"{r['hoop_error']:+.2e}"])
    lines += ["", "## Figure 7 side by side", ""]
    for key in [k for k in ("low", "high", f"low_{SECOND_FLOW_MODEL}",
                            f"high_{SECOND_FLOW_MODEL}") if k in runs]:
        result = runs[key]
        s = _series(result)
        m = result.measures
        lines.append(f"- {key.split('_')[0]} effort, pmax = "
                     f"{result.case.get('drive.pmax_pa'):g} Pa, flow.model "
                     f"{result.case.get('flow.model')}: "
                     f"**{result.classification}**, airflow left {m['volume_ratio']:.3f}, "
                     f"peak flow {m['peak_flow_m3s'] * 1e3:.3f} L/s (rigid "
                     f"{m['rigid_peak_flow_m3s'] * 1e3:.3f}), smallest gap "
                     f"{s['min_gap_m'].min() * 1e3:.3f} mm, water pressure up to "
                     f"{s['cavity_pressure_pa'].max():.0f} Pa, solver "
                     f"{result.run.wall_time_s:.1f} s")
    lines += ["", "![Figure 7](figure7.png)", "",
              "## Where the limitation begins: water pressure x gap", "",
              "cases/invitro/pressure_gap_sweep.yaml, dp rising to 1000 Pa; airflow left "
              "(volume ratio) and verdict.", ""]
    pressures = sorted({float(r["ring.internal_pressure_pa"]) for r in sweep_rows})
    gaps = sorted({float(r["airway.min_gap_m"]) for r in sweep_rows})
    by = {(float(r["ring.internal_pressure_pa"]), float(r["airway.min_gap_m"])): r
          for r in sweep_rows}
    lines.append("| gap (mm) \\ water (Pa) | " + " | ".join(f"{p:g}" for p in pressures) + " |")
    lines.append("|" + "---|" * (len(pressures) + 1))
    for g in gaps:
        cells = []
        for p in pressures:
            r = by.get((p, g))
            cells.append("–" if r is None or r["status"] != "ok" else
                         f"{float(r['volume_ratio']):.2f} {r['classification']}")
        lines.append(f"| {g * 1e3:g} | " + " | ".join(cells) + " |")
    lines += ["", "![limitation map](pressure_gap_sweep/limitation_map.png)", ""]
    md.write_text("\n".join(lines) + "\n")


def invitro_step(out: Path, jobs: int = 1, progress: bool = False) -> None:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = figure7_runs()
    write_figure7(runs, out / "figure7.png", out / "figure7.csv")
    closed = closed_form_rows()
    sweep_dir = out / "pressure_gap_sweep"
    rows = run_sweep(load_sweep(SWEEP), sweep_dir, jobs=jobs, progress=progress)
    limitation_map(rows, sweep_dir / "limitation_map.png")
    write_report(runs, closed, rows, out / "invitro.md")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/invitro"))
    parser.add_argument("--jobs", type=int, default=1)
    args = parser.parse_args(argv)
    invitro_step(args.out, jobs=args.jobs, progress=True)
    print(f"wrote {args.out}/invitro.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
