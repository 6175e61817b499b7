"""A solved run's own results and whether it is a reference at all (rules post,
post_laminar)."""

from __future__ import annotations

import json
from pathlib import Path

from channel_format import Channel, load_channel
from pipeline import plots
from pipeline.post import postprocess, write_wall_csv
from pipeline.settings import mesh_settings


def post_step(channel_file: Path, case: Path, report_json: Path, info_json: Path, level: str,
              summary_json: Path, walls_csv: Path, velocity_png: Path, config: dict) -> None:
    """The CFD's own results: summary.json (written last), walls.csv, velocity.png."""
    channel = load_channel(channel_file)
    report = json.loads(report_json.read_text())
    info = json.loads(info_json.read_text())
    setup = json.loads((case / "setup.json").read_text())
    summary = {"channel": channel.name, "level": level, "converged": report["converged"],
               "status": report["status"], "status_message": report["message"],
               "model": setup["model"], "iterations": report["iterations"],
               "wall_time_s": report["wall_time_s"], "cells": setup.get("cells", info["cells"]),
               "mesh_kind": info.get("mesh_kind"),
               "mesh_fallback_reason": info.get("fallback_reason", ""),
               "mesh": {k: info.get(k) for k in ("cells", "representative_size_m", "sizes_m")},
               "final_residuals": report["final_residuals"],
               "continuity_error": report.get("continuity_error"),
               "output_change": report["output_change"],
               "reference": setup.get("reference", "auto"), "transient": setup["transient"],
               "average": report.get("average") or None}
    summary_json.parent.mkdir(parents=True, exist_ok=True)
    if report["status"] in ("steady", "time_averaged", "not_converged"):
        result = postprocess(case, channel, mesh_settings(config),
                             setup.get("average_start_s") if setup["transient"] else None)
        profiles = result.pop("profiles")
        internal = result.pop("internal")
        summary.update(result)
        write_wall_csv(profiles, walls_csv)
        reynolds = summary.get("reynolds")
        plots.velocity_picture(internal, channel, velocity_png, title=", ".join(
            [str(report["status"]), str(summary.get("model") or setup.get("model", ""))]
            + ([f"Re = q/ν = {reynolds:.0f}"] if reynolds else [])))
    else:
        summary.update({"flow_rate_m3s": None, "pressure_drop_pa": None, "reynolds": None,
                        "walls": None})
        write_wall_csv({}, walls_csv)
        plots.no_solution_picture(channel.name, report["status"], report["message"],
                                  velocity_png)
    summary["validity_warnings"] = validity_warnings(channel, summary.get("flow_rate_m3s"))
    summary.update(judged_validity(channel, summary))
    summary["case_foam"] = str(case / "case.foam")
    summary_json.write_text(json.dumps(summary, indent=2, default=float))


#: Beyond these the suite checks nothing it means to: incompressible flow (Mach 0.3, where
#: density changes reach about 5 %), and the airway's Reynolds numbers (a few hundred to a few
#: thousand, NOTES.md: 1e5 is far beyond any of them).
MACH_LIMIT = 0.3
REYNOLDS_LIMIT = 1e5
SPEED_OF_SOUND_M_S = 343.0


def validity_warnings(channel: Channel, flow_rate_m3s: float | None) -> list[str]:
    """Warnings for a channel far outside what the models claim (the summary and every
    table carry them)."""
    q = abs(flow_rate_m3s) if flow_rate_m3s else None
    if q is None:
        return []
    out = []
    speed = q / (channel.depth_m * channel.min_gap_m)
    if speed / SPEED_OF_SOUND_M_S > MACH_LIMIT:
        out.append(f"Mach {speed / SPEED_OF_SOUND_M_S:.2f} at the throat (> {MACH_LIMIT}): "
                   "compressible, outside the incompressible CFD and the reduced theory")
    reynolds = channel.reynolds_number(q)
    if reynolds > REYNOLDS_LIMIT:
        out.append(f"Re = q/nu = {reynolds:.3g} (> {REYNOLDS_LIMIT:g}): far beyond the airway's "
                   "and the envelope's Reynolds numbers")
    return out


def recoverable_rise_pa(channel: Channel, flow_rate_m3s: float) -> float:
    """The most static pressure a widening channel can recover: ρ (U_in² − U_out²) with U the
    mean velocities of its end sections, twice the uniform flow's ½ρ(U_in² − U_out²) (the
    mechanical energy balance, dissipation ≥ 0, with kinetic-energy coefficients up to 2); 0
    for a channel that does not widen, whose forward flow can only lose pressure. A backward-
    facing step at Re 500 recovers more than its friction costs: a pressure rise is physics
    there, not a sign error."""
    u_in = abs(flow_rate_m3s) / (channel.depth_m * channel.inlet_height_m)
    u_out = abs(flow_rate_m3s) / (channel.depth_m * channel.outlet_height_m)
    return max(0.0, channel.density_kg_m3 * (u_in**2 - u_out**2))


def judged_validity(channel: Channel, summary: dict) -> dict:
    """A solved run that is no reference whatever its residuals say: a pressure drop of the
    wrong sign for its flow (flow driven forward by a pressure that rises along it by more
    than the channel's widening can recover, :func:`recoverable_rise_pa`), or a run
    outside what the models claim (``validity_warnings``). Such a run gets the status
    ``wrong_sign`` or ``outside_validity`` and ``converged`` false, its solver status kept in
    ``solver_status``; every table then marks it and nothing uses it as a reference."""
    if summary.get("status") not in ("steady", "time_averaged"):
        return {}
    q, dp = summary.get("flow_rate_m3s"), summary.get("pressure_drop_pa")
    if q is not None and dp is not None and q * dp <= 0 and abs(dp) >= recoverable_rise_pa(
            channel, q):
        return {"solver_status": summary["status"], "status": "wrong_sign", "converged": False,
                "status_message": f"pressure drop {dp:.4g} Pa for a flow of {q:.4g} m3/s: the "
                "wrong sign (or zero) for a flow driven by it; not a result"}
    if summary.get("validity_warnings"):
        return {"solver_status": summary["status"], "status": "outside_validity",
                "converged": False,
                "status_message": "; ".join(summary["validity_warnings"])}
    return {}
