"""What every worker process of a pool does first: die with its parent, leave signals to it.

A run spreads the bootstrap and the figures over worker processes.  Without care, a parent
killed outright (``kill -9``, the out-of-memory killer) leaves its workers alive, each
holding its share of memory, for as long as their queue takes to notice; and a terminal's
Ctrl-C, sent to the whole process group, would make every worker report it too.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import sys
from typing import Any

__all__ = ["init_worker"]

_PR_SET_PDEATHSIG = 1

_LIMITS: list[Any] = []


def init_worker(parent_pid: int) -> None:
    """Pool initializer: ignore Ctrl-C, default SIGTERM/SIGHUP, die with ``parent_pid``.

    On Linux the kernel sends the worker SIGKILL when its parent dies
    (``prctl(PR_SET_PDEATHSIG)``); a parent that died before the call is caught by comparing
    ``getppid``.  The worker also uses one BLAS thread: the workers fill the cores already.
    """
    # Ctrl-C reaches the whole process group: only the main process handles it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The parent's handlers (which turn SIGTERM into a clean exit) are inherited by a fork:
    # a worker just ends.
    for name in ("SIGTERM", "SIGHUP"):
        if hasattr(signal, name):
            signal.signal(getattr(signal, name), signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    if os.getppid() != parent_pid:
        os._exit(1)
    from threadpoolctl import threadpool_limits

    _LIMITS.append(threadpool_limits(1))
