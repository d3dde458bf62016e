"""Worker processes that end with the process that started them.

A pool worker blocks on its task queue; when its parent is killed (SIGKILL, a crash) nothing tells it, and
it waits for ever (reliability review: a campaign killed at random instants left its spawned workers behind, each
holding memory).  :func:`die_with_parent` is a pool ``initializer``: on Linux it asks the kernel to send
the worker SIGKILL when its parent thread exits (``prctl(PR_SET_PDEATHSIG)``), and it exits at once if
the parent is already gone.  Elsewhere it does nothing.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

__all__ = ["die_with_parent"]

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Pool initializer: end this process when ``parent_pid`` ends (Linux; a no-op elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    except (OSError, AttributeError):           # no prctl: keep the default behaviour
        return
    if os.getppid() != parent_pid:              # the parent died before prctl took effect
        os._exit(1)
