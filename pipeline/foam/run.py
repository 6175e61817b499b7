"""Running OpenFOAM utilities in a case: each in its own process group, its output in a log."""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

from channel_format import Channel
from pipeline.settings import SolverSettings, TransientSettings

FOAM_ENV = {"WM_PROJECT_DIR": "/usr/share/openfoam", "WM_PROJECT_VERSION": "v1912",
            "TERM": "dumb", "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
            "OMPI_MCA_btl_vader_single_copy_mechanism": "none"}


class FoamError(RuntimeError):
    """An OpenFOAM utility failed; the message ends with the tail of its log."""


class FoamKilled(FoamError):
    """An OpenFOAM utility was ended by a signal (a kill, Ctrl-C, a scheduler's time limit):
    not a result of the run, so nothing may record it as one."""


#: Exit statuses of a process ended by a signal: negative (Python's view of a direct child)
#: or 128 + the signal (mpirun's and a shell's), for SIGINT, SIGKILL and SIGTERM.
KILLED_STATUSES = {128 + signal.SIGINT, 128 + signal.SIGKILL, 128 + signal.SIGTERM}


def foam_env() -> dict:
    return {**os.environ, **FOAM_ENV}


def _die_with_parent() -> None:
    """In the child, before exec: its own session (so a kill of the group reaches every rank)
    and SIGKILL when the process that started it dies, however it dies (Linux prctl
    PR_SET_PDEATHSIG): a hard kill of the pipeline leaves no solver running."""
    from reduced_model.processes import die_with_parent

    os.setsid()
    die_with_parent(signal.SIGKILL)


def run_foam(args: list[str], case: Path, log_name: str, timeout_s: float = 3600,
             append: bool = False) -> Path:
    """Run an OpenFOAM command in ``case``, its output in ``case/log.<log_name>`` (added to
    its end with ``append``).

    The command runs in a process group of its own, killed with it if this call is left by an
    exception (a timeout, Ctrl-C, a signal turned into an exception), so no orphan keeps
    running.
    """
    log = case / f"log.{log_name}"
    with open(log, "a" if append else "w") as handle:
        proc = subprocess.Popen(args, cwd=case, stdout=handle, stderr=subprocess.STDOUT,
                                env=foam_env(), preexec_fn=_die_with_parent)
        try:
            returncode = proc.wait(timeout=timeout_s)
        except BaseException:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            proc.wait()
            raise
    if returncode < 0 or returncode in KILLED_STATUSES:
        raise FoamKilled(f"{' '.join(args)} in {case} was ended by a signal (exit {returncode})")
    if returncode != 0:
        tail = "".join(log.read_text(errors="replace").splitlines(True)[-25:])
        raise FoamError(f"{' '.join(args)} failed in {case} (exit {returncode}):\n{tail}")
    return log


def longer_window_end_s(start_s: float, end_s: float, write_interval_s: float,
                        flow_through_s: float, max_flow_throughs: float) -> float | None:
    """The end of the averaging window [start_s, end_s] doubled in length, on the write grid
    (a whole number of write intervals, so that the run ends on a write and the time average
    carries on from it); None if the doubled window would exceed ``max_flow_throughs``."""
    writes = max(1, round((end_s - start_s) / write_interval_s))
    new_end = end_s + writes * write_interval_s
    if new_end - start_s > max_flow_throughs * flow_through_s * (1 + 1e-9):
        return None
    return new_end


def extend_average(case: Path, transient: TransientSettings) -> float | None:
    """Lengthen a transient case's averaging window (:func:`longer_window_end_s`): the new end
    time in system/controlDict and setup.json; None (nothing changed) at the longest
    window."""
    setup_file, control = case / "setup.json", case / "system" / "controlDict"
    setup = json.loads(setup_file.read_text())
    text = control.read_text()
    interval = float(re.search(r"^writeInterval\s+([^;]+);", text, re.M).group(1))
    new_end = longer_window_end_s(setup["average_start_s"], setup["end_time_s"], interval,
                                  setup["flow_through_time_s"],
                                  transient.max_average_flow_throughs)
    if new_end is None:
        return None
    control.write_text(re.sub(r"^endTime\s+[^;]+;", f"endTime         {new_end:.12g};", text,
                              count=1, flags=re.M))
    setup["end_time_s"] = new_end
    setup["average_extensions"] = setup.get("average_extensions", 0) + 1
    setup_file.write_text(json.dumps(setup, indent=2))
    return new_end


def solve(case: Path, channel: Channel, settings: SolverSettings, threads: int = 1,
          transient: TransientSettings | None = None):
    """Run the case's solver (simpleFoam, or pimpleFoam with ``transient``; in parallel with
    ``threads`` > 1) and judge the run (:mod:`pipeline.foam.judge`).

    A steady run that stopped itself (runTimeControl) while the verdict finds its output still
    moving (a slow pseudo-time oscillation can cross its own running average) is continued
    from where it stopped, up to ``max_iterations`` in all. A transient run whose average has
    not settled is continued with its averaging window doubled (:func:`extend_average`), up
    to ``max_average_flow_throughs``."""
    from pipeline.foam.judge import judge_run, judge_transient

    application = "pimpleFoam" if transient is not None else "simpleFoam"
    start = time.perf_counter()
    failed, first = "", True
    while True:
        try:
            if threads > 1:
                if first:
                    run_foam(["decomposePar", "-force"], case, "decomposePar")
                run_foam(["mpirun", "-np", str(threads), "--oversubscribe", application,
                          "-parallel"], case, application, append=not first)
            else:
                run_foam([application], case, application, append=not first)
        except FoamKilled:
            raise  # the rule fails and Snakemake removes its outputs: the solve is redone
        except FoamError as exc:
            failed = str(exc)
        first = False
        if transient is not None:
            report = judge_transient(case, channel, transient, failed, 0.0)
            if failed or not report.unsettled or extend_average(case, transient) is None:
                break
            continue
        report = judge_run(case, channel, settings, failed, 0.0)
        if failed or report.status != "not_converged" \
                or report.iterations >= settings.max_iterations:
            break
    if threads > 1 and not failed:
        run_foam(["reconstructPar"] + ([] if transient is not None else ["-latestTime"]),
                 case, "reconstructPar")
    for d in case.glob("processor*"):
        shutil.rmtree(d, ignore_errors=True)
    report.wall_time_s = time.perf_counter() - start
    return report
