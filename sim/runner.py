"""Run stage: the one place where a compiled behavior and the simulator are composed.

The behavior's tick and the simulator's step are pasted into a single generated loop
over local variables, compiled once per run. Observation is opt-in: without a trace
sink the loop keeps no per-step history, so memory stays flat however long the run.
"""

from __future__ import annotations

import math
import random
import time as _time
from array import array
from collections.abc import Callable
from dataclasses import dataclass, field

from roombactl.engine.compile import CompiledBehavior, contract
from roombactl.engine.compile.base import bind_functions, compile_source
from roombactl.engine.errors import SimulationError
from roombactl.engine.ir import RobotParams

from . import extension_sensors
from .kernel import clamp_lines, move_lines, not_a_number
from .world import World

# Steps per block: the loop yields to observers (progress, diagnostics) between blocks.
BLOCK_SECONDS = 0.25

# What an expression raises at run time (a division by zero, a math domain error, an
# extension's failure): the loop's catch, and a spec's checks' own (sim.specs.temporal).
RUN_FAILURES: tuple[type[Exception], ...] = (ArithmeticError, ValueError)
RUN_FAILURES_SOURCE = "(" + ", ".join(t.__name__ for t in RUN_FAILURES) + ")"

StepSink = Callable[..., None]  # emit(k, x, y, theta, v, w, bumper, active, events)


@dataclass
class BlockState:
    """What block hooks see between blocks of steps. ``px``/``py`` hold the pose at the
    start of every step of the block (only when the run records poses); hooks must not
    keep them: they are cleared after the hooks ran."""

    done: int = 0  # steps completed
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    bumper: bool = False
    press_start: int = 0  # step at which the current (or last) bumper press began
    events: int = 0  # transitions fired / leaves finished so far
    bumps: int = 0
    root_finished: int = 0  # BT: ticks on which the root returned SUCCESS or FAILURE
    changes: int = 0  # changes of the active state or leaf so far
    active: int = -1
    v: float = 0.0  # clamped command of the last step
    w: float = 0.0
    px: object = None
    py: object = None


BlockHook = Callable[[BlockState], bool | None]  # called between blocks; True stops the run


@dataclass
class LoopChecks:
    """Extra generated lines pasted into the loop by a checker (roombactl test's specs).

    ``row`` lines run every step where a trace row is emitted: the pose at the step's
    start, the clamped command ``vc``/``wc``, the bumper the behavior saw, the active
    code, and ``pa`` (the previous step's active code) are the loop's locals. ``end``
    lines run after the step's move, ``block`` lines after every block (before the hook).
    ``namespace`` adds the globals they need. Lines must stay cheap: they run per step.
    """

    init: list[str] = field(default_factory=list)
    row: list[str] = field(default_factory=list)
    end: list[str] = field(default_factory=list)
    block: list[str] = field(default_factory=list)
    namespace: dict[str, object] = field(default_factory=dict)


@dataclass
class RunResult:
    """What a run did. Counts are indexed like ``names``."""

    behavior: str
    kind: str
    file: str
    world: str
    seed: int
    dt: float
    steps: int
    names: list[str]
    is_leaf: list[bool]
    entries: list[int]
    occupancy: list[int]  # steps each name was active
    transitions: int  # FSM: transitions fired; BT: changes of the active leaf
    events: int  # transitions fired / leaves finished
    bumps: int  # rising edges of the bumper
    distance: float
    final_pose: tuple[float, float, float]
    final_command: tuple[float, float]
    wall_time: float
    interrupted: bool = False
    # FSM: the top-level final state that ended the run, and its outcome (None: it ran
    # its whole duration). It was entered on the run's last step.
    finished: str | None = None
    outcome: str | None = None
    extras: dict = field(default_factory=dict)  # filled by observers (coverage, diagnostics)

    @property
    def sim_time(self) -> float:
        return self.steps * self.dt

    def to_json(self) -> dict:
        """What ``roombactl run --json`` prints for this run (``json.dumps(..., indent=2)``
        gives the same text): sim.observe.summary.summarize, which the CLI prints. Its
        ``coverage`` and ``diagnostics`` are there when the run measured them (the CLI's
        defaults; ``run(coverage=True, diagnostics=True)``)."""
        from .observe.summary import summarize

        return summarize(self)

    @property
    def finished_time(self) -> float | None:
        """When the final state was entered: the last step's time."""
        return (self.steps - 1) * self.dt if self.finished is not None else None

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    def __repr__(self) -> str:  # short: the per-step curves in extras stay out of it
        from .observe.notebook import run_repr

        return run_repr(self)

    def __str__(self) -> str:
        """The summary ``roombactl run`` prints, as plain text: ``print(result)`` in a
        script shows what the command shows (``repr`` stays one line)."""
        from .observe.notebook import run_text

        return run_text(self)

    def _repr_html_(self) -> str:
        """Notebooks show the summary table ``roombactl run`` prints."""
        from .observe.notebook import run_html

        return run_html(self)


