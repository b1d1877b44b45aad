"""Run specs: one simulator run per (behavior, settings, seed), serving every expectation
that shares them, with the expectations checked inside the run loop as it goes.

Each run's monitors (temporal.py) are pasted into the generated loop as LoopChecks; a
block hook stops the run as soon as every expectation it serves is decided (a failed
``always``, a held ``eventually``...) unless ``full``. Runs go to worker processes; each
returns plain data, gathered in a fixed order, so results never depend on the job count.
"""

from __future__ import annotations

import ast
import functools
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from roombactl.engine.compile.contract import failure_message
from roombactl.engine.errors import Diagnostic
from roombactl.engine.filecache import FileCache
from roombactl.engine.library import FUNCTIONS, checked_function
from roombactl.engine.loader import format_path
from roombactl.sim.diagnostics import WHOLE_RUN
from roombactl.sim.runner import RUN_FAILURES

from .model import Expectation, RunSettings, Spec, spec_label
from .names import COVERAGE, DISTANCE, DISTANCE_SOURCE
from .temporal import (
    AfterRun,
    Always,
    At,
    Eventually,
    Monitor,
    Never,
    Outcome,
    Response,
    window_steps,
)

FAULT_SHOWN = 6.0  # s: longer than any detector's window (stuck: 5 s without moving)


@dataclass(frozen=True)
class RunTask:
    """One run (picklable: sent to a worker, which loads the spec again)."""

    spec_file: str
    settings: RunSettings
    seed: int
    indices: tuple[int, ...]  # the spec's expectations this run serves
    full: bool = False
    behavior_coverage: bool = False
    behavior: str | None = None  # in place of the spec's own (Spec.given): test --behavior


@dataclass
class SeedOutcome:
    seed: int
    held: bool
    step: int | None = None  # first failing row (or the instant of an at:)
    until: int | None = None  # a failed response's last allowed row
    value: float | None = None  # at: the compared figure
    detail: str = ""
    steps: int = 0  # rows the run made
    stopped_early: bool = False
    whole_run: bool = False  # a fault of the whole run (no step): sim.diagnostics.WHOLE_RUN
    # at: T: the run ended (a top-level final state) before T, at its last row ``step``:
    # there is nothing to read at T, which fails the expectation.
    ended_before_at: bool = False
    # The expectation's expression failed at run time (a division by zero...) at row
    # ``step``: located in the spec at that expression. It fails the expectation.
    error: Diagnostic | None = None
    # always/never: (name, value) of what the condition reads, at the failing row.
    shown: tuple[tuple[str, Any], ...] = ()


@dataclass
class RunRecord:
    task: RunTask
    steps: int
    stopped_early: bool
    outcomes: dict[int, SeedOutcome]
    names: list[str]
    is_leaf: list[bool]
    entries: list[int]
    events: list[int] = field(default_factory=list)  # fired count by event code
    event_labels: list[str] = field(default_factory=list)
    event_owners: list[str] = field(default_factory=list)  # the path each label is of
    event_edges: list[tuple[str, str]] = field(default_factory=list)
    wall_time: float = 0.0


# Per process (a worker's runs of one spec share them), made again when a file they read
# changed: the Python API and the pytest plugin test a rewritten file in the same process.
_prepared: FileCache[Any] = FileCache()


def _prepare(behavior_file: str, settings: RunSettings):
    from roombactl.sim.api import prepare

    return _prepared.get(
        (behavior_file, settings.overrides, settings.world),
        lambda: prepare(behavior_file, overrides=dict(settings.overrides), world=settings.world),
    )


@functools.lru_cache(maxsize=4096)
def _reads(source: str) -> frozenset[str]:
    """The names a compiled expression's source reads (parsed once per source)."""
    tree = ast.parse(source, mode="eval")
    return frozenset(n.id for n in ast.walk(tree) if isinstance(n, ast.Name))


# What a value read at an instant (at: T, after step K-1) is, when it is not a plain local.
_AT_VALUES = {"time_": "(k + 1) * DT", DISTANCE: DISTANCE_SOURCE}


