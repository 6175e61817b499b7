"""A step's log: what it prints goes to its log file, and a step in a Snakemake job dies with
the workflow."""

from __future__ import annotations

import contextlib
import time
import traceback
from pathlib import Path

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
