"""Running OpenFOAM utilities in a case: each in its own process group, its output in a log."""

from __future__ import annotations

import os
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
    os.setsid()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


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


def solve(case: Path, channel: Channel, settings: SolverSettings, threads: int = 1,
          transient: TransientSettings | None = None):
    """Run the case's solver (simpleFoam, or pimpleFoam with ``transient``; in parallel with
    ``threads`` > 1) and judge the run (:mod:`pipeline.foam.judge`).

    A steady run that stopped itself (runTimeControl) while the verdict finds its output still
    moving (a slow pseudo-time oscillation can cross its own running average) is continued
    from where it stopped, up to ``max_iterations`` in all."""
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
            break
        report = judge_run(case, channel, settings, failed, 0.0)
        if failed or report.status != "not_converged" \
                or report.iterations >= settings.max_iterations:
            break
    if threads > 1 and not failed:
        run_foam(["reconstructPar"] + ([] if transient is not None else ["-latestTime"]),
                 case, "reconstructPar")
    for d in case.glob("processor*"):
        shutil.rmtree(d, ignore_errors=True)
    if transient is not None:
        report = judge_transient(case, channel, transient, failed, 0.0)
    report.wall_time_s = time.perf_counter() - start
    return report
