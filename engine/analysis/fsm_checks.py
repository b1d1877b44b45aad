"""FSM checks: never-true and shadowed transitions, then reachability and trap states
over the transitions that can actually fire, inside compound states too.

In a compound state's transitions, ``done`` and ``outcome == success`` / ``failure`` are
known: a compound state without a final child is never done, and an outcome no final
child gives never comes (``engine.hierarchy``). In a tree state's, ``tree_status ==
success`` / ``failure`` is known the same way: an outcome the tree's inference
(``outcomes.py``) rules out never comes."""

from __future__ import annotations

import re

from .. import hierarchy, ir
from ..library import TIMER
from . import intervals
from .base import Findings, quote, source_names
from .outcomes import FAILURE, RUNNING, SUCCESS, Inference, infer


def check_fsm(behavior: ir.Behavior, out: Findings) -> None:
    fsm = behavior.fsm
    assert fsm is not None
    live: dict[int, list[ir.Transition]] = {}
    for state in fsm.states:
        live[state.index] = _transitions(fsm, state, behavior.dt, out)
    _reachability(fsm, live, out)
    _traps(fsm, live, out)
    _final_exits(fsm, live, out)


# `NAME == VALUE` (either way round), as a condition's literal says it: `outcome == 1.0`.
_EQUALS = re.compile(r"^(?:(\w+) == (\S+)|(\S+) == (\w+))$")
# What a tree state's tree can return -> the value its tree_status then holds.
_STATUS = {
    RUNNING: 0.0,
    SUCCESS: hierarchy.OUTCOMES["success"],
    FAILURE: hierarchy.OUTCOMES["failure"],
}


def _known(fsm: ir.Fsm, state: ir.State, dt: float, out: Findings) -> dict[str, set[float]]:
    """The values the names only a state's own transitions read can take where they are
    checked: a compound state's ``outcome`` (0 while not done, else what a final child
    gives), a tree state's ``tree_status`` (what its tree can return: an outcome the
    inference rules out never comes)."""
    if state.children:
        finals = {
            hierarchy.OUTCOMES[fsm.states[k].outcome or ""]
            for k in state.children
            if fsm.states[k].outcome
        }
        return {hierarchy.OUTCOME: {0.0, *finals}}
    tree = _tree(state, dt, out)
    if tree is None:
        return {}
    root, result = tree
    return {hierarchy.TREE_STATUS: {_STATUS[o] for o in result.outcomes[root.index]}}


def _tree(state: ir.State, dt: float, out: Findings) -> tuple[ir.Node, Inference] | None:
    """A tree state's tree and what it can return."""
    root = state.tree.tree if state.tree is not None else None
    return None if root is None else (root, infer(root, dt, out.dnf))


def _impossible(literal: tuple[str, bool], known: dict[str, set[float]]) -> bool:
    """Whether a literal of a state's condition can never hold, given ``_known``."""
    text, positive = literal
    if text == hierarchy.DONE:
        return positive and known.get(hierarchy.OUTCOME) == {0.0}
    found = _EQUALS.match(text)
    if found is None or not positive:
        return False
    name, value = (found[1], found[2]) if found[1] in known else (found[4], found[3])
    if name not in known:
        return False
    try:
        return float(value) not in known[name]
    except ValueError:
        return False


def _because(state: ir.State, tr: ir.Transition, dt: float, out: Findings) -> str:
    """Why a condition that could hold as written never does: its tree's outcomes."""
    tree = _tree(state, dt, out)
    if tree is None or intervals.never_true(out.dnf(tr.condition)):
        return ""
    root, result = tree
    return f" (the state's tree can only return {result.text(root)})"


def _dnf(tr: ir.Transition, known: dict[str, set[float]], out: Findings) -> intervals.Dnf:
    d = out.dnf(tr.condition)
    if not known or not d:
        return d
    return [c for c in d if not any(_impossible(lit, known) for lit in c.literals)]


