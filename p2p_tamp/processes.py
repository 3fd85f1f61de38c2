"""Worker processes that do not outlive the command that started them.

A `p2p evaluate` or `p2p sweep` stopped with SIGTERM or SIGKILL dies without shutting its pool
down, and its spawned workers used to live on, orphaned, holding memory and the cores (found
after a stopped run: two workers still alive two hours later). Each worker asks the kernel to
send it SIGTERM when its parent dies (Linux `prctl(PR_SET_PDEATHSIG)`); elsewhere this is a
no-op.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1


def die_with_parent() -> bool:
    """Have this process receive SIGTERM when its parent exits; True where that is supported.
    Call it first thing in a pool worker's initializer."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        ok = libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) == 0
    except (OSError, AttributeError):
        return False
    if ok and os.getppid() == 1:  # the parent died before the call: act on it now
        os.kill(os.getpid(), signal.SIGTERM)
    return ok
