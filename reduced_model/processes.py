"""Processes that end with the one that started them, and SIGTERM ended like Ctrl-C."""

from __future__ import annotations

import os
import signal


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


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it ends as Ctrl-C ends it: the run's
    staged folder removed, its lock released."""


def terminate_as_interrupt() -> None:
    """Turn SIGTERM into :class:`Terminated` in this process."""
    def handler(signum, frame):
        raise Terminated()

    signal.signal(signal.SIGTERM, handler)
