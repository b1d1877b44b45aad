"""The names a spec's expressions can read, as an extension of the behavior's own scope.

Expectations compile with the engine's expression compiler (engine.expressions), against
a Scope built here: the behavior's constants, the robot's pose and sensors, the clamped
command, the behavior's variables, ``time``, ``dt``, ``bumps``, ``distance``,
``coverage`` (at checkpoints only), and three name functions, ``in_state('S')``,
``entered('S')`` and ``left('S')``, which compile inline to comparisons of the run
loop's active code (no call per step). Every name maps to a local of the generated run
loop (sim.runner), where the checks run.
"""

from __future__ import annotations

from roombactl.engine import ir
from roombactl.engine.expressions import ExpressionError, NameFunction, Scope, suggest
from roombactl.engine.library import BOOL, ODOMETRY, SIM_TIME_LOCAL
from roombactl.sim.variables import readable_variables

# Spec-only names -> the run loop's locals (see LoopChecks in sim.runner).
COMMAND = {"v": "vc", "w": "wc"}
BUMPS, DISTANCE, COVERAGE = "bumps", "dist_", "cov_"
DISTANCE_SOURCE = "dist + free * DT"  # the loop's running distance, as the run reports it
PREVIOUS = "pa"  # the loop's active code of the previous step
BUILTIN_MEANING = {
    "bumps": "the bump count",
    "distance": "the metres travelled",
    "coverage": "the floor coverage",
}


def active_local(behavior: ir.Behavior) -> str:
    from roombactl.engine.compile import compile_behavior

    return compile_behavior(behavior).active_local


def state_ranges(behavior: ir.Behavior) -> dict[str, list[tuple[int, int]]]:
    """Each state, leaf or tree node (by name and by path) -> the active codes it covers:
    a tree node covers the leaves under it, which are numbered consecutively."""
    out: dict[str, list[tuple[int, int]]] = {}
    if behavior.fsm is not None:
        return _path_ranges(_compiled_names(behavior))
    for node in behavior.nodes():
        last = max(n.index for n in node.walk())
        span = (node.index, last)
        out.setdefault(node.path, []).append(span)
        if node.name != node.path:
            out.setdefault(node.name, []).append(span)
    return out


def _compiled_names(behavior: ir.Behavior) -> list[str]:
    from roombactl.engine.compile import compile_behavior

    return compile_behavior(behavior).names


def _path_ranges(names: list[str]) -> dict[str, list[tuple[int, int]]]:
    """A machine's active names are paths (``GoHome/Face``, a tree run by a state:
    ``Work/Clean/cleaning/clean/MoveForward``): a name covers every active code at or
    below it, and a last component that only one path ends with names that path too."""
    codes: dict[str, list[int]] = {}
    for code, name in enumerate(names):
        parts = name.split("/")
        for depth in range(1, len(parts) + 1):
            codes.setdefault("/".join(parts[:depth]), []).append(code)
    ends: dict[str, list[str]] = {}
    for name in names:
        ends.setdefault(name.rsplit("/", 1)[-1], []).append(name)
    for short, paths in ends.items():
        if len(paths) == 1 and short not in codes:
            codes[short] = codes[paths[0]]
    return {name: _runs(sorted(found)) for name, found in codes.items()}


def _runs(codes: list[int]) -> list[tuple[int, int]]:
    runs: list[tuple[int, int]] = []
    for code in codes:
        if runs and runs[-1][1] == code - 1:
            runs[-1] = (runs[-1][0], code)
        else:
            runs.append((code, code))
    return runs


def _inside(ranges: list[tuple[int, int]], local: str) -> str:
    parts = [f"{local} == {lo}" if lo == hi else f"{lo} <= {local} <= {hi}" for lo, hi in ranges]
    return "(" + " or ".join(parts) + ")"


def spec_scope(behavior: ir.Behavior, *, at: bool = False) -> Scope:
    """The scope of a spec expression about ``behavior``. ``at``: evaluated at an instant
    (``at: T``), where ``coverage`` is known too."""
    active = active_local(behavior)
    ranges = state_ranges(behavior)
    what = "state" if behavior.kind == "fsm" else "node"

    def lookup(name: str) -> list[tuple[int, int]]:
        if name not in ranges:
            raise ExpressionError(f"unknown {what} {name!r}{suggest(name, ranges)}")
        return ranges[name]

    def in_state(name: str) -> str:
        return _inside(lookup(name), active)

    def entered(name: str) -> str:
        span = lookup(name)
        return f"({_inside(span, active)} and (k == 0 or not {_inside(span, PREVIOUS)}))"

    def left(name: str) -> str:
        span = lookup(name)
        return f"({_inside(span, PREVIOUS)} and not {_inside(span, active)})"

    functions = {
        f.name: f
        for f in (
            NameFunction("in_state", BOOL, in_state, "the state (or a leaf under the node) ran"),
            NameFunction("entered", BOOL, entered, "it became active at this step"),
            NameFunction("left", BOOL, left, "it was active at the step before, not now"),
        )
    }
    sensors = {name: name for name in ODOMETRY}
    sensors["bumper"] = "bumper"
    for name in behavior.sensors_read:
        sensors[name] = name
    own, hints = _behavior_variables(behavior)
    builtins = {"bumps": BUMPS, "distance": DISTANCE, "coverage": COVERAGE}
    for name in own.keys() & builtins.keys():  # which one a spec means, nobody could tell
        hints[name] = (
            f"is a spec's own name ({BUILTIN_MEANING[name]}) and a variable of "
            f"{behavior.file} too: a spec cannot tell which it reads; rename the variable"
        )
        del own[name], builtins[name]
    if not at:
        builtins.pop("coverage", None)
    variables = {**own, **COMMAND, **builtins}
    constants = {"dt": behavior.dt, **behavior.constants}
    return Scope(
        constants=constants,
        sensors=sensors,
        variables=variables,
        kinds={n: behavior.local_kinds.get(local, "number") for n, local in variables.items()},
        sim_time=SIM_TIME_LOCAL,
        allow_draws=False,
        where="in a spec",
        name_functions=functions,
        hints=hints,
    )


def _behavior_variables(behavior: ir.Behavior) -> tuple[dict[str, str], dict[str, str]]:
    """Behavior-wide variables (sim.variables), and on_enter variables that belong to one
    state or leaf definition (a name assigned in several owners' on_enter is ambiguous:
    left out); and the names that cannot be read, with why."""
    readable = readable_variables(behavior)
    out = dict(readable.locals)
    owned: dict[str, set[str]] = {}
    owners = behavior.fsm.states if behavior.fsm is not None else behavior.leaves()
    for owner in owners:
        hooks = [owner.on_enter, getattr(owner, "on_exit", None), getattr(owner, "on_halt", None)]
        for hook in hooks:
            for a in hook.assigns if hook is not None else ():
                owned.setdefault(a.name, set()).add(a.local)
    for name, locals_ in owned.items():
        if name not in out and name not in readable.ambiguous and len(locals_) == 1:
            out[name] = next(iter(locals_))
    return out, readable.ambiguous
