"""Hierarchical state machines: the rules shared by validation, compilation, analysis and
pictures, in one place.

A machine's states are listed parents first (pre-order), so a flat machine keeps the
indices it always had. What is active is always one chain of states, from a top-level
state down to a leaf (a state without children); the leaf alone says which chain, so the
generated tick dispatches on it. Each level of the chain has its own timer ``t``.

Names are unique across the machine, so that a transition names any state by its name
alone; traces, summaries and graphs show paths (``Clean/Spiral``).

In a compound state's transitions four names are defined: ``done`` (a final child has
been entered), ``outcome`` (0 while not done, else that child's outcome) and the
constants ``success`` and ``failure`` it is compared with (``outcome == success``).
"""

from __future__ import annotations

from typing import Any

from . import ir

DONE, OUTCOME = "done", "outcome"
OUTCOMES = {"success": 1.0, "failure": 2.0}  # the values of `outcome`; 0: not done
# In a tree state's transitions: what its tree returned last, 0 (running) or an OUTCOMES
# value (engine.compile.state_tree).
TREE_STATUS = "tree_status"
NAMES = (DONE, OUTCOME, *OUTCOMES)  # defined in compound states' transitions
# What an expression elsewhere is told when it names `done` or `outcome`.
HINTS = {
    name: "exists only in the transitions of a compound state (one with `states:`), where "
    "it says whether a final child was entered"
    + ("" if name == DONE else " and which: outcome == success or outcome == failure")
    for name in (DONE, OUTCOME)
}


def timer_local(depth: int) -> str:
    """The local holding ``t`` for the states at ``depth`` (one at a time is active)."""
    return "T" if depth == 0 else f"T{depth}"


def done_local(state: ir.State) -> str:
    return f"d_{state.index}"


def outcome_local(state: ir.State) -> str:
    return f"o_{state.index}"


def history_local(state: ir.State) -> str:
    return f"h_{state.index}"


def raw_state_names(raw: Any, depth: int = 0) -> dict[str, tuple]:
    """Every state name written in the raw document, well-formed or not, with its
    ``states`` path: for did-you-mean, and to tell a malformed state from a missing one."""
    out: dict[str, tuple] = {}

    def walk(states: Any, path: tuple, level: int) -> None:
        if not isinstance(states, dict) or level > 32:
            return
        for name, spec in states.items():
            out.setdefault(str(name), (*path, name))
            if isinstance(spec, dict):
                walk(spec.get("states"), (*path, name, "states"), level + 1)

    walk(raw, ("states",), depth)
    return out


def leaves(fsm: ir.Fsm) -> list[ir.State]:
    """The states that can be the innermost active one, in index order."""
    return [s for s in fsm.states if not s.children]


def domain(fsm: ir.Fsm, source: ir.State, target: ir.State) -> int | None:
    """The deepest state that is a proper ancestor of both the transition's source and its
    target (None: the machine itself). Everything active below it is left, and the
    target's chain below it entered: a transition to the source itself, an ancestor or a
    descendant leaves and re-enters the source (external transitions, as in SCXML)."""
    above = {s.index for s in fsm.chain(source.index)[:-1]}
    for s in reversed(fsm.chain(target.index)[:-1]):
        if s.index in above:
            return s.index
    return None


def effective_drive(fsm: ir.Fsm, leaf: ir.State) -> ir.Drive | None:
    """The drive that runs while ``leaf`` is active: the innermost of its chain that has
    one (a child's drive replaces its parent's)."""
    for s in reversed(fsm.chain(leaf.index)):
        if s.drive is not None:
            return s.drive
    return None


def default_leaves(fsm: ir.Fsm, state: ir.State) -> list[ir.State]:
    """The leaves entering ``state`` can end in: its initial child's, recursively, or with
    history any child's."""
    if not state.children:
        return [state]
    kids = state.children if state.history else [state.initial]
    return [leaf for k in kids if k is not None for leaf in default_leaves(fsm, fsm.states[k])]
