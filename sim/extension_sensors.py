"""Sensors registered by installed packages (entry point group ``roombactl.sensors``),
as the simulation loop computes them.

Each extension sensor the behavior reads becomes one line after every move (and one
before the first tick, at the start pose): ``name = S_name(x, y, theta)``, where
``S_name`` is what the sensor's ``simulate(world, radius)`` returned for this run. The
value is coerced to the sensor's declared type, so traces and conditions see a bool or a
float whatever the extension returns.
"""

from __future__ import annotations

from collections.abc import Iterable

from roombactl.engine.library import BOOL, EXTENSION_SENSORS, ExtensionError

from .world import World

__all__ = ["bindings", "sensor_lines"]


def _read(sensors_read: Iterable[str]) -> list[str]:
    wanted = set(sensors_read)
    return [name for name in EXTENSION_SENSORS if name in wanted]


def sensor_lines(sensors_read: Iterable[str]) -> list[str]:
    """Source lines computing every extension sensor the behavior reads."""
    lines = []
    for name in _read(sensors_read):
        cast = "bool" if EXTENSION_SENSORS[name].type == BOOL else "float"
        lines.append(f"{name} = {cast}(S_{name}(x, y, theta))")
    return lines


def bindings(world: World, radius: float, sensors_read: Iterable[str]) -> dict[str, object]:
    """The per-run functions the lines call, from each sensor's ``simulate``."""
    out: dict[str, object] = {}
    for name in _read(sensors_read):
        sensor = EXTENSION_SENSORS[name]
        assert sensor.simulate is not None  # checked when the extension was loaded
        try:
            reader = sensor.simulate(world, radius)
        except Exception as exc:  # the extension's own failure, named as such
            text = " ".join(str(exc).split()) or type(exc).__name__
            raise ExtensionError(
                f"sensor {name!r}: its simulate(world, radius) failed in world "
                f"{world.name!r}: {text}"
            ) from None
        if not callable(reader):
            raise ExtensionError(
                f"sensor {name!r}: simulate(world, radius) must return a function of "
                f"(x, y, theta), not {type(reader).__name__}"
            )
        out[f"S_{name}"] = reader
    return out
