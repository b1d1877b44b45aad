"""The one catalogue of number ranges: every number a behavior or world file sets has a
physically meaningful range, documented in docs/format.md and docs/worlds.md (a test
keeps the tables equal to this catalogue), and a located error outside it.

The ranges are chosen so that no combination inside them can hang or crash a run: the
contact sub-steps per step are bounded (see ``MAX_STEP_RADII``), and so are the steps of
a run (``MAX_STEPS``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class Range:
    """``low <= value <= high`` (``low < value`` when ``open_low``), in ``unit``."""

    low: float
    high: float
    unit: str
    open_low: bool = False
    whole: bool = False  # an integer (seeds, counts)

    def problem(self, value: float) -> str:
        """Why ``value`` is out of range (NaN is: it compares False with any bound), or ''."""
        below = value <= self.low if self.open_low else value < self.low
        if below or value > self.high or value != value or (self.whole and value != int(value)):
            return f"must be {self.text()}, got {number_text(value)}"
        return ""

    def text(self) -> str:
        unit = f" {self.unit}" if self.unit else ""
        low = "greater than" if self.open_low else "from"
        if self.open_low:
            return f"{low} {number_text(self.low)} and at most {number_text(self.high)}{unit}"
        return f"{low} {number_text(self.low)} to {number_text(self.high)}{unit}"


def number_text(value: float) -> str:
    """``value`` as short as %g makes it, with as many more digits as tell it from its
    neighbours: a refused 1000001 must not read as the limit 1e+06 it passes."""
    if isinstance(value, int):  # exact, and no float overflow for a 400-digit seed
        text = str(abs(value))
        sign = "-" if value < 0 else ""
        return sign + (text if len(text) <= 19 else f"{text[0]}.{text[1:4]}e+{len(text) - 1}")
    for digits in range(6, 17):
        text = f"{value:.{digits}g}"
        if float(text) == value or value != value:
            return text
    return f"{value:.17g}"


# The contact code sub-steps a move so that no step jumps more than half the robot's
# radius (no tunnelling through a thin wall). A step may move at most this many radii
# (max_linear_speed x dt), so a step has at most 2 x MAX_STEP_RADII sub-steps.
MAX_STEP_RADII = 32
# duration / dt: about seven minutes of CPU at the engine's ~4 us per step.
MAX_STEPS = 100_000_000


def run_length_problem(duration: float, dt: float | None = None) -> str:
    """Why a run of ``duration`` seconds asked for outside a file (``--duration``, the
    API's ``duration=``) is refused, or '': the range of a file's sim.duration, and with
    the behavior's ``dt`` known, at least one step and at most MAX_STEPS, as for a file."""
    if not math.isfinite(duration):
        return f"must be a finite number of seconds, got {number_text(duration)}"
    problem = BEHAVIOR["sim.duration"].problem(duration)
    if problem or dt is None:
        return problem
    short = short_run_problem(duration, dt)
    if short:
        return short
    if duration / dt > MAX_STEPS:
        return (
            f"{number_text(duration)} s at dt = {dt:g} s is {duration / dt:.3g} steps,"
            f" more than {MAX_STEPS:,}"
        )
    return ""


def short_run_problem(duration: float, dt: float) -> str:
    """Why a run of ``duration`` seconds at steps of ``dt`` is too short, or '': a run is
    round(duration / dt) steps (the lab's 600 s are 36000 steps of 1/60 s), and one of
    less than a whole step is refused, whether the file, --duration or the API's
    ``duration=`` asks for it (half a step rounded to one ran a step no one asked for).
    The tolerance is float noise only: 0.1 s at dt 0.1 s is one step."""
    if duration < dt * (1 - 1e-9):
        return f"{number_text(duration)} s is shorter than one step (dt = {dt:g} s)"
    return ""


def seed_problem(seed: int) -> str:
    """Why a seed asked for outside a file is refused, or '': sim.seed's range."""
    return BEHAVIOR["sim.seed"].problem(seed)


COORDINATE = Range(-10_000.0, 10_000.0, "m")
ANGLE = Range(-1000.0, 1000.0, "rad")

# Behavior files, by the field's path (list items as [i]).
BEHAVIOR: dict[str, Range] = {
    "robot.radius": Range(0.01, 1.0, "m"),
    "robot.max_linear_speed": Range(0.0, 250.0, "m/s", open_low=True),
    "robot.max_angular_speed": Range(0.0, 100.0, "rad/s", open_low=True),
    "robot.start.x": COORDINATE,
    "robot.start.y": COORDINATE,
    "robot.start.theta": ANGLE,
    "sim.dt": Range(1e-4, 1.0, "s"),
    "sim.duration": Range(0.0, 1e6, "s", open_low=True),
    "sim.seed": Range(0, 2**63 - 1, "", whole=True),
    "timeout.seconds": Range(0.0, 1e6, "s", open_low=True),
    "repeat.n": Range(-1, 1_000_000, "(-1: forever; not 0)", whole=True),
}

# A coverage checkpoint (--coverage-at, the API's checkpoints=): a time of a run, so at
# most the longest run a file may ask for. One past the run's end is only warned about.
CHECKPOINT = Range(0.0, BEHAVIOR["sim.duration"].high, "s")

# World files.
WORLD: dict[str, Range] = {
    "room.width": Range(0.1, 10_000.0, "m"),
    "room.height": Range(0.1, 10_000.0, "m"),
    "room.points": COORDINATE,
    "obstacles.center": COORDINATE,
    "obstacles.radius": Range(0.001, 10_000.0, "m"),
    "obstacles.size": Range(0.001, 10_000.0, "m"),
    "obstacles.angle": ANGLE,
    "obstacles.points": COORDINATE,
    "starts.x": COORDINATE,
    "starts.y": COORDINATE,
    "starts.theta": ANGLE,
    "labels.at": COORDINATE,
}
