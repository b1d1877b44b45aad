"""Run a behavior on the compiled loop: the same RunResult (and coverage summary) as
``sim.runner.simulate`` with a CoverageTracker, bit for bit.

Observers see what they would have seen on CPython, after the loop: sinks get every step,
block hooks every block (with the block's poses when asked), replayed from the arrays the
loop filled. They cannot stop a compiled run early (the live view needs ``--engine
python``). A run that fails (a math error, a nan command) is run again on CPython, which
reports it located at the state or leaf that was running.
"""

from __future__ import annotations

import contextlib
import functools
import math
import random
import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from roombactl.engine.compile import CompiledBehavior
from roombactl.engine.ir import RobotParams

from ..coverage import CoverageGrid
from ..coverage import boundary as _boundary
from ..diagnostics import RunDiagnostics, detector_for, yaml_places
from ..recent import Recent
from ..runner import BlockHook, BlockState, RunResult, StepSink, finish_of
from ..world import World
from . import aot, codegen, layout

# The last few: a worker of a sweep runs thousands of behaviors (one per grid point) in turn.
_sources: Recent[tuple] = Recent(16)


def _source(
    compiled: CompiledBehavior, world: World, robot: RobotParams, parametric: bool = True
) -> tuple[str, tuple[float, ...]]:
    """The loop's source and the values of its literals (codegen.loop_template; without
    ``parametric``, the literal loop and none), generated once per behavior, world and
    robot in a process (while it is among the last few asked for)."""
    key = (
        compiled.behavior.file, compiled.name, id(compiled.behavior), id(world), id(robot),
        parametric,
    )  # fmt: skip

    def make() -> tuple:
        from . import TooBig, too_big, with_events

        events = with_events(compiled)
        reason = too_big(events)
        if reason:  # (callers check first: this is the last word before numba's)
            raise TooBig(reason)
        if parametric:
            made = codegen.loop_template(events, world, robot)
        else:
            made = (codegen.loop_source(events, world, robot), ())
        # The objects stay referenced, so that their ids cannot be reused by others.
        return (compiled.behavior, world, robot, made)

    return _sources.get(key, make)[3]


@dataclass
class _Floor:
    """A coverage grid's starting state, shared by every run on the same floor."""

    done: np.ndarray  # int64 (ny, words): 64 cells a word, a bit each, 1 where not floor
    floor_cells: int
    par: np.ndarray
    rows: np.ndarray  # the y of each row's cell centres
    world: object  # referenced, so that its id (the cache key) cannot be reused
    cell: float  # the grid's: the one asked for, or coarser for a large room (fitted_cell)


_floors: dict[tuple, _Floor] = {}


def _floor(world: World, radius: float, cell: float) -> _Floor:
    key = (id(world), radius, cell)
    if key not in _floors:
        grid = CoverageGrid.for_world(world, radius, cell)
        done = layout.done_words(grid.floor)
        _floors[key] = _Floor(
            done,
            grid.floor_cells,
            layout.params(grid.cell, radius),
            layout.row_centres(grid.floor.shape[0], grid.cell),
            world,
            grid.cell,
        )
    return _floors[key]


def _key(seconds: float) -> str:
    return f"{seconds:g}"


def _percent(count: int, floor_cells: int) -> float:
    return round(100.0 * count / floor_cells if floor_cells else 0.0, 4)


def _curve(counts: np.ndarray, floor_cells: int) -> list[float]:
    """Each second's sample, ``_percent`` of its count, vectorized. Python's ``round(x, 4)``
    is the double nearest the decimal rounding of x's exact value; here ``rint(x * 1e4)``
    is that decimal's numerator whenever x * 1e4 lies clear of a half (its rounding error
    is below 1e-10 for x <= 100), and dividing it by 1e4 (an IEEE division: correctly
    rounded) gives the same double. The few samples near a half take ``round`` itself."""
    if not floor_cells:
        return [0.0] * len(counts)
    x = 100.0 * counts.astype(np.float64) / floor_cells  # as _percent: 100.0 * count / n
    y = x * 1e4
    out = np.rint(y) / 1e4
    near = np.flatnonzero(np.abs(y - np.floor(y) - 0.5) < 1e-6)
    for i in near.tolist():
        out[i] = round(float(x[i]), 4)
    return out.tolist()


