"""The seed paper's Figures 4 and 5 made by this solver, and the table of the baseline's verdict
over the assumptions the paper leaves open (docs/theory/model.md).

    python -m verification.paper_figures --out results/paper [--jobs 2]

writes ``figure4.png`` (the velum at t = 0, 0.025, ..., 0.125 s, one panel each, left to
right, as the paper's Figure 4), ``figure4.csv`` (the face's outline at those times),
``figure5.png`` (flow against time for the stiffness sweep, left, and the constriction-size
sweep, right), ``assumptions.csv`` and ``assumptions.md`` (the baseline's verdict over the
switches of cases/paper/assumptions_sweep.yaml), ``flow_models.csv`` and ``flow_models.md``
(the stiffness sweep under every flow model, cases/paper/flow_model_sweep.yaml), and the
sweeps' own folders.
"""

from __future__ import annotations

import argparse
import csv
import shutil
from pathlib import Path

import numpy as np

from reduced_model.io.case import load_case
from reduced_model.runner import CaseResult, run_case
from reduced_model.studies.sweep import load_sweep, read_series, run_sweep

#: The paper's case files, in the project's folder (the working directory).
CASES = Path("cases") / "paper"
#: The instants of the paper's Figure 4.
FIGURE_4_TIMES_S = (0.0, 0.025, 0.05, 0.075, 0.1, 0.125)


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def draw_velum_row(axes, result: CaseResult, times=FIGURE_4_TIMES_S) -> list[dict]:
    """The deformed velum (its mesh, its outline) and the wall at ``times``, one axis each;
    returns the outline's points as rows {t_s, x_m, y_m}."""
    model, body = result.model, result.model.body
    records = {round(r.t_s, 9): r for r in result.run.records}
    shown = [records[round(t, 9)] for t in times if round(t, 9) in records]
    outline = body.outline
    probe = body.probe_matrix(body.displacement_basis, outline)
    nodal = body.displacement_basis.nodal_dofs
    rows = []
    wall = model.wall.points * 1e3
    for ax, record in zip(np.atleast_1d(axes), shown):
        u = record.dofs[: body.n_u]
        moved = body.mesh.p + u[nodal]
        ax.triplot(moved[0] * 1e3, moved[1] * 1e3, body.mesh.t.T, lw=0.2, color="0.6")
        edge = outline + (probe @ u).reshape(2, -1).T
        closed = np.vstack([edge, edge[:1]]) * 1e3
        ax.plot(closed[:, 0], closed[:, 1], "b-", lw=1.0)
        ax.plot(wall[:, 0], wall[:, 1], "k-", lw=2.5)
        ax.set_aspect("equal")
        ax.set_xlim(-2, 36)
        ax.set_title(f"t = {record.t_s:g} s" if record.t_s else "t = 0", fontsize=9)
        ax.set_xlabel("x (mm)", fontsize=8)
        for (x, y) in edge:
            rows.append({"t_s": record.t_s, "x_m": x, "y_m": y})
    np.atleast_1d(axes)[0].set_ylabel("y (mm)", fontsize=8)
    return rows


def figure_4(result: CaseResult, png: Path, table: Path) -> None:
    """The deformed velum (its mesh) and the wall at FIGURE_4_TIMES_S, one panel each."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(FIGURE_4_TIMES_S), figsize=(2.3 * len(FIGURE_4_TIMES_S), 2.9),
                             sharey=True, layout="constrained")
    rows = draw_velum_row(axes, result)
    fig.suptitle(f"{result.case.config['name']}: the velum from its initial (left) to its final "
                 f"(right) position, as the seed paper's Figure 4 ({result.classification})",
                 fontsize=9)
    fig.savefig(png, dpi=150)
    plt.close(fig)
    with open(table, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["t_s", "x_m", "y_m"])
        writer.writeheader()
        writer.writerows(rows)


def _series(folder: Path) -> list[tuple[dict, dict]]:
    """(row of sweep.csv, its run's series) of a finished sweep folder, in run order."""
    with open(folder / "sweep.csv") as handle:
        rows = list(csv.DictReader(handle))
    out = []
    for row in rows:
        path = folder / "runs" / f"run_{int(row['run']):04d}.csv"
        if row["status"] != "ok" or not path.exists():
            continue
        out.append((row, read_series(path)))
    return out


def figure_5(stiffness: Path, constriction: Path, png: Path) -> None:
    """Flow against time: the stiffness sweep (left), the constriction-size sweep (right)."""
    from reduced_model.studies.sweep_plots import rigid_airways_shared

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 5.2), sharey=True, layout="constrained")
    panels = ((stiffness, "velum.youngs_modulus_pa", lambda v: f"E = {v / 1e3:g} kPa",
               "influence of the velum's stiffness"),
              (constriction, "airway.min_gap_m", lambda v: f"gap = {v * 1e3:g} mm",
               "influence of the constriction's size"))
    for ax, (folder, key, label, title) in zip(axes, panels):
        runs = _series(folder)
        colours = plt.cm.viridis(np.linspace(0, 0.9, max(len(runs), 2)))
        shared = rigid_airways_shared([s for _, s in runs])
        for colour, (row, s) in zip(colours, runs):
            ax.plot(s["t_s"], s["flow_m3s"] * 1e3, color=colour,
                    label=f"{label(float(row[key]))} ({row['classification']})")
            if not shared:
                ax.plot(s["t_s"], s["rigid_flow_m3s"] * 1e3, ":", color=colour, lw=1)
        if runs and shared:
            ax.plot(runs[0][1]["t_s"], runs[0][1]["rigid_flow_m3s"] * 1e3, "k:", lw=1,
                    label="rigid airway (every run's)")
        ax.set_title(title + ("" if shared else "; dotted: each run's rigid airway"),
                     fontsize=10)
        ax.set_xlabel("t (s)")
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2,
                  frameon=False)
    axes[0].set_ylabel("volume flow Φ (L/s)")
    fig.suptitle("Simulated limitation of the volume flow, as the seed paper's Figure 5")
    fig.savefig(png, dpi=150)
    plt.close(fig)


