"""The pipeline's tables: reduced-vs-CFD errors (CSV and Markdown), grid convergence, and the
errors set against the CFD's own grid uncertainty."""

from __future__ import annotations

import csv
import json
from pathlib import Path

ERROR_COLUMNS = [
    "channel", "flow_model", "production", "level", "reference", "status", "converged", "model",
    "reynolds", "mesh_kind",
    "cells", "iterations", "wall_time_s", "pressure_roughness", "y_plus_max",
    "flow_rate_fluctuation", "flow_rate_cfd_m3s", "flow_rate_reduced_m3s", "flow_rate_error",
    "pressure_drop_cfd_pa", "x_sep_cfd_m", "x_sep_reduced_m", "separation_error_gaps",
    "cfd_area_ratio", "separation_ratio_reduced", "pressure_rms_error", "pressure_max_error",
    "velum_force_cfd_n", "velum_force_reduced_n", "velum_force_error", "tip_uy_cfd_m",
    "tip_uy_reduced_m", "velum_response_error", "face_displacement_rms_error",
    "validity_warnings", "flow_model_note"]
#: The metrics shown side by side per flow model.
SIDE_BY_SIDE = ("flow_rate_error", "separation_error_gaps", "pressure_rms_error",
                "pressure_max_error", "velum_force_error", "velum_response_error",
                "face_displacement_rms_error")
UNCERTAINTY_COLUMNS = ["flow_rate_cfd_uncertainty", "flow_rate_verdict",
                       "separation_cfd_uncertainty_gaps", "separation_verdict",
                       "status_laminar", "flow_rate_error_laminar", "model_form_flow_uncertainty",
                       "separation_error_gaps_laminar", "model_form_separation_gaps"]
GCI_COLUMNS = ["channel", "metric", "observed_order", "extrapolated", "gci_fine", "convergence",
               "converged_all", "phi_coarse", "phi_medium", "phi_fine", "uncertainty_small",
               "uncertainty_medium", "uncertainty_fine", "r21", "r32", "h_small_m",
               "h_medium_m", "h_fine_m"]


def first_separation_after(summary: dict, x_throat: float) -> float | None:
    """The first separation point (m) at or downstream of the throat on either wall of a CFD
    summary (summary.json's ``walls``), or None where the flow stays attached."""
    points = [x for wall in summary["walls"].values() for x in wall["separation_m"]
              if x >= x_throat]
    return min(points) if points else None


def fmt(value) -> str:
    if value is None or value == "":
        return ""
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def markdown_table(columns: list[str], cell_rows) -> list[str]:
    """A Markdown table's lines: the header of ``columns``, then a line per row of cells."""
    return (["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
            + ["| " + " | ".join(cells) + " |" for cells in cell_rows])


def write_csv(rows: list[dict], columns: list[str], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})


def read_rows(comparison_files) -> list[dict]:
    """The rows of comparison.json files (each a list of rows, one per flow model)."""
    rows = []
    for f in comparison_files:
        content = json.loads(Path(f).read_text())
        rows += content if isinstance(content, list) else [content]
    return rows


def read_csv(path: Path) -> list[dict]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


def side_by_side(rows: list[dict], metric: str) -> list[str]:
    """A Markdown table of one metric: a line per channel and level, a column per flow model
    (the production model first); runs whose CFD did not converge are marked **NO**."""
    models = list(dict.fromkeys(r.get("flow_model") for r in rows))
    production = {r.get("flow_model") for r in rows if r.get("production")}
    runs = list(dict.fromkeys((r["channel"], r.get("level")) for r in rows))
    table = {(r["channel"], r.get("level"), r.get("flow_model")): r for r in rows}
    header = [f"{m} (production)" if m in production else str(m) for m in models]
    lines = [f"### {metric}", "", "| channel | level | CFD status | " + " | ".join(header)
             + " |", "|---|---|---|" + "---|" * len(models)]
    for name, level in runs:
        first = next(table[(name, level, m)] for m in models if (name, level, m) in table)
        cells = [fmt(table.get((name, level, m), {}).get(metric)) or "–" for m in models]
        status = fmt(first.get("status")) + ("" if first.get("converged") else " **NO**")
        label = name if first.get("converged") else f"**{name}**"
        lines.append(f"| {label} | {fmt(level)} | {status} | " + " | ".join(cells) + " |")
    return lines + [""]


