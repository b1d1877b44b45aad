"""Commands beyond the robot's limits: a drive whose linear or angular command folds to a
constant the simulator clamps on every tick, as when a speed is written in cm/s or an
angular speed in deg/s. A command that depends on anything (the timer, a sensor, a
variable) is left alone: it may be within the limits at some ticks."""

from __future__ import annotations

from collections.abc import Iterator

from .. import ir
from ..limits import number_text
from .base import Findings, check_parts


def check_commands(behavior: ir.Behavior, out: Findings) -> None:
    """The behavior's drives, its states' trees' and its machine leaves' (each located in
    its own source), against the robot that runs them all: this behavior's."""
    robot = behavior.robot
    limits = {
        "linear": ("robot.max_linear_speed", robot.max_linear_speed, "m/s"),
        "angular": ("robot.max_angular_speed", robot.max_angular_speed, "rad/s"),
    }
    check_parts(behavior, out, lambda part, found: _check(part, limits, found))


def _check(behavior: ir.Behavior, limits: dict[str, tuple[str, float, str]], out: Findings) -> None:
    seen = set()
    for drive in _drives(behavior):
        for key, (name, limit, unit) in limits.items():
            where = (*drive.path, key)
            value = getattr(drive, key).constant
            if where in seen or isinstance(value, bool) or value is None:
                continue
            seen.add(where)  # a leaf definition's drive, once for all its uses
            if not _beyond(value, limit):
                continue
            clamped = limit if value > 0 else -limit
            out.warn(
                "command-beyond-limit",
                where,
                f"commands {number_text(value)} {unit}, beyond {name} {number_text(limit)} "
                f"{unit}: clamped to {number_text(clamped)} {unit} on every tick (wrong "
                "units? speeds are m/s, angular speeds rad/s)",
            )


# A units slip is a factor of 10 to 100; a command past the limit by less than this share
# of it is rounding (`0.1 * 3 / 0.3` for 1 m/s), and its clamp changes nothing to speak of.
TOLERANCE = 1e-9


def _beyond(value: float, limit: float) -> bool:
    """Whether ``value`` exceeds ``limit`` by more than rounding (nan is the run's error,
    not a clamp)."""
    return abs(value) > limit * (1 + TOLERANCE)


def _drives(behavior: ir.Behavior) -> Iterator[ir.Drive]:
    """Every drive the behavior writes: states' and leaves' own, and their hooks'."""
    hooks: list[ir.Hook] = []
    if behavior.fsm is not None:
        for state in behavior.fsm.states:
            if state.drive is not None:
                yield state.drive
            hooks += [state.on_enter, state.on_exit]
    for node in behavior.nodes():
        if node.drive is not None:
            yield node.drive
        hooks += node.hooks()
    yield from (hook.drive for hook in hooks if hook.drive is not None)