def monitor_for(exp: Expectation, slot: int, dt: float) -> Monitor:
    prefix = f"q{slot}_"
    shown = [local for _, local in exp.shown]
    if exp.form == "always":
        return Always(prefix, exp.condition.source, shown)
    if exp.form == "never":
        return Never(prefix, exp.condition.source, shown)
    if exp.form == "eventually":
        limit = None if exp.within is None else window_steps(exp.within, dt)
        return Eventually(prefix, exp.condition.source, limit)
    if exp.form == "after":
        return Response(prefix, exp.condition.source, exp.then.source, window_steps(exp.within, dt))
    if exp.form == "at":
        names = sorted(_at_names(exp))
        from roombactl.sim.runner import block_steps

        values = [_AT_VALUES.get(n, n) for n in names]
        return At(prefix, round(exp.at / dt), values, block_steps(dt))
    return AfterRun(prefix)


def _at_names(exp: Expectation) -> set[str]:
    sources = [exp.expect.source]
    if exp.comparison is not None:
        sources.append(exp.comparison.lhs.source)
    names = set().union(*(_reads(s) for s in sources))
    return {n for n in names if not n.startswith("fn_") and n != COVERAGE}


def run_task(task: RunTask) -> RunRecord:
    """One run with its monitors in the loop; outcomes by expectation index."""
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.diagnostics import RunDiagnostics, chain_hooks, item_kinds
    from roombactl.sim.runner import LoopChecks, simulate

    from .validate import cached_spec

    spec = cached_spec(task.spec_file, task.behavior)
    exps = [spec.expectations[i] for i in task.indices]
    prepared = _prepare(spec.behavior_file, task.settings)
    behavior = prepared.behavior
    dt = behavior.dt
    compiled = compile_behavior(behavior, events=task.behavior_coverage)
    monitors = [monitor_for(e, slot, dt) for slot, e in enumerate(exps)]
    checks = LoopChecks()
    row_reads: set[str] = set()
    for x in exps:
        for e in (x.condition, x.then):
            if e is not None:
                row_reads |= _reads(e.source)
    if "time_" in row_reads:
        checks.row.append("time_ = k * DT")
    if DISTANCE in row_reads:
        checks.row.append(f"{DISTANCE} = {DISTANCE_SOURCE}")
    for m in monitors:
        checks.init += m.init()
        checks.row += m.row()
        checks.end += m.end()
    for m in monitors:  # before the export: a snapshot taken at a block's end goes out
        checks.block += m.block()
    state = [name for m in monitors for name in m.state]
    exported: list = [None] * len(state)
    if state:
        checks.block.append("CKS[:] = (" + "".join(f"{n}, " for n in state) + ")")
    events = [0] * len(compiled.event_labels)
    if task.behavior_coverage:
        checks.row += ["if EV:", "    for e_ in EV:", "        EVC[e_] += 1", "    del EV[:]"]
    called = {n for x in exps for n in _called(x)}
    checks.namespace = {
        "CKS": exported,
        "EVC": events,
        **{f"fn_{n}": checked_function(n) for n in called},
    }
    slices, i = [], 0
    for m in monitors:
        slices.append(slice(i, i + len(m.state)))
        i += len(m.state)

    stopper = _Stopper(monitors, slices, exported)
    hook = None if task.full else stopper
    detector = None
    if any(e.form == "no_faults" for e in exps):
        detector = RunDiagnostics(
            kind=behavior.kind, names=compiled.names, dt=dt, kinds=item_kinds(behavior)
        )
        hook = chain_hooks(hook, detector)
    tracker = None
    coverage_at = sorted({e.at for e in exps if e.reads_coverage})
    if coverage_at:
        from roombactl.sim.coverage import tracker_for

        tracker = tracker_for(prepared, checkpoints=coverage_at)
        hook = chain_hooks(tracker, hook)
    steps = round(task.settings.duration / dt)
    result = simulate(
        compiled,
        prepared.world,
        behavior.robot,
        steps=steps,
        seed=task.seed,
        hook=hook,
        record_poses=tracker is not None,
        checks=checks,
    )
    if result.interrupted and not stopper.stopped:
        raise KeyboardInterrupt
    coverage = tracker.attach(result) if tracker is not None else None
    faults = detector.finish(result) if detector is not None else []
    outcomes = {}
    for exp, m, sl in zip(exps, monitors, slices, strict=True):
        raw = m.outcome(exported[sl], result.steps)
        outcome = _finish(spec, exp, raw, task.seed, result.steps, dt, coverage, faults)
        outcomes[exp.index] = outcome
        outcomes[exp.index].stopped_early = result.interrupted
    return RunRecord(
        task=task,
        steps=result.steps,
        stopped_early=result.interrupted,
        outcomes=outcomes,
        names=list(result.names),
        is_leaf=list(result.is_leaf),
        entries=list(result.entries),
        events=events,
        event_labels=list(compiled.event_labels),
        event_owners=list(compiled.event_owners),
        event_edges=list(compiled.event_edges),
        wall_time=result.wall_time,
    )


