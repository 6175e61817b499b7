"""Code to code: the OpenFOAM reference against the finite-element Newton code on the same
laminar channels, levels, walls and boundary conditions (rule crosscode_table).

Per channel and level: the relative differences of the flow rate and the pressure drop
(fe / openfoam − 1), the difference of the first separation point past the throat in
minimum gaps, and the RMS of the wall pressures' difference over the pressure drop (both
walls, each code's profile interpolated in arc length onto the other's faces). Beside each,
each code's own grid uncertainty at that level (:func:`pipeline.uncertainty.level_uncertainties`
of its three-level study) and their combination √(u₁² + u₂²): two codes that solve the same
equations agree when their difference is within it, or within what the files resolve
(:data:`RESOLUTION`).
"""

from __future__ import annotations

import math

import numpy as np

from channel_format import Channel
from pipeline.tables import first_separation_after
from pipeline.uncertainty import LEVELS_FINE_TO_COARSE, grid_convergence, level_uncertainties

CODES = ("openfoam", "fe_newton")
#: metric -> (how its difference is taken, what it is called in the columns)
METRICS = {"flow_rate_m3s": "flow_rate", "pressure_drop_pa": "pressure_drop",
           "x_sep_m": "separation"}


#: The smallest relative difference of a flow rate or a pressure drop the runs' files resolve:
#: OpenFOAM writes its fields with 8 significant digits (``writePrecision 8`` in
#: pipeline/foam/templates/system/controlDict), so a flux summed from them carries relative
#: errors of order 1e-8; a difference below 1e-7 is agreement whatever the grid uncertainties.
RESOLUTION = {"flow_rate": 1e-7, "pressure_drop": 1e-7, "separation": 0.0}


def metric(summary: dict, channel: Channel, name: str) -> float | None:
    """A converged run's value of a metric (None for a run that did not converge)."""
    if not summary.get("converged") or not summary.get("walls"):
        return None
    if name == "x_sep_m":
        return first_separation_after(summary, channel.x_throat_m)
    return summary.get(name)


def difference(fe: float | None, openfoam: float | None, name: str,
               channel: Channel) -> float | None:
    """fe − openfoam: relative for flow rate and pressure drop, in minimum gaps for the
    separation point."""
    if fe is None or openfoam is None:
        return None
    if name == "x_sep_m":
        return (fe - openfoam) / channel.min_gap_m
    return fe / openfoam - 1 if openfoam else None


def wall_pressure_rms(fe_walls: dict, openfoam_walls: dict, dp_pa: float) -> float | None:
    """RMS over both walls' faces of p_fe − p_openfoam, over |Δp|: each code's profile
    interpolated in arc length onto the other's faces within their common span, both ways
    pooled (so neither code's faces weigh more)."""
    if not fe_walls or not openfoam_walls or not dp_pa:
        return None
    squares = []
    for wall in ("lowerWall", "upperWall"):
        a, b = fe_walls.get(wall), openfoam_walls.get(wall)
        if a is None or b is None:
            return None
        for (s, p), (s_other, p_other) in (((a["s_m"], a["p_pa"]), (b["s_m"], b["p_pa"])),
                                            ((b["s_m"], b["p_pa"]), (a["s_m"], a["p_pa"]))):
            inside = (s >= s_other.min()) & (s <= s_other.max())
            squares.append((p[inside] - np.interp(s[inside], s_other, p_other)) ** 2)
    return float(np.sqrt(np.mean(np.concatenate(squares)))) / abs(dp_pa)


def uncertainties(runs: dict[str, dict], h_m: dict[str, float], channel: Channel,
                  safety_factor: float, fallback_safety_factor: float) -> dict:
    """{metric: {level: uncertainty}} from one code's three levels (``runs``: level ->
    summary): relative for flow rate and pressure drop, in minimum gaps for the separation
    point; a metric without three converged values has none."""
    out = {}
    for name in METRICS:
        values = [metric(runs.get(lv) or {}, channel, name) for lv in LEVELS_FINE_TO_COARSE]
        if any(v is None for v in values) or any(not h_m.get(lv) for lv in
                                                 LEVELS_FINE_TO_COARSE):
            out[name] = {}
            continue
        result = grid_convergence([h_m[lv] for lv in LEVELS_FINE_TO_COARSE], values,
                                  safety_factor, fallback_safety_factor)
        scale = channel.min_gap_m if name == "x_sep_m" else None
        out[name] = level_uncertainties(result, safety_factor, fallback_safety_factor, scale)
    return out


