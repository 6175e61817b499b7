"""What the workflow's rules call: one function per rule, reading only the paths it is given.

Each step writes its outputs last (summaries after the data they describe), so a step that
stops half-way leaves Snakemake an incomplete output it removes and redoes.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import sys
import time
import traceback
import warnings
from dataclasses import replace
from pathlib import Path

from channel_format import Channel, ChannelError, load_channel, write_channel
from pipeline import plots, response, tables
from pipeline.compare import compare_models, first_separation_after, reduced_answer
from pipeline.foam import RunReport, import_mesh, map_fields, solve, time_dirs, write_case
from pipeline.mesh import MeshTooLarge, mesh_channel
from pipeline.post import postprocess, read_wall_csv, write_wall_csv
from pipeline.settings import gci_settings, mesh_settings, solver_settings, transient_settings
from pipeline.uncertainty import grid_convergence, level_uncertainties


_WATCHING = []


def die_with_the_workflow() -> None:
    """In a Snakemake job process (``--target-jobs`` on its command line): die as soon as the
    main ``snakemake`` process is gone, however it died (a SIGKILL, the OOM killer), so that
    no job, nor the solver it runs, goes on after it (reduced_model.processes)."""
    import sys

    from reduced_model.processes import die_with_ancestor

    if "--target-jobs" in sys.argv and not _WATCHING:
        _WATCHING.append(die_with_ancestor())


@contextlib.contextmanager
def logged(path: str | Path):
    """Send what a step prints (stdout, stderr) to its log file, with its start, end and any
    traceback; in a Snakemake job, tie the job's life to the workflow's
    (:func:`die_with_the_workflow`)."""
    die_with_the_workflow()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with open(path, "w") as handle, contextlib.redirect_stdout(handle), \
            contextlib.redirect_stderr(handle):
        print(f"started {time.strftime('%Y-%m-%d %H:%M:%S')}", flush=True)
        try:
            yield
        except BaseException:
            traceback.print_exc(file=handle)
            raise
        print(f"finished in {time.perf_counter() - start:.1f} s", flush=True)


def reduced_baseline_step(case_file: Path, duration_s: float, shape_interval_s: float,
                          shape_times_s: list[float], names: list[str], run_dir: Path,
                          channel_files: list[Path]) -> None:
    """Run the reduced solver on ``case_file`` (its production defaults, the duration and shape
    interval overridden) into ``run_dir``, and write its shape at each time as a channel file
    (the CFD's input only: walls, fluid, pressure drop; the reduced answer is recomputed by
    the comparison)."""
    from reduced_model import load_case, run_case, write_run

    overrides = [f"drive.duration_s={duration_s}", f"output.shape_interval_s={shape_interval_s}"]
    case = load_case(case_file, overrides=overrides)
    result = run_case(case)
    write_run(result, run_dir)
    records = {round(r.t_s, 9): r for r in result.run.records}
    missing = [t for t in shape_times_s if round(t, 9) not in records]
    if missing:
        raise ChannelError(f"{case_file}: the run has no state at t = {missing} s")
    response.write_states(run_dir / response.STATES_FILE, case_file, overrides, names,
                          shape_times_s, [records[round(t, 9)].dofs for t in shape_times_s])
    for time_s, name, out in zip(shape_times_s, names, channel_files):
        tag = f"_t{time_s:.4f}.yaml"
        matches = sorted((run_dir / "shapes").glob(f"shape_*{tag}"))
        if not matches:
            raise ChannelError(f"{run_dir / 'shapes'}: no shape at t = {time_s} s "
                               f"(files end in {tag})")
        write_channel(replace(load_channel(matches[0]), name=name, reduced={}), out)


def mesh_step(channel_file: Path, level: str, msh: Path, info_json: Path, config: dict) -> None:
    """The channel's mesh; a valid channel that gmsh cannot mesh gets an empty mesh file and
    ``mesh_kind: failed`` with the reason, which the run and every table report (status
    failed), never a crash of the workflow. An invalid channel file, or a mesh whose run
    would not fit in memory (:func:`pipeline.mesh.check_memory`), stops with its error."""
    channel = load_channel(channel_file)
    try:
        info = mesh_channel(channel, level, msh, mesh_settings(config))
    except MeshTooLarge:
        raise
    except Exception as exc:  # gmsh's own errors are plain Exceptions
        msh.write_text("")
        info = {"level": level, "cells": 0, "mesh_kind": "failed",
                "fallback_reason": f"the mesh failed: {type(exc).__name__}: {exc}",
                "representative_size_m": None, "sizes_m": {}}
    info_json.write_text(json.dumps(info, indent=2))


#: The references a channel can be run with: ``auto`` (the model of
#: :func:`pipeline.foam.choose_model`, steady, transient laminar where steady laminar does not
#: converge) and ``laminar_transient`` (transient laminar, time-averaged, whatever the Re).
REFERENCES = ("auto", "laminar_transient")


def case_step(channel_file: Path, msh: Path, info_json: Path, case: Path, threads: int,
              config: dict, reference: str = "auto", initial_case: Path | None = None) -> None:
    """OpenFOAM case: imported mesh (checkMesh must pass), dictionaries and initial fields
    (mapped from ``initial_case``, a solved case of the same channel on a coarser mesh, when
    given)."""
    if reference not in REFERENCES:
        raise ValueError(f"reference {reference!r}: one of {REFERENCES}")
    channel = load_channel(channel_file)
    if case.exists():
        shutil.rmtree(case)
    info = json.loads(info_json.read_text())
    if info["mesh_kind"] == "failed":
        case.mkdir(parents=True)
        (case / "setup.json").write_text(json.dumps({
            "model": None, "transient": False, "reference": reference,
            "mesh_failed": info["fallback_reason"]}, indent=2))
        return
    check = import_mesh(msh, case)
    if not check["mesh_ok"]:
        (case / "setup.json").write_text(json.dumps({
            "model": None, "transient": False, "reference": reference, **check,
            "mesh_failed": f"checkMesh failed: {check['failed_checks']} (see "
                           f"{case / 'log.checkMesh'})"}, indent=2))
        return
    forced = reference == "laminar_transient"
    setup = write_case(channel, case, solver_settings(config), threads=threads,
                       inlet_nodes_y=info.get("inlet_nodes_y_m"),
                       transient=transient_settings(config) if forced else None,
                       model="laminar" if forced else None)
    # only from a coarser case that holds a solution beyond its initial fields
    if initial_case is not None and len(time_dirs(Path(initial_case))) > 1:
        setup["initialised_from"] = str(initial_case)
        setup["initial_mapping"] = map_fields(Path(initial_case), case)
    (case / "setup.json").write_text(json.dumps({**setup, **check, "reference": reference},
                                                indent=2))


def solve_step(channel_file: Path, case: Path, threads: int, report_json: Path,
               config: dict) -> None:
    """Run the case as set up; a steady laminar run that does not converge (but does not blow
    up) is run again transient and time-averaged, and its report says so."""
    channel = load_channel(channel_file)
    settings, transient = solver_settings(config), transient_settings(config)
    setup = json.loads((case / "setup.json").read_text())
    if setup.get("mesh_failed"):
        report_json.write_text(RunReport(status="failed", converged=False, iterations=0,
                                         wall_time_s=0.0,
                                         message=setup["mesh_failed"]).to_json())
        return
    report = solve(case, channel, settings, threads=threads,
                   transient=transient if setup["transient"] else None)
    if not setup["transient"] and setup["model"] == "laminar" \
            and report.status == "not_converged":
        steady = report
        (case / "log.simpleFoam").rename(case / "log.simpleFoam.steady")
        # the transient run starts from where the steady one stopped, not from rest
        last = time_dirs(case)[-1]
        fields = {name: (last / name).read_text() for name in ("U", "p")}
        setup.update(write_case(channel, case, settings, threads=threads,
                                inlet_nodes_y=setup.get("inlet_nodes_y_m"),
                                transient=transient, model="laminar"))
        for name, text in fields.items():
            (case / "0" / name).write_text(text)
        (case / "setup.json").write_text(json.dumps(setup, indent=2))
        report = solve(case, channel, settings, threads=threads, transient=transient)
        report.wall_time_s += steady.wall_time_s
        report.message = "; ".join(m for m in (
            f"steady laminar did not converge in {steady.iterations} iterations "
            f"({steady.message})", report.message) if m)
    report_json.write_text(report.to_json())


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


def judged_validity(channel: Channel, summary: dict) -> dict:
    """A solved run that is no reference whatever its residuals say: a pressure drop of the
    wrong sign for its flow (flow driven forward by a pressure that rises along it), or a run
    outside what the models claim (``validity_warnings``). Such a run gets the status
    ``wrong_sign`` or ``outside_validity`` and ``converged`` false, its solver status kept in
    ``solver_status``; every table then marks it and nothing uses it as a reference."""
    if summary.get("status") not in ("steady", "time_averaged"):
        return {}
    q, dp = summary.get("flow_rate_m3s"), summary.get("pressure_drop_pa")
    if q is not None and dp is not None and q * dp <= 0:
        return {"solver_status": summary["status"], "status": "wrong_sign", "converged": False,
                "status_message": f"pressure drop {dp:.4g} Pa for a flow of {q:.4g} m3/s: the "
                "wrong sign (or zero) for a flow driven by it; not a result"}
    if summary.get("validity_warnings"):
        return {"solver_status": summary["status"], "status": "outside_validity",
                "converged": False,
                "status_message": "; ".join(summary["validity_warnings"])}
    return {}


def compare_step(channel_file: Path, summary_json: Path, walls_csv: Path, comparison_json: Path,
                 errors_csv: Path, pressure_png: Path, states_npz: Path | None = None) -> None:
    """Every flow model against one CFD result: comparison.json (a list of rows, the
    production model first), errors.csv (the same rows as a table) and wall_pressure.png.
    ``states_npz``: the reduced run's velum states, for a channel made by it (the one-way
    response check, pipeline.response)."""
    channel = load_channel(channel_file)
    summary = json.loads(summary_json.read_text())
    profiles = read_wall_csv(walls_csv)
    velum = response.read_state(states_npz, channel.name) if states_npz else None
    if states_npz and velum is None:
        raise ChannelError(f"{states_npz}: no velum state for channel {channel.name}")
    rows = compare_models(channel, summary, profiles or None, velum=velum)
    dp = summary.get("pressure_drop_pa")
    if profiles and dp:
        answers = {}
        for row in rows:
            if dp > 0 and row.get("flow_rate_reduced_m3s") is not None:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    answers[row["flow_model"]] = reduced_answer(channel, dp,
                                                                model=row["flow_model"])
        plots.wall_pressure_plot(profiles, answers, channel, pressure_png,
                                 production=rows[0]["flow_model"])
    else:
        plots.no_solution_picture(channel.name, summary["status"],
                                  summary.get("status_message", ""), pressure_png)
    tables.write_csv(rows, tables.ERROR_COLUMNS, errors_csv)
    comparison_json.write_text(json.dumps(rows, indent=2, default=float))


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


BFS_COLUMNS = ["channel", "level", "reynolds", "status", "converged", "cells", "iterations",
               "wall_time_s", "x_r_over_s", "erturk_2008", "error"]


def bfs_step(channel_files: list[Path], summary_files: list[Path], out_csv: Path,
             out_md: Path) -> None:
    """The backward-facing steps' reattachment lengths against Erturk (2008)."""
    from pipeline.benchmarks import bfs_rows

    rows = bfs_rows(channel_files, summary_files)
    tables.write_csv(rows, BFS_COLUMNS, out_csv)
    lines = ["# Laminar backward-facing step (expansion ratio 2) against Erturk (2008)", "",
             "x_r / S: reattachment length of the primary vortex in step heights; error: "
             "relative to Erturk's. Unconverged runs are marked **NO**.", "",
             "| " + " | ".join(BFS_COLUMNS) + " |", "|" + "---|" * len(BFS_COLUMNS)]
    for row in rows:
        cells = [tables.fmt(row.get(k)) for k in BFS_COLUMNS]
        if not row["converged"]:
            cells[0] = f"**{cells[0]}**"
        lines.append("| " + " | ".join(cells) + " |")
    out_md.write_text("\n".join(lines) + "\n")


