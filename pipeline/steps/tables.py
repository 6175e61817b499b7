"""The tables over many runs: the error table, grid convergence, the error against the
reference's uncertainty, the backward-facing steps (rules verify_table, gci_table,
uncertainty_table, model_form_table, bfs_table)."""

from __future__ import annotations

import json
from pathlib import Path

from channel_format import Channel, load_channel
from pipeline import tables
from pipeline.settings import gci_settings
from pipeline.tables import first_separation_after
from pipeline.uncertainty import grid_convergence, level_uncertainties


def verify_tables(comparison_files: list[Path], out_csv: Path, out_md: Path) -> None:
    tables.write_error_tables(tables.read_rows(comparison_files), out_csv, out_md)


GCI_METRICS = ("flow_rate_m3s", "pressure_drop_pa", "x_sep_m")
LEVELS = ("fine", "medium", "small")


def _metric(summary: dict, channel: Channel, metric: str):
    if metric == "x_sep_m":
        return first_separation_after(summary, channel.x_throat_m) if summary.get("walls") \
            else None
    return summary.get(metric)


def gci_rows(channels: dict[str, Path], summaries: dict[tuple[str, str], Path],
             config: dict) -> list[dict]:
    """Grid convergence of flow rate, pressure drop and first separation point per channel
    (``channels``: name -> channel file; ``summaries``: (name, level) -> summary.json), with
    each level's own uncertainty (pipeline.uncertainty; h = sqrt(A / N) of each level)."""
    factors = gci_settings(config)
    rows = []
    for name, channel_file in channels.items():
        channel = load_channel(channel_file)
        runs = {lv: json.loads(Path(summaries[(name, lv)]).read_text()) for lv in LEVELS}
        converged = all(s["converged"] for s in runs.values())
        h = [runs[lv]["mesh"]["representative_size_m"] for lv in LEVELS]
        for metric in GCI_METRICS:
            phi = [_metric(runs[lv], channel, metric) for lv in LEVELS]
            row = {"channel": name, "metric": metric, "converged_all": converged,
                   "h_fine_m": h[0], "h_medium_m": h[1], "h_small_m": h[2]}
            if any(v is None for v in phi):
                rows.append({**row, "convergence": "not measurable"})
                continue
            result = grid_convergence(h, phi, factors.safety_factor,
                                      factors.fallback_safety_factor)
            scale = channel.min_gap_m if metric == "x_sep_m" else None
            uncertainty = level_uncertainties(result, factors.safety_factor,
                                              factors.fallback_safety_factor, scale)
            row.update({f"uncertainty_{lv}": u for lv, u in uncertainty.items()})
            rows.append({**row, **result})
    return rows


def gci_step(channels: dict[str, Path], summaries: dict[tuple[str, str], Path], config: dict,
             out_csv: Path, out_md: Path) -> None:
    tables.write_gci_tables(gci_rows(channels, summaries, config), out_csv, out_md)


def uncertainty_step(comparison_files: list[Path], gci_csv: Path, out_csv: Path,
                     out_md: Path, laminar_files: list[Path] = ()) -> None:
    """The error table with each flow-rate and separation error set against the CFD's own
    grid uncertainty at the row's level and, where a second (laminar) reference of the same
    channel and level exists, against that one too, with the spread of the two references
    (their model-form uncertainty)."""
    rows = tables.read_rows(comparison_files)
    tables.attach_uncertainty(rows, tables.read_csv(gci_csv))
    tables.attach_model_form(rows, tables.read_rows(laminar_files))
    tables.write_error_tables(rows, out_csv, out_md, with_uncertainty=True)


BFS_COLUMNS = ["channel", "code", "level", "reynolds", "status", "converged", "cells",
               "iterations", "wall_time_s", "x_r_over_s", "erturk_2008", "error",
               "convergence", "observed_order", "x_r_extrapolated", "extrapolated_error",
               "gci_fine"]


def bfs_step(runs: list[tuple[str, Path, Path]], config: dict, out_csv: Path,
             out_md: Path) -> None:
    """The backward-facing steps' reattachment lengths against Erturk (2008), a row per
    ``(code, channel file, summary.json)``, with each code's three-level study where it has
    one."""
    from pipeline.benchmarks import attach_grid_convergence, bfs_rows

    rows = bfs_rows(runs)
    factors = gci_settings(config)
    attach_grid_convergence(rows, factors.safety_factor, factors.fallback_safety_factor)
    tables.write_csv(rows, BFS_COLUMNS, out_csv)
    lines = ["# Laminar backward-facing step (expansion ratio 2) against Erturk (2008)", "",
             "x_r / S: reattachment length of the primary vortex in step heights; error: "
             "relative to Erturk's. code: `openfoam` (simpleFoam, SIMPLE) or `fe_newton` "
             "(finite elements, Newton's method). Where a code ran all three levels: the "
             "observed order of x_r/S, its Richardson extrapolation and that one's error, and "
             "the fine level's GCI (Celik et al. 2008). A run that did not converge is marked "
             "**NO** and has no x_r/S.", ""]
    lines += tables.markdown_table(BFS_COLUMNS, (
        [tables.fmt(row.get(k)) if k != "converged" or row["converged"] else "**NO**"
         for k in BFS_COLUMNS] for row in rows))
    out_md.write_text("\n".join(lines) + "\n")


def crosscode_step(channels: dict[str, Path], runs: dict[tuple[str, str, str], Path],
                   levels: list[str], config: dict, out_csv: Path, out_md: Path) -> None:
    """The two CFD codes against each other (pipeline.crosscode) on ``channels`` (name ->
    channel file) at ``levels``; ``runs``: (code, name, level) -> the run's folder (its
    summary.json and walls.csv), all three levels of both codes for the grid uncertainty."""
    from pipeline import crosscode
    from pipeline.post import read_wall_csv

    factors = gci_settings(config)
    rows = []
    for name, channel_file in channels.items():
        channel = load_channel(channel_file)
        summaries = {(code, lv): json.loads((folder / "summary.json").read_text())
                     for (code, n, lv), folder in runs.items() if n == name}
        walls = {(code, lv): read_wall_csv(folder / "walls.csv")
                 for (code, n, lv), folder in runs.items() if n == name}
        rows += crosscode.rows_for_channel(channel, summaries, walls, levels,
                                           factors.safety_factor,
                                           factors.fallback_safety_factor)
    tables.write_csv(rows, crosscode.COLUMNS, out_csv)
    out_md.write_text(crosscode.markdown(rows))
