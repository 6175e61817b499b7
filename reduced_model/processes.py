"""Processes that end with the one that started them, and SIGTERM ended like Ctrl-C."""

from __future__ import annotations

import os
import signal
from pathlib import Path


def die_with_parent(signum: int = signal.SIGKILL) -> None:
    """In a child process: be sent ``signum`` when the parent dies, however it dies (Linux
    prctl PR_SET_PDEATHSIG); a child whose parent is already gone ends now. Elsewhere (no
    prctl) nothing is done."""
    parent = os.getppid()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signum)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def pool_worker() -> None:
    """A pool's worker process: :func:`die_with_parent`, and SIGTERM back to its default. A
    worker forked from a command line inherits :func:`terminate_as_interrupt`'s handler; the
    pool ends its workers with SIGTERM, and an exception raised in a worker waiting on the
    pool's queue left its lock held: the other worker, and the pool joining it, then waited
    for ever (seen once in 2816 runs of a sensitivity study)."""
    die_with_parent()
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it ends as Ctrl-C ends it: the run's
    staged folder removed, its lock released."""


def terminate_as_interrupt() -> None:
    """Turn SIGTERM into :class:`Terminated` in this process."""
    def handler(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, handler)


#: Interrupts Python could not raise where they came (:func:`keep_lost_interrupts`).
_lost: list[KeyboardInterrupt] = []


def keep_lost_interrupts() -> None:
    """Keep, instead of printing, the Ctrl-C or SIGTERM that Python reports as unraisable.
    A signal's handler runs in the main thread between any two bytecodes, also inside a
    ctypes callback (llvmlite's object cache, called while Numba compiles a kernel on a
    machine's first run); ctypes prints the exception raised there and drops it, and the
    run went on to write everything (seen once in the tests on a fresh cache). The run stops
    at its next :func:`raise_lost_interrupt`; every other unraisable exception is printed as
    before."""
    import sys

    printed = sys.unraisablehook

    def hook(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt):
            _lost.append(unraisable.exc_value)
            return
        printed(unraisable)

    sys.unraisablehook = hook


def raise_lost_interrupt() -> None:
    """Raise the interrupt :func:`keep_lost_interrupts` kept, if there is one (a run calls
    this after each of its steps)."""
    if _lost:
        raise _lost.pop()


def interruption(exc: BaseException) -> KeyboardInterrupt | None:
    """The Ctrl-C or SIGTERM behind ``exc``, or None. A signal's handler runs between any two
    bytecodes, also in a Python callback of compiled code (Numba's dispatcher unpickles its
    constants on a function's first call); the compiled caller then reports a SystemError
    whose context is the interrupt."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return None


def process_parent(pid: int) -> int | None:
    """The parent PID of process ``pid`` (/proc/PID/stat field 4), or None."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return int(stat.rsplit(")", 1)[-1].split()[1])


def process_name(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


SHELLS = ("sh", "bash", "dash")


def watched_ancestor() -> int | None:
    """The process this one should die with: its parent, or the parent's parent when a shell
    stands between (Snakemake starts each job as ``sh -c "python -m snakemake ..."``, and a
    shell outlives its parent)."""
    parent = os.getppid()
    if process_name(parent) in SHELLS:
        return process_parent(parent)
    return parent


def die_with_ancestor(pid: int | None = None, interval_s: float = 0.5):
    """Watch ``pid`` (default :func:`watched_ancestor`) from a daemon thread and SIGKILL this
    process as soon as it is gone; its own children started with :func:`die_with_parent`
    follow. Returns the thread (None when there is nothing to watch)."""
    import threading
    import time

    pid = watched_ancestor() if pid is None else pid
    if not pid or pid <= 1:
        return None
    start = process_start(pid)

    def watch():
        while True:
            time.sleep(interval_s)
            now = process_start(pid)
            if now is None or now != start:
                os.kill(os.getpid(), signal.SIGKILL)

    thread = threading.Thread(target=watch, name="die-with-ancestor", daemon=True)
    thread.start()
    return thread


def process_start(pid: int) -> str | None:
    """The start time of process ``pid`` (clock ticks since boot, /proc/PID/stat field 22):
    with the PID, what tells a live process from a later one that reuses its number."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[-1].split()[19]
    except OSError:
        return None