def _called(exp: Expectation) -> set[str]:
    out = set()
    for e in (exp.condition, exp.then, exp.expect, exp.comparison and exp.comparison.lhs):
        if e is not None:
            out |= {n[3:] for n in _reads(e.source) if n.startswith("fn_")}
    return {n for n in out if n in FUNCTIONS}


class _Stopper:
    """Block hook: stop the run once every expectation it serves is decided."""

    def __init__(self, monitors, slices, exported) -> None:
        self.monitors, self.slices, self.exported = monitors, slices, exported
        self.stopped = False

    def __call__(self, state) -> bool:
        values = self.exported
        if all(
            m.decided(values[s], state.done)
            for m, s in zip(self.monitors, self.slices, strict=True)
        ):
            self.stopped = True
        return self.stopped


def _expression_error(
    spec: Spec, exp: Expectation, key: str, seed: int, step: int, dt: float, exc: BaseException
) -> Diagnostic:
    """A spec's expression failing at run time, located at it in the spec, in the words
    of a behavior's run-time error (engine.compile.contract.runtime_error)."""
    line, col = exp.places.get(key, (exp.line, 1))
    when = f"at t = {step * dt:.3f} s (seed {seed}, step {step})"
    path = format_path((*exp.path, key))
    return Diagnostic(spec.file, line, col, path, f"{when}: {failure_message(exc)}")


def _finish(spec: Spec, exp, raw: Outcome, seed, steps, dt, coverage, faults) -> SeedOutcome:
    if raw.error is not None:
        field, exc = raw.error
        key = ("after", "then")[field] if exp.form == "after" else exp.form
        error = _expression_error(spec, exp, key, seed, raw.step, dt, exc)
        return SeedOutcome(seed, False, raw.step, steps=steps, error=error)
    try:
        return _judge(exp, raw, seed, steps, dt, coverage, faults)
    except RUN_FAILURES as exc:  # the at: expression (only it is evaluated here)
        error = _expression_error(spec, exp, "expect", seed, raw.step, dt, exc)
        return SeedOutcome(seed, False, raw.step, steps=steps, error=error)


def _judge(exp, raw: Outcome, seed, steps, dt, coverage, faults) -> SeedOutcome:
    if exp.form == "no_faults":
        found = [f for f in faults if f["check"] in exp.faults]
        if not found:
            return SeedOutcome(seed, True, steps=steps)
        first, last = found[0], max(steps - 1, 0)
        if first["check"] in WHOLE_RUN:  # (found lists these last: a windowed one wins)
            detail = "; ".join(f["message"] for f in found if f["check"] == first["check"])
            return SeedOutcome(seed, False, detail=detail, steps=steps, whole_run=True)
        # Replaying up to FAULT_SHOWN s into the fault is enough for the detector to see it.
        end = min(first["end"], first["start"] + FAULT_SHOWN)
        return SeedOutcome(
            seed,
            False,
            step=min(round(first["start"] / dt), last),
            until=min(round(end / dt), last),
            detail=first["message"],
            steps=steps,
        )
    if exp.form != "at":
        shown = ()
        if raw.snapshot is not None:
            shown = tuple(zip((n for n, _ in exp.shown), raw.snapshot, strict=True))
        return SeedOutcome(seed, bool(raw.held), raw.step, raw.until, steps=steps, shown=shown)
    if raw.snapshot is None:  # the run ended before T (at <= duration: in a final state)
        return SeedOutcome(seed, False, max(steps - 1, 0), steps=steps, ended_before_at=True)
    names = sorted(_at_names(exp))
    values = dict(zip(names, raw.snapshot, strict=True))
    if exp.reads_coverage:
        from roombactl.sim.coverage import _key

        percent = coverage["checkpoints"].get(_key(exp.at))
        # A percent to 4 decimals (sim.coverage) is a fraction to 6: rounded so, it is the
        # number it reads as (0.172858, not 17.2858 / 100 = 0.17285799999999998).
        values[COVERAGE] = round((percent or 0.0) / 100.0, 6)
    glob = {"__builtins__": {}, **{f"fn_{n}": checked_function(n) for n in _called(exp)}}
    held = bool(eval(_code(exp.expect.source), glob, values))  # from a whitelisted AST
    value = None
    if exp.comparison is not None:
        value = float(eval(_code(exp.comparison.lhs.source), glob, values))
    return SeedOutcome(seed, held, raw.step, value=value, steps=steps)


