"""A cache that keeps only the few most recently used entries.

A worker process runs chunks of many behaviors in turn (a sweep's points, thousands of
them): a cache keyed per behavior that kept everything would grow with the points. A
sweep sends a point's chunks out one after another, so the last few entries are the ones
that come back.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class Recent(Generic[V]):
    """At most ``size`` entries; ``get`` makes a missing one, and forgets the least
    recently used when that makes one too many."""

    def __init__(self, size: int) -> None:
        self.size = size
        self._entries: OrderedDict[Hashable, V] = OrderedDict()
        # A Dask worker runs chunks on several threads: a lookup must not see an entry
        # evicted halfway through it (a KeyError). ``make`` runs outside the lock (it can
        # take seconds: a compile), so two threads may both make one; the last one is kept.
        self._lock = threading.Lock()

    def get(self, key: Hashable, make: Callable[[], V]) -> V:
        with self._lock:
            if key in self._entries:
                self._entries.move_to_end(key)
                return self._entries[key]
        value = make()
        with self._lock:
            self._entries[key] = value
            self._entries.move_to_end(key)
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)
        return value

    def __contains__(self, key: Hashable) -> bool:
        return key in self._entries

    def __len__(self) -> int:
        return len(self._entries)

    def clear(self) -> None:
        self._entries.clear()
