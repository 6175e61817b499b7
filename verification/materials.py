"""What the finite-strain velum changes: the paper's baseline, its stiffness sweep and its gap
sweep under both materials (docs/theory/finite-strain.md).

    python -m verification.materials --out results/materials [--jobs 2]

writes ``comparison.csv`` and ``comparison.md`` (per run and material: the verdict, the first
closure, the volume ratio, the largest face displacement, the face's farthest reach along the
airway, the largest area change, the solver's time and Newton iterations) and
``snapshots.png`` (the baseline at the paper's Figure 4 instants, linear above, neo-Hookean
below).
"""

from __future__ import annotations

import argparse
import csv
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from reduced_model.io.case import load_case
from reduced_model.fem.hyperelastic import MATERIALS
from reduced_model.io.output import max_volume_change, summary_document
from reduced_model.runner import run_case
from reduced_model.studies.sweep import load_sweep
from verification.paper_figures import FIGURE_4_TIMES_S, _pyplot, draw_velum_row

#: The paper's case files, in the project's folder (the working directory).
CASES = Path("cases") / "paper"
#: The studies compared: (name, sweep file or None for the baseline alone, its key).
STUDIES = (("baseline", None, None),
           ("stiffness_sweep", CASES / "stiffness_sweep.yaml", "velum.youngs_modulus_pa"),
           ("constriction_sweep", CASES / "constriction_sweep.yaml", "airway.min_gap_m"))
COLUMNS = ("study", "key", "value", "material", "status", "classification", "first_closure_s",
           "volume_ratio", "max_face_displacement_m", "max_reach_m", "max_volume_change",
           "wall_time_s", "steps", "newton_iterations_per_step")


def _row(job, result) -> dict:
    study, key, value, material, _ = job
    summary = summary_document(result)
    model = result.model
    reach = max(float(np.max(model.face_points[:, 0] + r.dofs_at(model.face_dofs)[:, 0]))
                for r in result.run.records)
    return {"study": study, "key": key or "", "value": value, "material": material,
            "status": summary["status"], "classification": summary["classification"],
            "first_closure_s": summary.get("first_closure_s"),
            "volume_ratio": summary["volume_ratio"],
            "max_face_displacement_m": summary["max_face_displacement_m"],
            "max_reach_m": reach,
            "max_volume_change": summary["max_volume_change"] if "max_volume_change" in summary
            else max_volume_change(result),
            "wall_time_s": summary["wall_time_s"],
            "steps": summary["steps_accepted"] + summary["steps_rejected"],
            "newton_iterations_per_step": summary.get("newton_iterations_per_step", "")}


def _run(job) -> dict:
    return _row(job, run_case(job[4]))


def jobs_of_studies(studies=STUDIES, base_overrides=()) -> list[tuple]:
    """(study, key, value, material, case) of every run: each study under each material,
    ``base_overrides`` (--set texts) applied to all."""
    jobs = []
    for material in MATERIALS:
        override = [*base_overrides, f"velum.material={material}"]
        for study, sweep_file, key in studies:
            if sweep_file is None:
                jobs.append((study, None, "", material,
                             load_case(CASES / "baseline.yaml", overrides=override)))
                continue
            plan = load_sweep(sweep_file, overrides=override)
            for combination, case in zip(plan.combinations, plan.cases):
                jobs.append((study, key, combination[0], material, case))
    return jobs


def _fmt(value, scale=1.0, digits=3):
    if value in (None, ""):
        return "never"
    return f"{float(value) * scale:.{digits}g}"


def write_tables(rows: list[dict], table_csv: Path, table_md: Path) -> None:
    with open(table_csv, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    by = {(r["study"], str(r["value"]), r["material"]): r for r in rows}
    lines = ["# The velum's material: linear (small strain) against neo-Hookean (finite strain)",
             "", "Each cell: linear / neo-Hookean. Closure: first contact of the face with the "
             "wall; reach: the face's farthest point along the airway (the outline ends at "
             "31 mm); area change: the largest |A/A0 - 1|.", "",
             "| study | value | verdict | first closure (ms) | volume ratio | max face "
             "displacement (mm) | reach (mm) | area change | solver (s) | Newton its/step |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    seen = []
    for r in rows:
        ident = (r["study"], str(r["value"]))
        if ident in seen:
            continue
        seen.append(ident)
        lin, nh = by.get((*ident, "linear")), by.get((*ident, "neo_hookean"))
        if lin is None or nh is None:
            continue
        label = "" if not r["key"] else (f"E = {float(r['value']) / 1e3:g} kPa"
                                         if "youngs" in r["key"]
                                         else f"gap = {float(r['value']) * 1e3:g} mm")
        cells = [r["study"], label,
                 f"{lin['classification']} / {nh['classification']}",
                 f"{_fmt(lin['first_closure_s'], 1e3)} / {_fmt(nh['first_closure_s'], 1e3)}",
                 f"{_fmt(lin['volume_ratio'])} / {_fmt(nh['volume_ratio'])}",
                 f"{_fmt(lin['max_face_displacement_m'], 1e3)} / "
                 f"{_fmt(nh['max_face_displacement_m'], 1e3)}",
                 f"{_fmt(lin['max_reach_m'], 1e3)} / {_fmt(nh['max_reach_m'], 1e3)}",
                 f"{_fmt(lin['max_volume_change'], 1, 2)} / {_fmt(nh['max_volume_change'], 1, 2)}",
                 f"{_fmt(lin['wall_time_s'], 1, 2)} / {_fmt(nh['wall_time_s'], 1, 2)}",
                 f"{_fmt(nh['newton_iterations_per_step'], 1, 3)}"]
        lines.append("| " + " | ".join(cells) + " |")
    changed = [(s, v) for (s, v) in seen
               if by.get((s, v, "linear"), {}).get("classification")
               != by.get((s, v, "neo_hookean"), {}).get("classification")]
    lines += ["", f"Verdicts that change with the material: {len(changed)} of {len(seen)}."]
    table_md.write_text("\n".join(lines) + "\n")


def snapshots(results: dict, png: Path) -> None:
    plt = _pyplot()
    n = len(FIGURE_4_TIMES_S)
    fig, axes = plt.subplots(2, n, figsize=(2.3 * n, 4.8), sharey=True)
    for row, material in enumerate(MATERIALS):
        draw_velum_row(axes[row], results[material])
        axes[row][0].set_ylabel(f"{material}\ny (mm)", fontsize=8)
    fig.suptitle("The paper's baseline: linear (small-strain) velum above, neo-Hookean "
                 "(finite-strain) below", fontsize=9)
    fig.tight_layout()
    fig.savefig(png, dpi=150)
    plt.close(fig)


def materials_step(out: Path, jobs: int = 2, studies=STUDIES, base_overrides=()) -> list[dict]:
    """Run ``studies`` under both materials, write the tables and the baseline's snapshots."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    work = jobs_of_studies(studies, base_overrides)
    baselines, rows = {}, [None] * len(work)
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        pending = {k: pool.submit(_run, job) for k, job in enumerate(work)
                   if job[0] != "baseline"}
        for k, job in enumerate(work):  # the baselines here: their results draw the snapshots
            if job[0] == "baseline":
                baselines[job[3]] = run_case(job[4])
                rows[k] = _row(job, baselines[job[3]])
        for k, future in pending.items():
            rows[k] = future.result()
    write_tables(rows, out / "comparison.csv", out / "comparison.md")
    snapshots(baselines, out / "snapshots.png")
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="results/materials")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    materials_step(Path(args.out), jobs=args.jobs)
    print(f"wrote {args.out}/comparison.md, comparison.csv, snapshots.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
