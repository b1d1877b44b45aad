"""In-process caches of what is made from files, seen stale when one of the files changes.

The Python API and the pytest plugin run many commands in one process, and a behavior,
spec or world file rewritten between two of them must be read anew: keyed by its path
alone, the second run used the first's behavior. So an entry remembers every file read
while it was made (engine.reads.recording: the file itself, its includes, its world
file, a spec's behaviors) with each one's stamp, and is made again when a stamp differs.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

from . import reads

T = TypeVar("T")


class FileCache(Generic[T]):
    """``get(key, make)``: ``make()``'s value, made again when a file it read changed.
    A ``make`` that raises caches nothing (the next call reports the problem anew)."""

    def __init__(self) -> None:
        self._entries: dict[Hashable, tuple[dict[str, reads.Stamp], T]] = {}

    def get(self, key: Hashable, make: Callable[[], T]) -> T:
        entry = self._entries.get(key)
        if entry is not None:
            files, value = entry
            if all(reads.stamp(f) == was for f, was in files.items()):
                for f in files:  # read, as far as an enclosing recording (or command) knows
                    reads.note(f)
                return value
        with reads.recording() as files:
            value = make()
        self._entries[key] = (files, value)
        return value

    def clear(self) -> None:
        self._entries.clear()
