"""The Python API, mirroring the CLI: validate, run, trace.

>>> from sim.api import run
>>> result = run("behaviors/fsm.yaml", seed=1, duration=60)
>>> result.bumps
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

from engine import ir
from engine.compile import CompiledBehavior, compile_behavior
from engine.errors import BehaviorFileError, Diagnostic
from engine.validate import validate_file

from .observe.records import Sink, TraceInfo, fan_out
from .runner import BlockHook, RunResult, simulate, steps_for
from .world import World, check_start, is_world_file, load_world, world_file_diagnostics

if TYPE_CHECKING:
    from .diagnostics import Thresholds


@dataclass
class Prepared:
    """A validated behavior together with the world it will run in."""

    behavior: ir.Behavior
    world: World

    def steps(self, duration: float | None) -> int:
        return steps_for(
            duration if duration is not None else self.behavior.duration, self.behavior.dt
        )


def prepare(
    path: str, *, overrides: dict[str, str] | None = None, world: str | None = None
) -> Prepared:
    """Load, validate and resolve the world. Raises BehaviorFileError with every problem."""
    behavior = validate_file(path, overrides)
    resolved = load_world(
        world if world is not None else behavior.world,
        base_dir=Path(path).parent,
        radius=behavior.robot.radius,
        source=behavior.source,
        from_option=world is not None,
    )
    if ("robot", "start") not in behavior.source.values and "default" in resolved.start_poses:
        # No start given: the world's own default pose (a copy: the checked IR stays as is).
        behavior = replace(behavior, robot=replace(behavior.robot, start="default"))
    check_start(resolved, behavior.robot, behavior.source)
    return Prepared(behavior, resolved)


def validate(
    paths: Sequence[str],
    *,
    warnings: bool = True,
    strict: bool = False,
    ignore: Sequence[str] = (),
) -> list[Diagnostic]:
    """Every diagnostic of every file: errors, then (for valid files) the static-analysis
    warnings unless ``warnings=False``; ``strict`` makes the warnings errors."""
    found: list[Diagnostic] = []
    for path in paths:
        if is_world_file(path):  # `kind: world`: checked as a world, no behavior to analyse
            found.extend(world_file_diagnostics(path))
            continue
        try:
            prepared = prepare(path)
        except BehaviorFileError as exc:
            found.extend(exc.diagnostics)
            continue
        if warnings:
            found.extend(analyze(prepared, ignore=ignore, strict=strict))
    return found


def analyze(
    path: str | Prepared, *, ignore: Sequence[str] = (), strict: bool = False
) -> list[Diagnostic]:
    """The static checks' warnings for one behavior (see engine.analysis)."""
    from dataclasses import replace

    from engine.analysis import analyze as static_checks
    from engine.analysis import check_names

    check_names(ignore)
    behavior = path.behavior if isinstance(path, Prepared) else prepare(path).behavior
    found = static_checks(behavior, ignore=ignore)
    return [replace(d, severity="error") for d in found] if strict else found


def run(
    path: str | Prepared,
    *,
    duration: float | None = None,
    seed: int | None = None,
    overrides: dict[str, str] | None = None,
    world: str | None = None,
    sinks: Sequence[Sink] = (),
    hook: BlockHook | None = None,
    record_poses: bool = False,
    diagnostics: bool | Thresholds = False,
    coverage: bool | float = False,
    checkpoints: Sequence[float] = (),
) -> RunResult:
    """Run a behavior file in the simulator; ``sinks`` receive every step if given.
    With ``diagnostics`` (True or a Thresholds), run faults (stuck, chattering, restart
    loop, never entered) land in ``result.extras["diagnostics"]``. With ``coverage``
    (True: 1 cm cells, or the cell size in metres), floor coverage, also at
    ``checkpoints`` (seconds), lands in ``result.extras["coverage"]``."""
    prepared = (
        path if isinstance(path, Prepared) else prepare(path, overrides=overrides, world=world)
    )
    behavior = prepared.behavior
    compiled: CompiledBehavior = compile_behavior(behavior, events=bool(sinks))
    seed = behavior.seed if seed is None else seed
    steps = prepared.steps(duration)
    info = TraceInfo(
        behavior.name,
        behavior.kind,
        behavior.file,
        prepared.world.name,
        seed,
        behavior.dt,
        steps,
        compiled.names,
        compiled.event_labels,
        compiled.event_edges,
    )
    for sink in sinks:
        sink.start(info)
    detector = None
    if diagnostics:
        from .diagnostics import RunDiagnostics, Thresholds, chain_hooks

        thresholds = diagnostics if isinstance(diagnostics, Thresholds) else None
        detector = RunDiagnostics(
            kind=behavior.kind, names=compiled.names, dt=behavior.dt, thresholds=thresholds
        )
        hook = chain_hooks(hook, detector)
    tracker = None
    if coverage:
        from .coverage import DEFAULT_CELL, tracker_for
        from .diagnostics import chain_hooks

        cell = DEFAULT_CELL if coverage is True else float(coverage)
        tracker = tracker_for(prepared, cell=cell, checkpoints=checkpoints)
        hook, record_poses = chain_hooks(tracker, hook), True
    result = simulate(
        compiled,
        prepared.world,
        behavior.robot,
        steps=steps,
        seed=seed,
        sink=fan_out(list(sinks)) if sinks else None,
        hook=hook,
        record_poses=record_poses,
    )
    for sink in sinks:
        sink.finish()
    if detector is not None:
        result.extras["diagnostics"] = detector.finish(result)
    if tracker is not None:
        tracker.attach(result)
    return result


def trace_records(path: str, **options) -> list[tuple]:
    """Every step as a tuple (step, t, x, y, theta, v, w, bumper, active): for tests and
    notebooks; the CLI streams instead of collecting."""
    collector = _Collector()
    run(path, sinks=[collector], **options)
    return collector.rows


class _Collector(Sink):
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def start(self, info: TraceInfo) -> None:
        super().start(info)
        self.names, self.dt = info.names, info.dt

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        self.rows.append(
            (
                k,
                k * self.dt,
                x,
                y,
                theta,
                v,
                w,
                bool(bumper),
                self.names[active] if active >= 0 else "",
            )
        )