@functools.lru_cache(maxsize=32)
def _sample_points(
    dt: float, steps: int, checkpoints: tuple
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The step counts of every whole second, the loop's sample points (every second and
    checkpoint, then -1), and where each second's sample lands among them: worked out once
    per step, run length and checkpoints, whatever loop asks (``api.run`` makes a loop per
    call), and shared by every run of that length: the loop only reads the sample points,
    and the rest is read-only. (``_boundary`` over an array:
    ``rint`` rounds halves to even as ``round`` does, after the same IEEE division.)"""
    whole = np.arange(math.floor((steps + 0.5) * dt) + 3, dtype=np.float64)
    seconds = np.maximum(1, np.rint(whole / dt)).astype(np.int64)
    seconds = seconds[seconds <= steps]
    marks = np.array([_boundary(c, dt) for c in checkpoints], dtype=np.int64)
    marks = np.union1d(marks[marks <= steps], seconds)  # (seconds 0 and 1 may both be 1)
    bounds = np.append(marks, -1).astype(np.int64)
    where = np.searchsorted(marks, seconds)
    for a in (seconds, where):  # (bounds stays writable: the loop's signature wants it so)
        a.flags.writeable = False
    return seconds, bounds, where


# The loops run once already (``Loop.run``'s warm-up), by id of their compiled function,
# which the entry holds, so that its id cannot be reused by another (tests clear codegen's
# loaded loops, "as a new process would find them").
_warm: dict[int, Callable] = {}

_EMPTY_F2 = np.zeros((0, 0))
_EMPTY_I2 = np.zeros((0, 0), dtype=np.int64)
_EMPTY_I1 = np.zeros(1, dtype=np.int64)
_NO_VALUES = np.zeros(0)  # KF of a loop whose literals are in its code
_EMPTY_F1 = np.zeros(7)


class Loop:
    """One behavior's compiled loop in one world, for any number of runs."""

    def __init__(
        self,
        compiled: CompiledBehavior,
        world: World,
        robot: RobotParams,
        *,
        trace: bool = False,
        coverage: bool = False,
        parametric: bool = True,
    ) -> None:
        self.compiled, self.world, self.robot = compiled, world, robot
        self.trace, self.coverage = bool(trace), bool(coverage)  # typed as the loop's
        self.dt = compiled.behavior.dt
        self.block = codegen.block_steps(self.dt)
        # The loop takes its float literals (the constants, folded) as arguments, so that
        # every value of them (--set, a sweep's points, a comparison's variants) shares one
        # compiled template (codegen.parametrize). ``parametric=False``: the loop with its
        # literals in its code, which tests hold the template to.
        self.source, values = _source(compiled, world, robot, parametric)
        self.values = np.array(values, dtype=np.float64) if values else _NO_VALUES
        self.bind = world.array_bindings(
            robot.radius, robot.max_linear_speed * self.dt, compiled.sensors_read
        )
        self._functions: codegen.Functions | None = None

    def _bounds(self, steps: int, checkpoints: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return _sample_points(self.dt, steps, checkpoints)

    @property
    def warm(self) -> bool:
        """Whether this loop's machine code is loaded and has run once in this process."""
        return self._functions is not None and id(self._functions.run) in _warm

    @property
    def functions(self) -> codegen.Functions:
        """The compiled run and scan (loaded, or compiled, on first use)."""
        if self._functions is None:
            self._functions = codegen.load(self.source)
        return self._functions

    def run(
        self,
        *,
        steps: int,
        seed: int,
        cell: float | None = None,
        checkpoints: Sequence[float] = (),
    ) -> tuple[tuple, dict | None, float]:
        """(the loop's raw outcome, the coverage summary or None, wall time)."""
        mt, gs = layout.rng_state(random.Random(seed))
        b = self.bind
        nblocks = -(-steps // self.block)
        bk_f = np.empty((max(nblocks, 1), codegen.BLOCK_FLOATS))
        bk_i = np.empty((max(nblocks, 1), codegen.BLOCK_INTS), dtype=np.int64)
        if self.trace:
            tr_f = np.empty((max(steps, 1), codegen.TRACE_FLOATS))
            tr_i = np.empty((max(steps, 1), codegen.TRACE_INTS), dtype=np.int64)
        else:
            tr_f, tr_i = _EMPTY_F2, _EMPTY_I2
        if self.coverage:
            assert cell is not None
            floor = _floor(self.world, self.robot.radius, cell)
            done = floor.done.copy()
            lo, hi, written = layout.unions(done.shape[0])
            cs = layout.scratch(self.robot.radius, floor.cell)
            par, rows = floor.par, floor.rows
            seconds, bounds, where = self._bounds(steps, tuple(checkpoints))
            rec = np.zeros(len(bounds), dtype=np.int64)
            px, py = layout.poses()
            hs, hr = layout.segment_scratch(done.shape[0])
        else:
            done = _EMPTY_I2
            lo = hi = _EMPTY_F1
            written = _EMPTY_F2
            bounds = rec = _EMPTY_I1
            cs, par, rows = _EMPTY_F1, _EMPTY_F1, _EMPTY_F1
            px, py, hs, hr = _EMPTY_F1, _EMPTY_F1, _EMPTY_F2, _EMPTY_I1
        functions = self.functions
        run = functions.run
        args = (
            b["W_P"], b["W_ALL"], b["W_GS"], b["W_GI"], b["W_SS"], b["W_SI"],
            done, lo, hi, written, cs, rows, par, bounds, rec, px, py, hs, hr,
            tr_f, tr_i, bk_f, bk_i, self.values,
        )  # fmt: skip
        if functions.ahead_of_time:
            aot.check(aot.RUN_ARGS, (steps, self.trace, self.coverage, mt, gs, *args))
        if id(run) not in _warm:
            # Compile (or load) outside the timed run, once per loaded loop: zero steps on
            # copies of the state (fresh small arrays for the block and trace records,
            # which a run of zero steps does not write: copying them cost ~1 ms a run;
            # they come before KF, the last argument).
            copies = [a.copy() if hasattr(a, "copy") else a for a in args]
            copies[-5:-1] = (np.empty((1, a.shape[1]), a.dtype) for a in args[-5:-1])
            run(0, self.trace, self.coverage, mt.copy(), gs.copy(), *copies)
            _warm[id(run)] = run
        started = _time.perf_counter()
        try:
            out = run(steps, self.trace, self.coverage, mt, gs, *args)
        except SystemError as exc:
            # A Ctrl-C that lands inside compiled code surfaces as numba's SystemError
            # ("returned a result with an exception set") around the KeyboardInterrupt.
            if isinstance(exc.__context__, KeyboardInterrupt) or "exception set" in str(exc):
                raise KeyboardInterrupt from None
            raise
        wall = _time.perf_counter() - started
        # A run that reached a top-level final state ended early: only its blocks count.
        ran = min(nblocks, -(-int(out[0]) // self.block))
        self._last = (tr_f, tr_i, bk_f, bk_i, ran)
        summary = None
        if self.coverage:
            ran = int(out[0])  # a finished run ends before `steps`
            marks = bounds[:-1]

            def at(b: int) -> int:  # the count recorded at sample point b
                return int(rec[np.searchsorted(marks, b)])

            fc = floor.floor_cells
            cps = sorted(set(checkpoints))
            summary = {
                "percent": _percent(int(out[12]), fc),
                "cell": floor.cell,
                "floor_cells": fc,
                "cleaned_cells": int(out[12]),
                "checkpoints": {
                    _key(c): (
                        _percent(at(_boundary(c, self.dt)), fc)
                        if _boundary(c, self.dt) <= ran
                        else None
                    )
                    for c in cps
                },
                "over_time": _curve(rec[where[: np.searchsorted(seconds, ran, "right")]], fc),
            }
        return out, summary, wall

    def result(self, out: tuple, seed: int, wall: float) -> RunResult:
        compiled = self.compiled
        done, x, y, theta, vc, wc, entries, occ, nev, bumps, dist, changes = out[:12]
        finished, outcome = finish_of(compiled, int(out[14]), int(out[15]))
        if compiled.initial_active < 0 and done > 0:
            changes -= 1  # the first leaf becoming active is not a change
        return RunResult(
            behavior=compiled.name,
            kind=compiled.kind,
            file=compiled.behavior.file,
            world=self.world.name,
            seed=seed,
            dt=self.dt,
            steps=int(done),
            names=compiled.names,
            is_leaf=compiled.is_leaf,
            entries=entries.tolist(),
            occupancy=occ[: len(compiled.names)].tolist(),
            transitions=int(nev) if compiled.kind == "fsm" else int(changes),
            events=int(nev),
            bumps=int(bumps),
            distance=float(dist),
            final_pose=(float(x), float(y), float(theta)),
            final_command=(float(vc), float(wc)),
            wall_time=wall,
            interrupted=False,
            finished=finished,
            outcome=outcome,
        )

    def replay(self, out: tuple, sink: StepSink | None, hook: BlockHook | None, poses: bool):
        """Feed the sink every step and the hook every block, as the CPython loop does."""
        tr_f, tr_i, bk_f, bk_i, _ = self._last
        done = int(out[0])
        nblocks = -(-done // self.block)  # a finished run ends early
        if sink is not None:
            events = out[13].tolist()
            fl, il = tr_f[:done].tolist(), tr_i[:done].tolist()
            last = 0
            none: list[int] = []
            for k in range(done):
                x, y, theta, vc, wc = fl[k]
                bumper, active, upto = il[k]
                ev = events[last:upto] if upto > last else none
                last = upto
                sink(k, x, y, theta, vc, wc, bool(bumper), active, ev)
        if hook is not None:
            state = BlockState()
            bf, bi = bk_f[:nblocks].tolist(), bk_i[:nblocks].tolist()
            start = 0
            for n in range(nblocks):
                state.x, state.y, state.theta, state.v, state.w = bf[n]
                d, bumper, bsince, nev, bumps, rootfin, changes, active = bi[n]
                state.done, state.bumper, state.press_start = d, bool(bumper), bsince
                state.events, state.bumps, state.root_finished = nev, bumps, rootfin
                state.changes, state.active = changes, active
                if poses:
                    state.px = tr_f[start:d, 0].tolist()
                    state.py = tr_f[start:d, 1].tolist()
                start = d
                hook(state)


def simulate(
    compiled: CompiledBehavior,
    world: World,
    robot: RobotParams,
    *,
    steps: int,
    seed: int,
    sink: StepSink | None = None,
    hook: BlockHook | None = None,
    record_poses: bool = False,
    coverage: float | None = None,
    checkpoints: Sequence[float] = (),
    detector: RunDiagnostics | None = None,
) -> RunResult:
    """``runner.simulate`` on the compiled loop. With ``coverage`` (the cell size), the
    coverage summary lands in ``result.extras["coverage"]``. ``detector`` (a fresh
    RunDiagnostics) is given every block of the run, as a hook would be, in one compiled
    pass. Raises Unsupported for what the fast path cannot run, SimulationError (from the
    CPython re-run) for a failing run."""
    poses = hook is not None and record_poses
    loop = Loop(
        compiled, world, robot, trace=sink is not None or poses, coverage=coverage is not None
    )
    try:
        out, summary, wall = loop.run(
            steps=steps, seed=seed, cell=coverage, checkpoints=checkpoints
        )
    except (ArithmeticError, ValueError):
        if detector is not None:
            from ..diagnostics import chain_hooks

            hook = chain_hooks(hook, detector)
        return _on_cpython(
            compiled, world, robot, steps, seed, sink, hook, record_poses, coverage, checkpoints
        )
    loop.replay(out, sink, hook, poses)
    if detector is not None:
        from .faults import detector_after

        _, _, bk_f, bk_i, nblocks = loop._last
        detector_after(detector, loop.functions.scan, bk_f, bk_i, nblocks)
    result = loop.result(out, seed, wall)
    if summary is not None:
        result.extras["coverage"] = summary
    return result


def _on_cpython(compiled, world, robot, steps, seed, sink, hook, record_poses, cell, checkpoints):
    """The failing run again on CPython: it raises the located SimulationError (or, should
    the engines ever disagree, returns CPython's result)."""
    from ..coverage import CoverageTracker
    from ..diagnostics import chain_hooks
    from ..runner import simulate as simulate_cpython

    tracker = None
    if cell is not None:
        grid = CoverageGrid.for_world(world, robot.radius, cell)
        tracker = CoverageTracker(grid, compiled.behavior.dt, checkpoints)
        hook, record_poses = chain_hooks(tracker, hook), True
    result = simulate_cpython(
        compiled, world, robot, steps=steps, seed=seed, sink=sink, hook=hook,
        record_poses=record_poses,
    )  # fmt: skip
    if tracker is not None:
        tracker.attach(result)
    return result


def run_chunk(
    prepared,
    seeds: Sequence[int],
    *,
    duration: float | None = None,
    cell: float | None = None,
    checkpoints: Sequence[float] = (),
    diagnostics=False,
) -> list[RunResult]:
    """Many seeds of one prepared behavior (sim.api.Prepared) on one compiled loop: what
    ``sim.api.run(prepared, seed=s, coverage=cell, checkpoints=..., diagnostics=...)``
    returns for each seed, in order, bit for bit. Compiles (or loads) the loop once."""
    behavior = prepared.behavior
    compiled = prepared.compiled(events=True)
    steps = prepared.steps(duration)
    loop = chunk_loop(prepared, compiled, cell)
    results = []
    places = yaml_places(behavior) if diagnostics else None  # (once for the chunk's runs)
    for seed in seeds:
        detector = detector_for(behavior, compiled, diagnostics, places)
        try:
            out, summary, wall = loop.run(
                steps=steps, seed=seed, cell=cell, checkpoints=checkpoints
            )
        except (ArithmeticError, ValueError):
            from ..api import run_fitted

            results.append(
                run_fitted(prepared, duration=duration, seed=seed, diagnostics=diagnostics,
                    coverage=cell if cell is not None else False, checkpoints=checkpoints)
            )  # fmt: skip
            continue
        result = loop.result(out, seed, wall)
        if detector is not None:
            from .faults import detector_after

            _, _, bk_f, bk_i, nblocks = loop._last
            detector_after(detector, loop.functions.scan, bk_f, bk_i, nblocks)
            result.extras["diagnostics"] = detector.finish(result)
        if summary is not None:
            result.extras["coverage"] = summary
        results.append(result)
    return results


# The last few prepared behaviors' loops: a sweep's worker runs one grid point after another.
_chunk_loops: Recent[tuple[object, Loop]] = Recent(8)


def chunk_loop(prepared, compiled: CompiledBehavior, cell: float | None) -> Loop:
    """The loop that runs a prepared behavior's chunks, made (and its machine code loaded)
    once per process while it is among the last few used; ``warm`` makes it before worker
    processes fork, so that they inherit it ready to run."""

    def make() -> tuple[object, Loop]:
        loop = Loop(compiled, prepared.world, prepared.behavior.robot, coverage=cell is not None)
        return (prepared, loop)  # the prepared run stays referenced: its id

    return _chunk_loops.get((id(prepared), cell), make)[1]


def warm(prepared, cell: float | None) -> None:
    """Load (or compile) the chunk loop of a prepared behavior now, in this process."""
    loop = chunk_loop(prepared, prepared.compiled(events=True), cell)
    # A behavior failing at once is loaded all the same: its runs report it, located.
    with contextlib.suppress(ArithmeticError, ValueError):
        loop.run(steps=1, seed=0, cell=cell)


def unsupported_prepared(prepared) -> str | None:
    """``unsupported`` for a prepared behavior (sim.api.Prepared), compiled as the loop
    holds it (events on), once: run_chunk asks it per chunk."""
    behavior = prepared.behavior
    return unsupported(prepared.compiled(events=True), prepared.world, behavior.robot)


def unsupported(compiled: CompiledBehavior, world: World, robot: RobotParams) -> str | None:
    """Why this behavior cannot run compiled (too big to compile, a library function with
    no compiled form, an extension sensor), or None when it can."""
    from . import COMPILED_FUNCTIONS, too_big

    reason = too_big(compiled)
    if reason:
        return reason
    missing = sorted(set(compiled.functions) - COMPILED_FUNCTIONS)
    if missing:
        return f"{compiled.name}: no compiled form of {', '.join(missing)}"
    from roombactl.engine.library import EXTENSION_SENSORS

    extension = sorted(s for s in compiled.sensors_read if s in EXTENSION_SENSORS)
    if extension:  # their simulate() gives Python callables
        return f"{compiled.name}: extension sensors run in Python only ({', '.join(extension)})"
    return None