def _ours() -> dict[str, str]:
    """The production defaults among the assumptions, as sweep.csv writes them."""
    from reduced_model import defaults
    from reduced_model.bodies import velum

    return {"velum.other_faces_pressure": str(defaults.OTHER_FACES_PRESSURE),
            "velum.load_past_separation": str(defaults.LOAD_PAST_SEPARATION),
            "velum.geometry.throat_fraction": str(velum.DEFAULT_THROAT_FRACTION),
            "velum.geometry.root_extra_gap_m": str(velum.DEFAULT_ROOT_EXTRA_GAP_M),
            "velum.geometry.attached_top_fraction": "0.0",
            "velum.damping_ratio": str(defaults.DAMPING_RATIO)}


OURS = _ours()


def same_value(written: str, ours: str) -> bool:
    """Whether a sweep.csv cell holds our value: numbers as numbers ('0' is '0.0')."""
    try:
        return float(written) == float(ours)
    except ValueError:
        return str(written) == str(ours)


def shared_by(rows: list[dict], keys: list[str], verdict: str) -> dict[str, str]:
    """The assumptions every run of ``verdict`` has in common (key -> value), when some other
    run differs in them: what that verdict needs."""
    mine = [r for r in rows if r.get("classification") == verdict]
    if not mine:
        return {}
    out = {}
    for key in keys:
        values = {str(r[key]) for r in mine}
        if len(values) == 1 and len({str(r[key]) for r in rows}) > 1:
            out[key] = values.pop()
    return out


def verdicts_by_value(rows: list[dict], keys: list[str]) -> list[str]:
    """A Markdown table: for each assumption and value, how many runs end in each verdict."""
    classes = ["apnea", "hypopnea", "flow-limited", "normal"]
    lines = ["| assumption | value | " + " | ".join(classes) + " |",
             "|---|---|" + "---|" * len(classes)]
    for key in keys:
        for value in dict.fromkeys(str(r[key]) for r in rows):
            here = [r for r in rows if str(r[key]) == value]
            counts = [str(sum(r.get("classification") == c for r in here)) for c in classes]
            mark = " (ours)" if same_value(value, OURS.get(key, "")) else ""
            lines.append(f"| {key.split('.')[-1]} | {value}{mark} | " + " | ".join(counts) + " |")
    return lines


def assumptions_table(folder: Path, table_csv: Path, table_md: Path) -> list[dict]:
    """The verdict and airflow left of every combination, the hypopnea ones listed first."""
    with open(folder / "sweep.csv") as handle:
        rows = list(csv.DictReader(handle))
    keys = [k for k in OURS if rows and k in rows[0]]
    shutil.copyfile(folder / "sweep.csv", table_csv)
    order = {"hypopnea": 0, "flow-limited": 1, "normal": 2, "apnea": 3}
    rows.sort(key=lambda r: (order.get(r.get("classification"), 9), int(r["run"])))
    short = {k: k.split(".")[-1] for k in keys}
    lines = ["| " + " | ".join(short[k] for k in keys) + " | verdict | airflow left | NED | "
             "first closure (ms) |", "|" + "---|" * (len(keys) + 4)]
    for row in rows:
        ours = all(same_value(row[k], OURS[k]) for k in keys)
        closure = row.get("first_closure_s") or ""
        closure = f"{float(closure) * 1e3:.1f}" if closure else "never"
        ratio = row.get("volume_ratio") or ""
        cells = [str(row[k]) for k in keys] + [
            f"**{row.get('classification') or row['status']}**" if ours else
            (row.get("classification") or row["status"]),
            f"{float(ratio):.2f}" if ratio else "",
            f"{float(row['negative_effort_dependence'] or 0):.2f}",
            closure]
        lines.append("| " + " | ".join(cells) + " |")
    counts = {c: sum(r.get("classification") == c for r in rows) for c in order}
    hypopnea = [r for r in rows if r.get("classification") == "hypopnea"]
    text = [f"# The baseline's verdict over the paper's open assumptions ({len(rows)} runs)", "",
            "Counts: " + ", ".join(f"{k} {v}" for k, v in counts.items()) + ".", "",
            f"{len(hypopnea)} combination(s) give the paper's hypopnea at E = 10 kPa; the bold "
            "verdict is this solver's baseline (its production defaults)." if any(
                all(same_value(r[k], OURS[k]) for k in keys) for r in rows) else
            f"{len(hypopnea)} combination(s) give the paper's hypopnea at E = 10 kPa; no "
            "combination is this solver's baseline.", ""]
    for verdict in ("hypopnea", "apnea"):
        needs = shared_by(rows, keys, verdict)
        if needs:
            text.append(f"Every {verdict} has " + ", ".join(
                f"{k.split('.')[-1]} = {v}" for k, v in needs.items()) + ".")
    text += ["", "## The verdicts per assumption", "", *verdicts_by_value(rows, keys), "",
             "## Every combination", "", *lines, ""]
    table_md.write_text("\n".join(text))
    return rows


