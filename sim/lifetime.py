"""Child processes that end with the process they serve.

A child left running after its parent died (re-parented to init) works for no one: an
ahead-of-time build compiles for minutes and takes gigabytes, a compare worker runs its
chunks to the end and then waits forever for more. A parent can stop its children when
it ends cleanly (the CLI does when the reader of its output has gone, `roombactl compare
... | head -1`: it ignores SIGPIPE), but not when it is killed (SIGKILL, or SIGHUP at its
default: a closed terminal; SIGPIPE in a program that sets it to its default), so each
child watches for itself.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import time

# Linux's prctl option: a signal for this process when its parent dies.
_PR_SET_PDEATHSIG = 1


def die_with_parent(parent: int) -> None:
    """Make this child end as soon as ``parent`` (the process that started it, as it was
    recorded there: ``os.getpid()`` before the child was made) is gone, however it ended.
    On Linux the kernel kills it at once (PR_SET_PDEATHSIG); a watching thread covers
    other systems. A child that leads its own process group (started in a session of its
    own) takes the whole group with it: the C compiler's processes under a build child."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)

    def gone() -> bool:  # re-parented: the parent has died (perhaps before prctl above)
        return os.getppid() != parent

    def watch() -> None:
        while not gone():
            time.sleep(0.5)
        _end_group()

    if gone():
        _end_group()
    threading.Thread(target=watch, name="die-with-parent", daemon=True).start()


def _end_group() -> None:
    with contextlib.suppress(OSError):
        if os.getpgrp() == os.getpid():  # its own group (start_new_session): the compiler too
            os.killpg(os.getpgrp(), signal.SIGKILL)
    os._exit(1)