def _transitions(fsm: ir.Fsm, state: ir.State, dt: float, out: Findings) -> list[ir.Transition]:
    """Warn about the state's dead transitions; return those that can fire."""
    alive, earlier = [], []
    known = _known(fsm, state, dt, out) if state.transitions else {}
    outer = _outer(fsm, state, out) if state.transitions else []
    for position, tr in enumerate(state.transitions):
        d = _dnf(tr, known, out)
        where = (*tr.path, "when")
        if intervals.never_true(d):
            out.warn(
                "never-true",
                where,
                f"{quote(tr.condition)} can never be true{_because(state, tr, dt, out)}, so "
                f"the transition to {tr.target_name} never fires",
            )
            earlier.append(tr)
            continue
        firsts = [d for _, _, d in outer] + [_dnf(t, known, out) for t in earlier]
        found = intervals.culprits(d, firsts, dt)
        if found is None:
            alive.append(tr)
        else:
            message = _shadow_message(state, position, tr, outer, earlier, found, firsts)
            out.warn("shadowed-transition", where, message)
        earlier.append(tr)
    return alive


# What a condition means in one state only: its timer, a compound state's done/outcome, a
# tree state's tree_status. The same text in an enclosing state says something else.
_PER_STATE = frozenset({TIMER, *hierarchy.NAMES, hierarchy.TREE_STATUS})


def _outer(
    fsm: ir.Fsm, state: ir.State, out: Findings
) -> list[tuple[ir.State, ir.Transition, intervals.Dnf]]:
    """The enclosing states' transitions, in the order they are checked (outermost first,
    all before the state's own), that can pre-empt the state's: only those whose condition
    means the same in the child, so no per-state name, no draw (a draw is a new number
    at each check) and no variable local to the enclosing state (`wait` set by its hook
    and not declared under `variables:` is its own, not the child's `wait`). Such a
    condition holds whenever one it is implied by does, and it is checked first on every
    tick on which the child's is (``true`` fires at once)."""
    shared = {a.local for a in out.behavior.variables}
    found = []
    for s in fsm.chain(state.index)[:-1]:
        own = _own_locals(s) - shared
        found += [
            (s, tr, out.dnf(tr.condition))
            for tr in s.transitions
            if not tr.condition.draws
            and not (tr.condition.names & _PER_STATE)
            and not (source_names(tr.condition) & own)
        ]
    return found


def _own_locals(state: ir.State) -> set[str]:
    """The locals a state's hooks and transitions set. One not declared under
    `variables:` is the state's own: the same name in a child is another variable."""
    assigns = state.on_enter.assigns + state.on_exit.assigns
    return {a.local for a in assigns + [a for tr in state.transitions for a in tr.do]}


_ENCLOSING = " (an enclosing state's transitions come first)"


def _shadow_message(
    state: ir.State,
    position: int,
    tr: ir.Transition,
    outer: list[tuple[ir.State, ir.Transition, intervals.Dnf]],
    earlier: list[ir.Transition],
    found: dict[int, bool],
    firsts: list[intervals.Dnf],
) -> str:
    """Why a transition never fires, true to its case: one earlier transition that holds
    whenever it does, is always true, holds at entry or fires by a deadline first; or
    several that only between them do (an enclosing state's and its own, say)."""
    enclosed = any(i < len(outer) for i in found)
    # Numbered from 1 in the state, as `graph` numbers them.
    head = f"transition {position + 1}" + (f" of {state.display}" if enclosed else "")
    head += f" ({quote(tr.condition)} → {tr.target_name}) never fires: "
    names = [_culprit_text(state, outer, earlier, i, enclosed) for i in sorted(found)]
    if len(names) > 1:
        return (
            f"{head}whenever it could, one of {', '.join(names[:-1])} and {names[-1]}, "
            f"checked before it, fires first{_ENCLOSING if enclosed else ''}"
        )
    ((index, implied),) = found.items()
    if index < len(outer):
        return f"{head}{names[0]} is checked first and holds whenever it does{_ENCLOSING}"
    first = firsts[index]
    if intervals.always_true(first):
        why = "is always true"
    elif intervals.true_at_entry(first):
        why = "holds at t = 0, so it fires at the first check after entry"
    elif implied:
        why = "is checked first and holds whenever it does"
    else:
        why = "always fires first"
    return f"{head}{names[0]} {why}"


def _culprit_text(
    state: ir.State,
    outer: list[tuple[ir.State, ir.Transition, intervals.Dnf]],
    earlier: list[ir.Transition],
    index: int,
    enclosed: bool,
) -> str:
    """An earlier transition, as a shadow message names it: an enclosing state's by its
    owner, the state's own by its number (and its name, beside an enclosing state's)."""
    if index < len(outer):
        owner, tr, _ = outer[index]
        whose, number = f"{owner.display}'s ", owner.transitions.index(tr) + 1
    else:
        tr = earlier[index - len(outer)]
        whose = f"{state.display}'s " if enclosed else ""
        number = state.transitions.index(tr) + 1
    return f"{whose}transition {number} ({quote(tr.condition)} → {tr.target_name})"