def flow_model_table(folder: Path, table_csv: Path, table_md: Path) -> list[dict]:
    """The stiffness sweep under every flow model: per E (rows) and model (columns) the
    verdict, the airflow left of the same model's rigid airway, NED and the first closure."""
    with open(folder / "sweep.csv") as handle:
        rows = list(csv.DictReader(handle))
    shutil.copyfile(folder / "sweep.csv", table_csv)
    models = list(dict.fromkeys(r["flow.model"] for r in rows))
    stiffnesses = sorted({float(r["velum.youngs_modulus_pa"]) for r in rows})
    cell = {(float(r["velum.youngs_modulus_pa"]), r["flow.model"]): r for r in rows}

    def text(row: dict | None) -> str:
        if row is None:
            return "not run"
        if row["status"] != "ok":
            return f"**{row['status']}**"
        parts = [row["classification"], f"{float(row['volume_ratio']):.3f}",
                 f"NED {float(row['negative_effort_dependence'] or 0):.2f}"]
        if row.get("first_closure_s"):
            parts.append(f"closes at {float(row['first_closure_s']) * 1e3:.1f} ms")
        return ", ".join(parts)

    lines = ["# What the verdict owes to the flow theory", "",
             "The paper's stiffness sweep (`cases/paper/flow_model_sweep.yaml`) under every flow "
             "model: the verdict, the airflow left of the same model's rigid airway, the negative "
             "effort dependence and the first closure.", "",
             "| E (kPa) | " + " | ".join(f"`{m}`" for m in models) + " |",
             "|---|" + "---|" * len(models)]
    for stiffness in stiffnesses:
        lines.append(f"| {stiffness / 1e3:g} | "
                     + " | ".join(text(cell.get((stiffness, m))) for m in models) + " |")
    split = [s for s in stiffnesses
             if len({(cell.get((s, m)) or {}).get("classification") for m in models}) > 1]
    lines += ["", "The models disagree on the verdict at E = "
              + ", ".join(f"{s / 1e3:g} kPa" for s in split) + "." if split else
              "Every model gives the same verdict at every stiffness.", ""]
    table_md.write_text("\n".join(lines))
    return rows


SWEEPS = {name: CASES / f"{name}.yaml"
          for name in ("stiffness_sweep", "constriction_sweep", "assumptions_sweep",
                       "flow_model_sweep")}


def paper_step(out: Path, jobs: int = 2, base_overrides=(), sweeps=None) -> None:
    """Run the baseline and the three sweeps (``sweeps``: name -> sweep file, SWEEPS by
    default), draw the figures, write the table."""
    sweeps = {**SWEEPS, **(sweeps or {})}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    result = run_case(load_case(CASES / "baseline.yaml", overrides=list(base_overrides)))
    figure_4(result, out / "figure4.png", out / "figure4.csv")
    folders = {}
    for name, sweep_file in sweeps.items():
        folder = folders[name] = out / name
        shutil.rmtree(folder, ignore_errors=True)
        plan = load_sweep(sweep_file, overrides=base_overrides)
        run_sweep(plan, folder, jobs=jobs, progress=False)
    figure_5(folders["stiffness_sweep"], folders["constriction_sweep"], out / "figure5.png")
    assumptions_table(folders["assumptions_sweep"], out / "assumptions.csv",
                      out / "assumptions.md")
    flow_model_table(folders["flow_model_sweep"], out / "flow_models.csv", out / "flow_models.md")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/paper")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    paper_step(Path(args.out), jobs=args.jobs)
    print(f"wrote {args.out}/figure4.png, figure5.png, assumptions.md, flow_models.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
