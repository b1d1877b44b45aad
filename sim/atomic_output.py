"""Outputs that are never half-written (compare/sweep ``--out``, sweep pictures).

    with atomic_output("runs.jsonl") as stream:
        ...  # an exception (a failing run, a full disk) leaves runs.jsonl as it was

The data goes to a temporary file in the target's folder, renamed over the target only when
the block ends normally. A comparison stopped by Ctrl-C ends the block normally: JSONL is a
stream, valid so far, and the writer marks it partial itself.

The same interface as the shared helper of the CLI hardening work (``sim.outputs``,
``atomic_output(path, binary=, newline=)``); once that is on main this module can go.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any


@contextlib.contextmanager
def atomic_output(
    path: str, *, binary: bool = False, newline: str | None = None
) -> Iterator[IO[Any]]:
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=target.parent)
    committed = False
    try:
        os.fchmod(fd, _new_file_mode(target))  # mkstemp's file is private; outputs are not
        text = {} if binary else {"encoding": "utf-8", "newline": newline}
        with os.fdopen(fd, "wb" if binary else "w", **text) as stream:
            yield stream
        os.replace(tmp, target)
        committed = True
    finally:
        if not committed:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)


def _new_file_mode(target: Path) -> int:
    """The mode ``open()`` would give: the existing file's, else 0o666 minus the umask."""
    with contextlib.suppress(OSError):
        return target.stat().st_mode & 0o777
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask
