"""A child process's life tied to its parent's, so that nothing `vrdagger up` or a worker starts is orphaned.

Linux's parent-death signal (prctl PR_SET_PDEATHSIG) reaches the child when the thread that started it ends: for
a process started from the main thread, when the parent dies, also by SIGKILL (no handler of the parent runs
then). It survives exec, so it is set between fork and exec (`preexec_fn`) or first thing in a forked child.
Children started from a short-lived thread cannot use it (they would die with the thread): the chunk writer
(`data.chunk_process`) ends on its pipe's EOF instead, which the kernel also delivers when the parent dies.
"""

from __future__ import annotations

import os
import signal
import sys

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def die_with_parent(sig: int = signal.SIGKILL) -> None:
    """Have this process get `sig` when its parent dies (Linux; a no-op elsewhere). SIGKILL by default: a child
    whose parent is gone has nobody to report to, and its unacknowledged tasks are redelivered (acks_late)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    parent = os.getppid()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(sig))
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before the signal was armed: act as if it had arrived
        os.kill(os.getpid(), sig)
