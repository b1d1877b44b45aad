"""A sweep's grid points kept small: each point prepared once, then packed into a few KB.

A prepared point (sim.api.Prepared: the validated behavior with its source map, and its
compiled tick) is about 80 KB in memory; a sweep of 10,000 points held every one of them
until its end (over 800 MB). A point is prepared once, checked, and packed: its behavior
and compiled tick pickled and compressed (about 4 KB), its world apart (shared by every
point, sent to each worker once). The command never reads the file again, so an edit made
while it runs changes nothing, and each chunk carries its point's bytes, so that any
worker can run any chunk (Dask runs a lost worker's chunks elsewhere). A worker unpacks a
point once for its chunks in a row (``unpacked`` keeps the last few).
"""

from __future__ import annotations

import pickle
import zlib
from collections.abc import Iterator, Sequence
from typing import TYPE_CHECKING

from .recent import Recent

if TYPE_CHECKING:
    from .api import Prepared
    from .world import World

RECENT = 4  # unpacked points a process keeps: a point's chunks go out one after another


class Packed:
    """A prepared point without its world, as bytes, and the few facts the command reads
    of it in the meantime (its behavior's name, dt, robot radius, constants). ``world``
    is the shared world in the command, None once shipped (it never travels with a
    chunk)."""

    __slots__ = ("constants", "data", "dt", "name", "radius", "world")

    def __init__(self, prepared: Prepared) -> None:
        behavior = prepared.behavior
        compiled = prepared.compiled()  # (made by prepare: packed, never made again)
        # Level 1: a third of the size, in half the time of the pickling itself.
        self.data = zlib.compress(pickle.dumps((behavior, compiled), pickle.HIGHEST_PROTOCOL), 1)
        self.name, self.dt, self.radius = behavior.name, behavior.dt, behavior.robot.radius
        self.constants = dict(behavior.constants)
        self.world: World | None = prepared.world

    def steps(self, duration: float) -> int:
        from .runner import steps_for

        return steps_for(duration, self.dt)

    def unpack(self, world: World | None = None) -> Prepared:
        """The prepared point again (in ``world``: the shared one a worker holds), its
        compiled tick included."""
        from .api import Prepared

        behavior, compiled = pickle.loads(zlib.decompress(self.data))
        place = world if world is not None else self.world
        if place is None:
            raise ValueError("a shipped Packed point needs its world")
        prepared = Prepared(behavior, place)
        prepared._compiled[False] = compiled  # as prepare made it: not compiled again
        return prepared

    def __getstate__(self) -> tuple:
        return (self.data, self.name, self.dt, self.radius, self.constants)

    def __setstate__(self, state: tuple) -> None:
        self.data, self.name, self.dt, self.radius, self.constants = state
        self.world = None

    def __repr__(self) -> str:
        return f"<Packed {self.name}: {len(self.data):,} bytes>"


class Unpacking:
    """Packed points as prepared ones, each unpacked as it is reached and dropped after:
    what asks about every point once (the fast path's size and cache checks) without
    holding them all."""

    def __init__(self, points: Sequence[Packed]) -> None:
        self.points = points

    def __iter__(self) -> Iterator[Prepared]:
        return (p.unpack() for p in self.points)

    def __len__(self) -> int:
        return len(self.points)

    def __getitem__(self, i: int) -> Prepared:
        return self.points[i].unpack()


_recent: Recent[Prepared] = Recent(RECENT)


def unpacked(packed: Packed, world: World) -> Prepared:
    """``packed.unpack(world)``, once for the chunks of a point that come in a row: the
    same Prepared (and so the same compiled loop on the fast engine) while it is among
    the last few. Keyed by the point's bytes: a process that runs two sweeps in turn (the
    Python API, -j 1) never mixes their points up."""
    return _recent.get((packed.data, id(world)), lambda: packed.unpack(world))