@functools.lru_cache(maxsize=1024)
def _code(source: str):
    return compile(source, "<spec>", "eval")


def plan(specs: Sequence[Spec], *, full: bool = False, behavior_coverage: bool = False):
    """The runs: one per (spec, settings, seed), each serving all its expectations.
    Behavior coverage runs every run to its end, as ``full`` does: coverage measured on a
    run cut short (once an ``eventually`` held, at 3 s of 30) says "never" of what the
    rest of the run does."""
    full = full or behavior_coverage
    tasks: list[RunTask] = []
    for spec in specs:
        groups: dict[tuple, list[int]] = {}
        for exp in spec.expectations:
            for seed in exp.seeds:
                groups.setdefault((exp.settings, seed), []).append(exp.index)
        given = spec.behavior_file if spec.given else None
        for (settings, seed), indices in groups.items():
            tasks.append(
                RunTask(spec.file, settings, seed, tuple(indices), full, behavior_coverage, given)
            )
    return tasks


def run_tasks(
    tasks: Sequence[RunTask],
    *,
    jobs: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[RunRecord]:
    """Every task, in parallel processes; records in task order whatever ``jobs`` is."""
    jobs = max(1, jobs or os.cpu_count() or 1)
    if jobs == 1 or len(tasks) <= 1:
        out = []
        for i, task in enumerate(tasks):
            out.append(run_task(task))
            if progress:
                progress(i + 1, len(tasks))
        return out
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    from roombactl.sim.executors import pool_worker_start

    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else None)
    results: list[RunRecord | None] = [None] * len(tasks)
    pool = ProcessPoolExecutor(
        max_workers=min(jobs, len(tasks)),
        mp_context=context,
        initializer=pool_worker_start,
        initargs=(os.getpid(),),
    )
    try:
        futures = {pool.submit(run_task, task): i for i, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), start=1):
            results[futures[future]] = future.result()
            if progress:
                progress(done, len(tasks))
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return results  # type: ignore[return-value]


def _ok(value: float, op: str, rhs: float) -> bool:
    return {
        "<": value < rhs,
        "<=": value <= rhs,
        ">": value > rhs,
        ">=": value >= rhs,
        "==": value == rhs,
        "!=": value != rhs,
    }[op]


@dataclass
class Verdict:
    """An expectation over its seeds."""

    spec: Spec
    exp: Expectation
    passed: bool
    outcomes: list[SeedOutcome]
    mean: float | None = None

    @property
    def failures(self) -> list[SeedOutcome]:
        return [o for o in self.outcomes if not o.held]

    def __repr__(self) -> str:  # (as the report's line says it; the fields dump its spec)
        from .report import figure

        word = "held" if self.passed else "failed"
        return f"<Verdict {self.exp.name!r} {word}: {figure(self)}>"


def verdicts(specs: Sequence[Spec], records: Sequence[RunRecord]) -> list[Verdict]:
    by_exp: dict[tuple[str, int], list[SeedOutcome]] = {}
    for record in records:
        task = record.task
        label = spec_label(task.spec_file, task.behavior)
        for index, outcome in record.outcomes.items():
            by_exp.setdefault((label, index), []).append(outcome)
    out = []
    for spec in specs:
        for exp in spec.expectations:
            outcomes = sorted(by_exp.get((spec.label, exp.index), []), key=lambda o: o.seed)
            held = sum(o.held for o in outcomes)
            mean = None
            values = [o.value for o in outcomes if o.value is not None]
            # (a seed whose run ended before T, or whose expression failed, has no value:
            # there is no mean over seeds)
            if values and not any(o.ended_before_at or o.error for o in outcomes):
                mean = math.fsum(values) / len(values)
            if any(o.error for o in outcomes):  # a mistake in the spec: whatever the rest
                passed = False
            elif exp.quantifier == "mean":
                passed = mean is not None and _ok(mean, exp.comparison.op, exp.comparison.rhs)
            elif exp.quantifier == "fraction":
                passed = bool(outcomes) and held >= exp.fraction * len(outcomes) - 1e-9
            else:
                passed = held == len(outcomes)
            out.append(Verdict(spec, exp, passed, outcomes, mean))
    return out
