"""Outputs that are never half-written: write to a temporary file in the target's folder,
rename it into place only when the writer says the content is whole (or, for a stream
format such as JSONL, valid so far)."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path
from typing import IO


class AtomicOutput:
    """``with AtomicOutput(path) as out: out.stream.write(...)``: renamed into place when
    the block ends normally, removed when it raises. ``commit()`` and ``discard()`` do the
    same by hand (a Ctrl-C handler keeps a valid stream written so far with ``commit``)."""

    def __init__(self, path: str, *, newline: str | None = None) -> None:
        self.path = path
        target = Path(path)
        fd, self._tmp = tempfile.mkstemp(
            dir=target.resolve().parent, prefix=f".{target.name}.", suffix=".tmp"
        )
        self.stream: IO[str] = os.fdopen(fd, "w", encoding="utf-8", newline=newline)
        self._done = False

    def commit(self) -> None:
        if self._done:
            return
        self._done = True
        try:
            self.stream.flush()
            os.fsync(self.stream.fileno())
            self.stream.close()
            os.chmod(self._tmp, 0o666 & ~_umask())  # mkstemp makes it private; outputs are not
            os.replace(self._tmp, self.path)
        except BaseException:
            self._remove()
            raise

    def discard(self) -> None:
        if not self._done:
            self._done = True
            self._remove()

    def _remove(self) -> None:
        with contextlib.suppress(OSError):
            self.stream.close()
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self._tmp)

    def __enter__(self) -> AtomicOutput:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.commit()
        else:
            self.discard()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
