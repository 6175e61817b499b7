"""Published benchmarks the CFD reference is validated on.

Laminar flow over a backward-facing step of expansion ratio 2 (inlet height = step height
S = H/2), Re = U H / nu with U the mean inlet velocity: the primary vortex's reattachment
length on the lower wall, in step heights, from Erturk (2008, Computers & Fluids 37:633,
Table 1), computed on a very fine grid with the inlet at the step and a parabolic profile.
"""

from __future__ import annotations

import json
from pathlib import Path

from channel_format import Channel, load_channel

ERTURK_2008_REATTACHMENT_S = {100: 2.922, 200: 4.982, 300: 6.761, 400: 8.237, 500: 9.420,
                              600: 10.349, 800: 11.834, 1000: 13.121}


def step_of(channel: Channel) -> tuple[float, float]:
    """(x, height S) of the lower wall's first vertical piece that widens the channel."""
    for a, b in zip(channel.lower[:-1], channel.lower[1:]):
        if a[0] == b[0] and b[1] < a[1]:
            return float(a[0]), float(a[1] - b[1])
    raise ValueError(f"{channel.name}: no backward-facing step on the lower wall")


def reattachment_length(summary: dict, channel: Channel) -> float | None:
    """x_r / S of the primary vortex: its reattachment on the lower wall, the first one more
    than S/2 downstream of the step (the corner's secondary eddy, 0.11-0.14 S long at Re
    100-400 here, has its own separation and reattachment closer to the step)."""
    if not summary.get("walls"):
        return None
    x_step, height = step_of(channel)
    points = [x for x in summary["walls"]["lower"]["reattachment_m"]
              if x > x_step + 0.5 * height]
    return (min(points) - x_step) / height if points else None


def bfs_rows(runs: list[tuple[str, Path, Path]]) -> list[dict]:
    """A row per run ``(code, channel file, summary.json)``: its reattachment length against
    Erturk's."""
    rows = []
    for code, channel_file, summary_file in runs:
        channel = load_channel(channel_file)
        summary = json.loads(Path(summary_file).read_text())
        reynolds = round(channel.flow_rate_m3s / (channel.depth_m * channel.inlet_height_m)
                         * (channel.inlet_height_m + step_of(channel)[1])
                         / channel.kinematic_viscosity_m2_s)
        x_r = reattachment_length(summary, channel) if summary["converged"] else None
        reference = ERTURK_2008_REATTACHMENT_S.get(reynolds)
        rows.append({"channel": channel.name, "code": code, "level": summary.get("level"),
                     "reynolds": reynolds, "status": summary["status"],
                     "converged": summary["converged"], "cells": summary["cells"],
                     "iterations": summary["iterations"], "wall_time_s": summary["wall_time_s"],
                     "h_m": (summary.get("mesh") or {}).get("representative_size_m"),
                     "x_r_over_s": x_r, "erturk_2008": reference,
                     "error": (x_r - reference) / reference if x_r and reference else None})
    return rows


def attach_grid_convergence(rows: list[dict], safety_factor: float,
                            fallback_safety_factor: float) -> None:
    """Each code's three-level study of each channel's x_r/S (Celik et al. 2008,
    :func:`pipeline.uncertainty.grid_convergence`): the observed order, the Richardson
    extrapolation and its error against Erturk's, and the fine level's GCI, on every row of
    that code and channel (empty where a level is missing or did not converge)."""
    from pipeline.uncertainty import grid_convergence

    groups: dict[tuple[str, str], dict[str, dict]] = {}
    for row in rows:
        groups.setdefault((row["code"], row["channel"]), {})[row["level"]] = row
    for levels in groups.values():
        study = [levels.get(lv) for lv in ("fine", "medium", "small")]
        if any(r is None or r["x_r_over_s"] is None or not r["h_m"] for r in study):
            continue
        result = grid_convergence([r["h_m"] for r in study], [r["x_r_over_s"] for r in study],
                                  safety_factor, fallback_safety_factor)
        extrapolated, reference = result["extrapolated"], study[0]["erturk_2008"]
        for row in levels.values():
            row.update({"convergence": result["convergence"],
                        "observed_order": result["observed_order"],
                        "x_r_extrapolated": extrapolated,
                        "extrapolated_error": (extrapolated - reference) / reference
                        if extrapolated is not None and reference else None,
                        "gci_fine": result["gci_fine"]})