def write_error_tables(rows: list[dict], csv_path: Path, md_path: Path,
                       with_uncertainty: bool = False) -> None:
    """errors.csv and errors.md; an unconverged run is flagged in both and in its status."""
    columns = ERROR_COLUMNS + (UNCERTAINTY_COLUMNS if with_uncertainty else [])
    write_csv(rows, columns, csv_path)
    shown = ["channel", "flow_model", "level", "status", "converged", "model", "reynolds",
             "mesh_kind",
             "cells", "iterations", "wall_time_s", "pressure_roughness", "y_plus_max",
             "flow_rate_fluctuation",
             "flow_rate_error", "separation_error_gaps", "cfd_area_ratio",
             "separation_ratio_reduced", "pressure_rms_error", "pressure_max_error",
             "velum_force_error"]
    for optional in ("validity_warnings", "flow_model_note"):
        if any(row.get(optional) for row in rows):
            shown.append(optional)
    text = ("Errors of the reduced flow theory at the CFD's own pressure drop "
            "(pipeline/compare.py). Rows whose CFD did not converge are marked **NO** and must "
            "not be read as agreement.")
    if with_uncertainty:
        shown += UNCERTAINTY_COLUMNS
        text += (" The uncertainty columns hold the CFD's own discretization uncertainty at the "
                 "row's level, from the grid-convergence study (results/convergence/gci.csv); "
                 "an error within it is not evidence of agreement, and where they are empty "
                 "that uncertainty was not measured. The *_laminar columns judge the reduced "
                 "model against the second reference (transient laminar, time-averaged, on "
                 "the same mesh); model_form_* is the spread of the two references, "
                 "|laminar - primary| (flow over the primary's, separation in minimum gaps): "
                 "the reference's own model-form uncertainty.")
    lines = ["# Reduced model vs CFD", "", text, "", "## The flow models side by side", "",
             "Each flow model of reduced_model/flow on the same CFD answers (errors as "
             "fractions of the CFD flow rate, of dp, of dp L w, or in minimum gaps); – : the "
             "model has no answer there (flow_model_note in the full table).", ""]
    for metric in SIDE_BY_SIDE:
        lines += side_by_side(rows, metric)
    lines += ["## Every row", "", "| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for row in rows:
        cells = [fmt(row.get(k)) for k in shown]
        if not row.get("converged"):
            cells[0] = f"**{cells[0]}**"
        lines.append("| " + " | ".join(cells) + " |")
    md_path.parent.mkdir(parents=True, exist_ok=True)
    md_path.write_text("\n".join(lines) + "\n")


def write_gci_tables(rows: list[dict], out_csv: Path, out_md: Path) -> None:
    write_csv(rows, GCI_COLUMNS, out_csv)
    lines = ["# Grid convergence (Celik et al. 2008)", "",
             "small, medium, fine: every cell size halved; h = sqrt(A/N). uncertainty_small: "
             "relative error estimate of the small level (x_sep in minimum gaps).", "",
             "| channel | metric | p | extrapolated | GCI fine | convergence | all converged | "
             "uncertainty small |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append("| " + " | ".join(fmt(r.get(k)) for k in (
            "channel", "metric", "observed_order", "extrapolated", "gci_fine", "convergence",
            "converged_all", "uncertainty_small")) + " |")
    out_md.write_text("\n".join(lines) + "\n")


def attach_uncertainty(rows: list[dict], gci_rows: list[dict]) -> None:
    """Add ``flow_rate_cfd_uncertainty`` / ``separation_cfd_uncertainty_gaps`` and a verdict:
    'beyond CFD uncertainty' when |error| exceeds it, 'within CFD uncertainty' otherwise (an
    error that small is not evidence of agreement). ``gci_rows`` as read from gci.csv."""
    table = {(r["channel"], r["metric"]): r for r in gci_rows}
    for row in rows:
        for metric, error_key, key in (("flow_rate_m3s", "flow_rate_error", "flow_rate"),
                                       ("x_sep_m", "separation_error_gaps", "separation")):
            entry = table.get((row["channel"], metric))
            level = row.get("level")
            if not entry or not entry.get(f"uncertainty_{level}") or row.get(error_key) is None:
                continue
            if str(entry.get("converged_all")) != "True":
                row[f"{key}_verdict"] = "CFD uncertainty unknown (a grid level did not converge)"
                continue
            u = float(entry[f"uncertainty_{level}"])
            suffix = "_gaps" if key == "separation" else ""
            row[f"{key}_cfd_uncertainty{suffix}"] = u
            row[f"{key}_verdict"] = ("beyond CFD uncertainty" if abs(row[error_key]) > u
                                     else "within CFD uncertainty")


def attach_model_form(rows: list[dict], laminar_rows: list[dict]) -> None:
    """Add the second (laminar) reference's errors to the primary rows of the same channel and
    level, and the spread of the two references: ``model_form_flow_uncertainty`` =
    |Q_laminar - Q_primary| / |Q_primary|, ``model_form_separation_gaps`` = |x_laminar -
    x_primary| / h0 (from the separation errors, which share the reduced model's point)."""
    table = {(r["channel"], r["level"], r.get("flow_model")): r for r in laminar_rows}
    for row in rows:
        other = table.get((row["channel"], row["level"], row.get("flow_model")))
        if other is None:
            continue
        row["status_laminar"] = other.get("status")
        row["flow_rate_error_laminar"] = other.get("flow_rate_error")
        row["separation_error_gaps_laminar"] = other.get("separation_error_gaps")
        usable = row.get("converged") and other.get("converged")
        q1, q2 = row.get("flow_rate_cfd_m3s"), other.get("flow_rate_cfd_m3s")
        if usable and q1 and q2 is not None:
            row["model_form_flow_uncertainty"] = abs(q2 - q1) / abs(q1)
        s1, s2 = row.get("separation_error_gaps"), other.get("separation_error_gaps")
        if usable and s1 is not None and s2 is not None:
            row["model_form_separation_gaps"] = abs(s1 - s2)
