"""The trees FSM states run (a state's `tree:`), compiled into the machine's own tick.

Each tree is compiled by the tree code generator, unchanged, and its lines are spliced
into the machine's: the tree's node-state locals get a prefix of their own state's (its
leaves' timers and variables were renamed apart at validation, ``engine.compose``), and
its nodes' active codes, entry counters and event codes move past the machine's. So a
machine with trees is still one flat tick.

Per tick, a tree state runs its tree after its transitions are checked: on the tick the
state is entered (after its entry) and on every tick it stays; ``tree_status`` holds
what the tree returned (0 running, then success 1 or failure 2), for the transitions of
the next tick. Leaving the state halts its tree (its running leaves' on_halt), before
the state's own on_exit.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from .. import ir
from .base import Writer

_NAME = re.compile(r"(?<![\w.])([A-Za-z_]\w*)")
_ACTIVE = re.compile(r"\bactive = (\d+)")
_ENTRIES = re.compile(r"\bentries\[(\d+)\]")
_EVENT = re.compile(r"\bEV\.append\((\d+)\)")


@dataclass
class StateTree:
    state: ir.State
    init: list[str]  # its node-state locals at their start values
    tick: list[str]
    halt: list[str]


@dataclass
class StateTrees:
    """Every tree of a machine, ready to splice; ``names``/``is_leaf``/``labels`` come
    after the machine's own."""

    by_state: dict[int, StateTree] = field(default_factory=dict)
    names: list[str] = field(default_factory=list)
    is_leaf: list[bool] = field(default_factory=list)
    labels: list[str] = field(default_factory=list)
    owners: list[str] = field(default_factory=list)  # beside each label, its node's path

    def tick(self, out: Writer, state: ir.State) -> None:
        tree = self.by_state.get(state.index)
        if tree is None:
            return
        for line in tree.tick:
            out(line)
        out(f"{state.tree_status} = 1.0 * st")

    def halt(self, out: Writer, state: ir.State) -> None:
        tree = self.by_state.get(state.index)
        for line in tree.halt if tree is not None else ():
            out(line)

    def enter(self, out: Writer, state: ir.State) -> None:
        if state.index in self.by_state:
            out(f"{state.tree_status} = 0.0")


def prepare(fsm: ir.Fsm, events: bool, first_name: int, first_label: int) -> StateTrees:
    from .bt import _TreeCompiler

    trees = StateTrees()
    for state in fsm.states:
        behavior = state.tree
        if behavior is None or behavior.tree is None:
            continue
        compiler = _TreeCompiler(behavior, events)
        tick, halt = Writer(behavior.source), Writer()
        compiler.node(tick, behavior.tree)
        compiler.halt(halt, behavior.tree)
        own = {local: f"q{state.index}_{local}" for local in compiler._names.values()}
        name_at = first_name + len(trees.names)
        label_at = first_label + len(trees.labels)

        def rewrite(line: str, own=own, name_at=name_at, label_at=label_at) -> str:
            if line.lstrip().startswith("#"):
                return line
            line = _ACTIVE.sub(lambda m: f"active = {name_at + int(m[1])}", line)
            line = _ENTRIES.sub(lambda m: f"entries[{name_at + int(m[1])}]", line)
            line = _EVENT.sub(lambda m: f"EV.append({label_at + int(m[1])})", line)
            return _NAME.sub(lambda m: own.get(m[1], m[1]), line)

        nodes = behavior.nodes()
        trees.names += [f"{state.display}/{n.path}" for n in nodes] + [
            f"{state.display}/{extra}" for extra in compiler.extras
        ]
        trees.is_leaf += compiler.is_leaf()
        trees.labels += compiler.labels
        trees.owners += [f"{state.display}/{owner}" for owner in compiler.owners]
        trees.by_state[state.index] = StateTree(
            state,
            [rewrite(line) for line in compiler.state_vars],
            [rewrite(line) for line in tick.lines],
            [rewrite(line) for line in halt.lines],
        )
    return trees