def block_steps(dt: float) -> int:
    """Steps per block: block lines and hooks run after every this many steps."""
    return max(1, round(BLOCK_SECONDS / dt))


def steps_for(duration: float, dt: float) -> int:
    return round(duration / dt)


def resolve_start(robot: RobotParams, world: World) -> tuple[float, float, float]:
    if isinstance(robot.start, str):
        return world.start_poses[robot.start]
    return robot.start


def step_body(
    compiled: CompiledBehavior,
    world: World,
    robot: RobotParams,
    *,
    observe: list[str],
    arrays: bool = False,
) -> list[str]:
    """One step of the fused loop, shared by both engines: tick, clamp, ``observe`` (the
    engine's trace lines: they see the step's start pose and clamped command), move,
    contact, sensors, occupancy. ``arrays``: the world's array form (compiled engine)."""
    dt = compiled.behavior.dt
    active = compiled.active_local
    body: list[str] = []
    if compiled.reads_time:
        body.append(f"time_ = k * {dt!r}")
    body += compiled.tick
    body += clamp_lines(robot.max_linear_speed, robot.max_angular_speed)
    body += observe
    body += ["px = x", "py = y"]
    body += move_lines(dt)
    if compiled.status_local:
        body += [f"if {compiled.status_local}:", "    rootfin += 1"]
    on_hit = [
        "if not bumper:",
        "    bumps += 1",
        "    bsince = k + 1",
        "    bumper = True",
        "dist += fn_hypot(x - px, y - py)",
    ]
    on_free = ["bumper = False", "free += abs(vc)"]  # times dt once, at the end
    step = robot.max_linear_speed * dt  # the longest move of one step
    body += world.contact_code(
        robot.radius, on_hit, on_free, compiled.sensors_read, step=step, arrays=arrays
    )
    body += world.sensor_code(robot.radius, compiled.sensors_read, arrays=arrays)
    # Python callables, each failure located at the sensor's robot.sensors entry.
    body += extension_sensors.sensor_lines(compiled.sensors_read, compiled.behavior)
    body += [
        f"if {active} != pa:",
        "    occ[pa] += k - since",
        "    since = k",
        f"    pa = {active}",
        "    changes += 1",
    ]
    return body


def finish_lines(compiled: CompiledBehavior) -> list[str]:
    """Ends a loop (inner, then outer) after the step on which a top-level final state
    was entered: both engines paste it, so a finished run has the same steps in each."""
    if compiled.finished_local is None:
        return []
    return [f"if {compiled.finished_local}:", "    break"]


def finish_of(compiled: CompiledBehavior, code: int, active: int) -> tuple[str | None, str | None]:
    """(final state, outcome) from a loop's finish code and last active state."""
    if not code:
        return None, None
    return compiled.names[active], ("success", "failure")[int(code) - 1]