def code_digest_step(files: list[Path], out: Path) -> None:
    """One line ``SHA256  PATH`` per file, sorted by path: the digest that stands for a rule's
    code (workflow/rules/common.smk, rule code_digest); the same files give the same bytes."""
    import hashlib

    lines = [f"{hashlib.sha256(Path(f).read_bytes()).hexdigest()}  {Path(f).as_posix()}"
             for f in sorted(files, key=lambda f: Path(f).as_posix())]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines) + "\n")


#: What a step refuses (bad input, a mesh too large): one line on the terminal, the traceback
#: in the step's log (:func:`main`).
REFUSALS = (ChannelError, MeshTooLarge)


def main(argv=None) -> int:
    """The steps that refuse bad input as commands of their own, so that a refusal reaches
    the terminal as one line (the traceback stays in the log) and exit status 2::

        python -m pipeline.steps mesh CHANNEL LEVEL MSH INFO --settings JSON --log LOG
    """
    import argparse

    from reduced_model.processes import die_with_ancestor

    parser = argparse.ArgumentParser(prog="python -m pipeline.steps",
                                     description=main.__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    mesh = commands.add_parser("mesh", help=mesh_step.__doc__.splitlines()[0])
    for name in ("channel", "level", "msh", "info"):
        mesh.add_argument(name)
    mesh.add_argument("--settings", default="{}", help="the pipeline's settings, as JSON")
    mesh.add_argument("--log", required=True)
    args = parser.parse_args(argv)
    die_with_ancestor()
    try:
        with logged(args.log):
            mesh_step(Path(args.channel), args.level, Path(args.msh), Path(args.info),
                      json.loads(args.settings))
    except REFUSALS as exc:
        print(f"refused: {exc} (log: {args.log})", file=sys.stderr, flush=True)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