def rows_for_channel(channel: Channel, summaries: dict[tuple[str, str], dict],
                     walls: dict[tuple[str, str], dict], levels: list[str],
                     safety_factor: float, fallback_safety_factor: float) -> list[dict]:
    """The table's rows of one channel (``summaries``, ``walls``: (code, level) -> the run's
    summary.json and walls.csv profiles) at each of ``levels``."""
    own = {}
    for code in CODES:
        runs = {lv: summaries.get((code, lv)) for lv in LEVELS_FINE_TO_COARSE}
        h_m = {lv: ((s or {}).get("mesh") or {}).get("representative_size_m")
               for lv, s in runs.items()}
        own[code] = uncertainties(runs, h_m, channel, safety_factor, fallback_safety_factor)
    rows = []
    for level in levels:
        fe, foam = summaries.get(("fe_newton", level), {}), summaries.get(("openfoam", level), {})
        row = {"channel": channel.name, "level": level,
               "openfoam_status": foam.get("status", "missing"),
               "fe_status": fe.get("status", "missing"),
               "openfoam_message": "" if foam.get("converged") else foam.get(
                   "status_message", ""),
               "fe_message": "" if fe.get("converged") else fe.get("status_message", "")}
        for name, label in METRICS.items():
            diff = difference(metric(fe, channel, name), metric(foam, channel, name), name,
                              channel)
            u_foam = own["openfoam"][name].get(level)
            u_fe = own["fe_newton"][name].get(level)
            combined = math.hypot(u_foam, u_fe) if u_foam is not None and u_fe is not None \
                else None
            row.update({f"{label}_diff": diff, f"{label}_u_openfoam": u_foam,
                        f"{label}_u_fe": u_fe, f"{label}_u_combined": combined,
                        f"{label}_agree": None if diff is None or combined is None
                        else abs(diff) <= max(combined, RESOLUTION[label])})
        both = bool(foam.get("converged")) and bool(fe.get("converged"))
        row["wall_pressure_rms_diff"] = wall_pressure_rms(
            walls.get(("fe_newton", level)), walls.get(("openfoam", level)),
            foam.get("pressure_drop_pa")) if both else None
        rows.append(row)
    return rows


COLUMNS = ["channel", "level", "openfoam_status", "fe_status"] + [
    f"{label}_{part}" for label in METRICS.values()
    for part in ("diff", "u_openfoam", "u_fe", "u_combined", "agree")] + [
    "wall_pressure_rms_diff", "openfoam_message", "fe_message"]


def markdown(rows: list[dict]) -> str:
    """The table as Markdown: a row per channel and level, then each disagreement beyond
    the combined uncertainty listed."""
    from pipeline.tables import fmt, markdown_table

    shown = ["channel", "level", "openfoam_status", "fe_status"]
    for label in METRICS.values():
        shown += [f"{label}_diff", f"{label}_u_combined"]
    shown.append("wall_pressure_rms_diff")
    lines = ["# Code to code: OpenFOAM (SIMPLE) against finite elements (Newton)", "",
             "Differences fe_newton − openfoam: flow rate and pressure drop relative, the "
             "first separation point past the throat in minimum gaps, the wall pressure's RMS "
             "over the pressure drop. `_u_combined`: √(u_openfoam² + u_fe²) of the two codes' "
             "own grid uncertainties at that level (three levels each, Celik et al. 2008); "
             "empty where a code has no three converged levels. The codes agree within it, "
             "or for a flow rate or a pressure drop within the 1e-7 that OpenFOAM's "
             "8-digit files resolve. A run that did not converge has no values.", ""]
    lines += markdown_table(shown, ([fmt(row.get(k)) for k in shown] for row in rows))
    disagreements = [(row, label) for row in rows for label in METRICS.values()
                     if row.get(f"{label}_agree") is False]
    lines += ["", "## Beyond the combined uncertainty", ""]
    if not disagreements:
        lines.append("None: every difference with an uncertainty on both sides is within it.")
    for row, label in disagreements:
        lines.append(f"- {row['channel']} at {row['level']}: {label} differs by "
                     f"{fmt(row[f'{label}_diff'])}, combined uncertainty "
                     f"{fmt(row[f'{label}_u_combined'])}")
    unanswered = [(row, code) for row in rows for code in ("openfoam", "fe")
                  if row.get(f"{code}_status") != "steady"]
    lines += ["", "## Runs without an answer", ""]
    if not unanswered:
        lines.append("None: every run converged.")
    for row, code in unanswered:
        name = "OpenFOAM" if code == "openfoam" else "finite elements"
        message = row.get(f"{code}_message") or "no message"
        lines.append(f"- {row['channel']} at {row['level']}, {name}: "
                     f"{row[f'{code}_status']} ({message})")
    return "\n".join(lines) + "\n"