def _reachability(fsm: ir.Fsm, live: dict[int, list[ir.Transition]], out: Findings) -> None:
    def reach(edges: dict[int, list[ir.Transition]]) -> set[int]:
        """Entering a state enters its ancestors and its initial child (down to a leaf);
        a state once entered can take any of its transitions, whichever child is active.
        (A history child was entered before, so it is reached already.)"""
        seen: set[int] = set()
        todo: list[int] = []

        def enter(index: int) -> None:
            for s in fsm.chain(index):
                if s.index not in seen:
                    seen.add(s.index)
                    todo.append(s.index)
            state = fsm.states[index]
            while state.initial is not None:
                state = fsm.states[state.initial]
                if state.index not in seen:
                    seen.add(state.index)
                    todo.append(state.index)

        enter(fsm.initial)
        while todo:
            for tr in edges[todo.pop()]:
                enter(tr.target)
        return seen

    reached = reach(live)
    declared = reach({s.index: s.transitions for s in fsm.states})
    initial = fsm.states[fsm.initial].display
    for state in fsm.states:
        if state.index in reached:
            continue
        how = (
            "only through transitions that can never fire"
            if state.index in declared
            else f"by no path of transitions from the initial state {initial}"
        )
        out.warn(
            "unreachable-state", state.path, f"state {state.display} is reached {how}", key=True
        )


def _inside(fsm: ir.Fsm, index: int, ancestor: int) -> bool:
    return any(s.index == ancestor for s in fsm.chain(index))


def _leaves_it(fsm: ir.Fsm, state: ir.State, live: dict[int, list[ir.Transition]]) -> bool:
    """Whether a transition that can fire leaves ``state`` once entered: one of its own or
    an enclosing state's, or one inside it to a state outside it."""
    if any(live[s.index] for s in fsm.chain(state.index)):
        return True
    inside = [
        s for s in fsm.states if s.index != state.index and _inside(fsm, s.index, state.index)
    ]
    return any(not _inside(fsm, tr.target, state.index) for s in inside for tr in live[s.index])


def _traps(fsm: ir.Fsm, live: dict[int, list[ir.Transition]], out: Findings) -> None:
    for state in fsm.states:
        if state.final or _leaves_it(fsm, state, live):
            continue
        if any(s.final for s in fsm.chain(state.index)):
            continue  # inside a state declared to have no way out
        kind = "compound state" if state.children else "state"
        if state.children:
            message = (
                f"{kind} {state.display}: no transition that can fire leads out of it: once "
                "entered it is never left (mark it `final: true` if that is intended)"
            )
        elif any(s.transitions for s in fsm.chain(state.index)):
            message = (
                f"state {state.display} has no transition that can fire: once entered it is "
                "never left (mark it `final: true` if that is intended)"
            )
        else:
            message = (
                f"state {state.display} has no outgoing transition: once entered it is never "
                "left (mark it `final: true` if that is intended)"
            )
        out.warn("trap-state", state.path, message, key=True)


def _final_exits(fsm: ir.Fsm, live: dict[int, list[ir.Transition]], out: Findings) -> None:
    """`final: true` says a state has no way out, and only silences trap-state: the run
    goes on in it, and its transitions fire as written. One that can fire and lead out
    (its own, or one inside it to a state outside it) contradicts it: said at each.
    (An enclosing state's transitions are that state's way out, not this one's.)"""
    for state in fsm.states:
        if not state.final or state.outcome:  # a final success/failure: validate's errors
            continue
        inside = [s for s in fsm.states if _inside(fsm, s.index, state.index)]
        for tr in (tr for s in inside for tr in live[s.index]):
            if _inside(fsm, tr.target, state.index):
                continue  # to itself or within it: still in it
            out.warn(
                "final-has-exit",
                (*tr.path, "to"),
                f"state {state.display} is declared `final: true` (meant to have no way "
                f"out), but this transition ({quote(tr.condition)} → {tr.target_name}) can "
                "fire and leave it: drop `final: true` or the transition (to end the run "
                "there, `final: success` or `final: failure`, which take no transitions)",
            )
