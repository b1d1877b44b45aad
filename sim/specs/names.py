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

from typing import NamedTuple

from roombactl.engine import ir
from roombactl.engine.expressions import ExpressionError, NameFunction, Scope, closest
from roombactl.engine.library import BOOL, ODOMETRY, SIM_TIME_LOCAL, TIMER
from roombactl.sim.variables import readable_variables, state_variables

# `t` is the time in the current state, which only a behavior has: said where a spec's
# names are (the scope), so the message and its hint cannot part.
TIMER_HINT = (
    "is not available in a spec: `t` is a state's own time; use `time` (the run's time, "
    "k·dt), or for how long a state lasts `after: entered('S')` with `then: left('S')` "
    "and `within: SECONDS`"
)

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


class StateNames(NamedTuple):
    ranges: dict[str, list[tuple[int, int]]]
    ambiguous: dict[str, list[str]]  # a short name in a machine -> the paths it ends


def state_names(behavior: ir.Behavior) -> StateNames:
    """What a spec may name (``in_state``, ``entered``, ``left``) -> the active codes it
    covers. The names are those traces, summaries and coverage show: paths (``GoHome/Face``;
    a tree run by a state, ``Work/Clean/cleaning/clean/MoveForward``; a machine leaf's
    states, ``root/seek/Search``), each covering every active code at or below it; and each
    path's last part, which is how an instance is named (``cruise_again``, an include's
    ``esc2``) whatever its root leaf is called. A tree node's own name (``Forward``, the
    action both ``Cruise`` instances run) names it too. And the short names that are
    ambiguous in a machine, each with the paths it could mean, for the error to list."""
    names = _compiled_names(behavior)
    codes: dict[str, list[int]] = {}
    for code, name in enumerate(names):
        parts = name.split("/")
        for depth in range(1, len(parts) + 1):
            codes.setdefault("/".join(parts[:depth]), []).append(code)
    shorts: dict[str, set[str]] = {}
    for name in codes:
        shorts.setdefault(name.rsplit("/", 1)[-1], set()).add(name)
    for name, path in _tree_nodes(behavior):
        shorts.setdefault(name, set()).add(path)
    ambiguous: dict[str, list[str]] = {}
    for short, paths in shorts.items():
        if short in codes:
            continue
        # A tree's names are not unique (two instances of one include share theirs): a
        # shared name stands for them all. A machine's state names are unique, so a short
        # name two of its paths end with (the same escape leaf in two states' trees) is
        # ambiguous there: name one by its path.
        if len(paths) == 1 or behavior.fsm is None:
            codes[short] = sorted({c for path in paths for c in codes[path]})
        else:
            ambiguous[short] = sorted(paths, key=lambda path: min(codes[path]))
    return StateNames({name: _runs(found) for name, found in codes.items()}, ambiguous)


def unknown_name(name: str, names: StateNames, what: str) -> str:
    """Why a spec cannot name ``name``: ambiguous (its paths listed), or unknown with the
    nearest names, a near miss of an ambiguous short name offering its paths."""
    paths = names.ambiguous.get(name)
    if paths is not None:
        return f"{name!r} is ambiguous here: {', '.join(paths)}; give the path"
    close = closest(name, [*names.ranges, *names.ambiguous])
    offers = names.ambiguous.get(close, [close]) if close is not None else []
    quoted = [repr(offer) for offer in offers]
    hint = f" (did you mean {' or '.join(quoted)}?)" if quoted else ""
    return f"unknown {what} {name!r}{hint}"


def _tree_nodes(behavior: ir.Behavior):
    """(own name, path as compiled) of each tree node: the behavior's, or its states'."""
    for node in behavior.nodes():
        yield node.name, node.path
    for state in behavior.fsm.states if behavior.fsm is not None else ():
        for node in state.tree.nodes() if state.tree is not None else ():
            yield node.name, f"{state.display}/{node.path}"


def _compiled_names(behavior: ir.Behavior) -> list[str]:
    from roombactl.engine.compile import compile_behavior

    return compile_behavior(behavior).names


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


# The functions a spec calls with a name (a state's, or a node's): `in_state('GoBack')`.
NAME_FUNCTIONS = ("in_state", "entered", "left")


def spec_scope(behavior: ir.Behavior, *, at: bool = False) -> Scope:
    """The scope of a spec expression about ``behavior``. ``at``: evaluated at an instant
    (``at: T``), where ``coverage`` is known too."""
    active = active_local(behavior)
    names = state_names(behavior)
    what = "state" if behavior.kind == "fsm" else "node"

    def lookup(name: str) -> list[tuple[int, int]]:
        if name not in names.ranges:
            raise ExpressionError(unknown_name(name, names, what))
        return names.ranges[name]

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
    assert tuple(functions) == NAME_FUNCTIONS
    sensors = {name: name for name in ODOMETRY}
    sensors["bumper"] = "bumper"
    for name in behavior.sensors_read:
        sensors[name] = name
    own, hints = _behavior_variables(behavior)
    hints[TIMER] = TIMER_HINT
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
    own = state_variables(behavior, readable)
    return {**readable.locals, **{n: v.local for n, v in own.found.items()}}, readable.ambiguous
