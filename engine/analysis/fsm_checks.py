"""FSM checks: never-true and shadowed transitions, then reachability and trap states
over the transitions that can actually fire."""

from __future__ import annotations

from .. import ir
from . import intervals
from .base import Findings, quote


def check_fsm(behavior: ir.Behavior, out: Findings) -> None:
    fsm = behavior.fsm
    assert fsm is not None
    live: dict[int, list[ir.Transition]] = {}
    for state in fsm.states:
        live[state.index] = _transitions(state, behavior.dt, out)
    _reachability(fsm, live, out)
    _traps(fsm, live, out)


def _transitions(state: ir.State, dt: float, out: Findings) -> list[ir.Transition]:
    """Warn about the state's dead transitions; return those that can fire."""
    alive, earlier = [], []
    for position, tr in enumerate(state.transitions):
        d = out.dnf(tr.condition)
        where = (*tr.path, "when")
        if intervals.never_true(d):
            out.warn(
                "never-true",
                where,
                f"{quote(tr.condition)} can never be true, so the transition to "
                f"{tr.target_name} never fires",
            )
        else:
            culprit = intervals.pre_empted(d, [out.dnf(t.condition) for t in earlier], dt)
            if culprit is None:
                alive.append(tr)
            else:
                first = earlier[culprit]
                first_dnf = out.dnf(first.condition)
                if intervals.always_true(first_dnf):
                    why = "is always true"
                elif intervals.true_at_entry(first_dnf):
                    why = "holds at t = 0, so it fires at the first check after entry"
                else:
                    why = "always fires first"
                out.warn(
                    "shadowed-transition",
                    where,
                    f"transition {position} ({quote(tr.condition)} → {tr.target_name}) never "
                    f"fires: transition {state.transitions.index(first)} "
                    f"({quote(first.condition)} → {first.target_name}) {why}",
                )
        earlier.append(tr)
    return alive


def _reachability(fsm: ir.Fsm, live: dict[int, list[ir.Transition]], out: Findings) -> None:
    def reach(edges: dict[int, list[ir.Transition]]) -> set[int]:
        seen, todo = {fsm.initial}, [fsm.initial]
        while todo:
            for tr in edges[todo.pop()]:
                if tr.target not in seen:
                    seen.add(tr.target)
                    todo.append(tr.target)
        return seen

    reached = reach(live)
    declared = reach({s.index: s.transitions for s in fsm.states})
    initial = fsm.states[fsm.initial].name
    for state in fsm.states:
        if state.index in reached:
            continue
        how = (
            "only through transitions that can never fire"
            if state.index in declared
            else f"by no path of transitions from the initial state {initial}"
        )
        out.warn("unreachable-state", state.path, f"state {state.name} is reached {how}", key=True)


def _traps(fsm: ir.Fsm, live: dict[int, list[ir.Transition]], out: Findings) -> None:
    for state in fsm.states:
        if state.final or live[state.index]:
            continue
        if state.transitions:
            message = (
                f"state {state.name} has no transition that can fire: once entered it is "
                "never left (mark it `final: true` if that is intended)"
            )
        else:
            message = (
                f"state {state.name} has no outgoing transition: once entered it is never "
                "left (mark it `final: true` if that is intended)"
            )
        out.warn("trap-state", state.path, message, key=True)
