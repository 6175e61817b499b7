"""A channel's OpenFOAM case and its run (rules solve, solve_laminar)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from channel_format import load_channel
from pipeline.foam import RunReport, import_mesh, map_fields, solve, time_dirs, write_case
from pipeline.settings import solver_settings, transient_settings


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