def build_loop(
    compiled: CompiledBehavior,
    world: World,
    robot: RobotParams,
    *,
    trace: bool,
    block: int,
    record_poses: bool = False,
    watch: tuple[str, ...] = (),
    checks: LoopChecks | None = None,
) -> str:
    """Generate the source of ``run(steps, emit, hook)`` for this behavior and world.
    ``watch`` holds the expressions (mostly bare locals: sim.api.watched_locals) copied
    into the list ``VV`` before every emitted step."""
    n = len(compiled.names)
    dt = compiled.behavior.dt
    active = compiled.active_local
    observe = []
    if trace:
        observe = [f"VV[{i}] = {local}" for i, local in enumerate(watch)]
        observe += [f"emit(k, x, y, theta, vc, wc, bumper, {active}, EV)", "if EV:", "    EV = []"]
    if checks is not None:
        observe += checks.row
    body = step_body(compiled, world, robot, observe=observe)
    if record_poses:
        body = ["PXa(x)", "PYa(y)", *body]
    if checks is not None:
        body += checks.end
    body += finish_lines(compiled)
    x0, y0, th0 = resolve_start(robot, world)
    init_active = compiled.initial_active if compiled.initial_active >= 0 else n
    lines = [
        f"DT = {dt!r}",
        "def run(steps, emit, hook):",
        f"    x = {float(x0)!r}; y = {float(y0)!r}; theta = {float(th0)!r}",
        "    bumper = False; bumper_left = False; bumper_right = False",
        "    wall_distance = fn_inf",
        "    vc = 0.0; wc = 0.0",
        f"    occ = [0] * {n + 1}",
        "    bumps = 0; dist = 0.0; free = 0.0; changes = 0; since = 0",
        "    k = 0; done = 0; stopped = False; rootfin = 0; bsince = 0",
        "    PX = array('d'); PY = array('d'); PXa = PX.append; PYa = PY.append",
        "    state = BlockState(px=PX, py=PY)",
    ]
    # Range sensors read the start pose before the first tick (the bumper starts false).
    lines += ["    " + line for line in world.sensor_code(robot.radius, compiled.sensors_read)]
    # The initial state's on_enter may read `time` or fail like any tick: inside the try;
    # so is the start pose's reading of extension sensors (their code may fail too).
    lines += [f"    pa = {init_active}", f"    {active} = -1", "    time_ = 0.0"]
    if checks is not None:
        lines += ["    " + line for line in checks.init]
    lines += ["    try:"]
    readings = extension_sensors.sensor_lines(compiled.sensors_read, compiled.behavior)
    lines += ["        " + line for line in readings]
    lines += ["        " + line for line in contract.setup_lines(compiled)]
    lines += [
        f"        for b0 in range(0, steps, {block}):",
        f"            for k in range(b0, min(b0 + {block}, steps)):",
    ]
    lines += ["                " + line for line in body]
    lines += [
        "            done = k + 1",
        *["            " + line for line in (checks.block if checks is not None else [])],
        "            if hook is not None:",
        "                state.done = done; state.x = x; state.y = y; state.theta = theta",
        "                state.bumper = bumper; state.press_start = bsince; state.events = nev",
        "                state.bumps = bumps; state.root_finished = rootfin",
        "                state.changes = changes",
        f"                state.active = {active}; state.v = vc; state.w = wc",
        "                if hook(state):",
        "                    stopped = True",
        "                    break",
        "                del PX[:]; del PY[:]",
        *["            " + line for line in finish_lines(compiled)],
        "    except KeyboardInterrupt:",
        "        stopped = True",
        "        done = k",
        f"    except {RUN_FAILURES_SOURCE} as exc:",
        f"        return ('error', k, {active}, exc)",
        "    occ[pa] += done - since",
        "    return ('ok', done, stopped, x, y, theta, vc, wc, entries, occ, nev, bumps,"
        f" dist + free * DT, changes, {compiled.finished_local or '0'}, {active})",
    ]
    return "\n".join(lines) + "\n"


