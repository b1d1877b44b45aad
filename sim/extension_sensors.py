"""Sensors registered by installed packages (entry point group ``roombactl.sensors``),
as the simulation loop computes them.

Each extension sensor the behavior reads becomes one line after every move (and one
before the first tick, at the start pose): ``name = S_name(x, y, theta)``, where
``S_name`` is what the sensor's ``simulate(world, radius)`` returned for this run. The
value is coerced to the sensor's declared type, so traces and conditions see a bool or a
float whatever the extension returns.

The reader is called through a guard (``_guarded``): anything it raises, or a value that is
not of the declared type (a number for a ``number`` sensor; a bool or a number for a
``bool`` one), is an ExtensionFailure naming the sensor and its package, which the run
reports located at the sensor's ``robot.sensors`` entry (the ``# yaml`` comment above each
reading), naming the state or leaf that was running (exit 1). The readings at the start
pose are inside the loop's ``try`` for the same reason. A ``simulate`` that fails or gives
something that is not a function stops before the run starts, with an ExtensionError
(exit 2: the extension cannot be used in that world at all).
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Iterable

from roombactl.engine import ir
from roombactl.engine.compile.base import Writer
from roombactl.engine.library import (
    BOOL,
    EXTENSION_OWNERS,
    EXTENSION_SENSORS,
    ExtensionError,
    ExtensionFailure,
    describe_failure,
)

from .world import World

__all__ = ["bindings", "sensor_lines"]


def _read(sensors_read: Iterable[str]) -> list[str]:
    wanted = set(sensors_read)
    return [name for name in EXTENSION_SENSORS if name in wanted]


def sensor_lines(sensors_read: Iterable[str], behavior: ir.Behavior | None = None) -> list[str]:
    """Source lines computing every extension sensor the behavior reads; with the
    behavior, each under a ``# yaml`` comment that locates a failure of its reader at its
    ``robot.sensors`` entry (engine.compile.base.origin_of)."""
    out = Writer(behavior.source if behavior is not None else None)
    declared = behavior.robot.sensors if behavior is not None else ()
    for name in _read(sensors_read):
        if name in declared:
            out.where(("robot", "sensors", declared.index(name)))
        cast = "bool" if EXTENSION_SENSORS[name].type == BOOL else "float"
        out(f"{name} = {cast}(S_{name}(x, y, theta))")
    return out.lines


def bindings(world: World, radius: float, sensors_read: Iterable[str]) -> dict[str, object]:
    """The per-run functions the lines call, from each sensor's ``simulate``."""
    out: dict[str, object] = {}
    for name in _read(sensors_read):
        sensor = EXTENSION_SENSORS[name]
        assert sensor.simulate is not None  # checked when the extension was loaded
        owner = EXTENSION_OWNERS.get(name, "an installed package")
        try:
            reader = sensor.simulate(world, radius)
        except Exception as exc:  # the extension's own failure, named as such
            raise ExtensionError(
                f"sensor {name!r} from {owner}: its simulate(world, radius) failed in "
                f"world {world.name!r}: {describe_failure(exc)}"
            ) from None
        if not callable(reader):
            raise ExtensionError(
                f"sensor {name!r} from {owner}: simulate(world, radius) must return a "
                f"function of (x, y, theta), not {type(reader).__name__}"
            )
        out[f"S_{name}"] = _guarded(reader, name, owner, sensor.type)
    return out


def _guarded(
    reader: Callable, name: str, owner: str, kind: str
) -> Callable[[float, float, float], object]:
    """``reader`` with the rules of the module doc; the usual values pass at once."""
    allowed: tuple[type, ...] = (bool, numbers.Number) if kind == BOOL else (numbers.Real,)
    wanted = "a bool or a number" if kind == BOOL else "a number"
    label = f"extension sensor {name!r} from {owner}"

    def read(x: float, y: float, theta: float) -> object:
        try:
            value = reader(x, y, theta)
        except Exception as exc:
            raise ExtensionFailure(f"{label} raised {describe_failure(exc)}") from exc
        kind_of = type(value)
        if kind_of is bool or kind_of is float or kind_of is int:
            return value
        if isinstance(value, complex) or not (
            isinstance(value, allowed) or _numpy_scalar(value, kind)
        ):
            raise ExtensionFailure(f"{label} returned {kind_of.__name__}, not {wanted}")
        return value

    return read


def _numpy_scalar(value: object, kind: str) -> bool:
    """numpy.bool_ for a bool sensor (numpy's numbers are numbers.Real already)."""
    if kind != BOOL or type(value).__module__ != "numpy":
        return False
    import numpy

    return isinstance(value, numpy.bool_)