def _loop(
    compiled: CompiledBehavior,
    world: World,
    robot: RobotParams,
    seed: int,
    source: str,
    filename: str,
    extra: dict[str, object],
    *,
    checked: bool,
) -> Callable:
    """The generated ``run`` over a fresh namespace: the run's generator, the library
    (``checked``: failing in the product's words), the world's and the sensors' bindings."""
    namespace: dict[str, object] = {
        "array": array,
        "BlockState": BlockState,
        "fn_cos": math.cos,
        "fn_sin": math.sin,
        "fn_hypot": math.hypot,
        "fn_inf": math.inf,
        "fn_nan": not_a_number,
        **bind_functions(compiled, random.Random(seed), checked=checked),
        **world.bindings(robot.radius, robot.max_linear_speed * compiled.behavior.dt),
        **extension_sensors.bindings(world, robot.radius, compiled.sensors_read),
        **extra,
    }
    contract.register_source(filename, source)
    code = compile_source(source, filename, compiled.behavior)
    exec(code, namespace)  # generated from a validated spec; expressions are whitelisted
    return namespace["run"]  # type: ignore[return-value]


def _failure(compiled, world, robot, seed: int, block: int, failed: tuple) -> SimulationError:
    """The located error of a failed run. The loop binds the library's bare functions
    (math's messages name no call, and a checked call costs: engine.library); so the run
    goes again up to the failing step with the checked ones, unobserved (no trace, hook
    or checks), its values the same bit for bit, for the message that says which call
    failed and why. Should it not fail alike (an extension sensor that is not
    deterministic), the first failure stands."""
    _, k, active, exc = failed
    filename = f"<roombactl:{compiled.name}>"
    source = build_loop(compiled, world, robot, trace=False, block=block)
    told = f"<roombactl:{compiled.name}:failed>"
    again = _loop(compiled, world, robot, seed, source, told, {}, checked=True)(k + 1, None, None)
    if again[0] == "error" and again[1] == k:
        _, k, active, exc = again
        filename = told
    return contract.runtime_error(compiled, filename, k * compiled.behavior.dt, active, exc, step=k)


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
    watch: tuple[str, ...] = (),
    values: list | None = None,
    checks: LoopChecks | None = None,
) -> RunResult:
    """Run ``steps`` steps. ``sink`` receives every step (pose at the step's start, the
    clamped command applied during it, the bumper reading the behavior saw, what was
    active); ``hook`` is called between blocks and may stop the run by returning True."""
    dt = compiled.behavior.dt
    block = block_steps(dt)
    source = build_loop(
        compiled,
        world,
        robot,
        trace=sink is not None,
        block=block,
        record_poses=record_poses and hook is not None,
        watch=watch if sink is not None else (),
        checks=checks,
    )
    filename = f"<roombactl:{compiled.name}>"
    extra = {"VV": values if values is not None else [], **(checks.namespace if checks else {})}
    loop = _loop(compiled, world, robot, seed, source, filename, extra, checked=False)
    started = _time.perf_counter()
    outcome = loop(steps, sink, hook)
    wall = _time.perf_counter() - started
    if outcome[0] == "error":
        raise _failure(compiled, world, robot, seed, block, outcome)
    _, done, stopped, x, y, theta, vc, wc, entries, occ, nev, bumps, dist, changes = outcome[:14]
    finished, outcome_name = finish_of(compiled, outcome[14], outcome[15])
    if compiled.initial_active < 0 and done > 0:
        changes -= 1  # the first leaf becoming active is not a change
    return RunResult(
        behavior=compiled.name,
        kind=compiled.kind,
        file=compiled.behavior.file,
        world=world.name,
        seed=seed,
        dt=dt,
        steps=done,
        names=compiled.names,
        is_leaf=compiled.is_leaf,
        entries=entries,
        occupancy=occ[: len(compiled.names)],
        transitions=nev if compiled.kind == "fsm" else changes,
        events=nev,
        bumps=bumps,
        distance=dist,
        final_pose=(x, y, theta),
        final_command=(vc, wc),
        wall_time=wall,
        interrupted=stopped and done < steps and finished is None,
        finished=finished,
        outcome=outcome_name,
    )
