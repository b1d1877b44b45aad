"""Behavior-tree code generation: the whole tree unrolled into one flat tick.

Every node leaves its status in ``st`` (0 RUNNING, 1 SUCCESS, 2 FAILURE). A node that
finishes resets itself, so only nodes on the running path hold state; that makes
"entering a node resets it" free, and halting a subtree a handful of assignments.
Flat `if` chains (never one nesting level per child) keep wide trees compilable.

What each node kind generates is the kind's own (``engine.nodes``); this module walks
the tree, names the locals and offers the kinds the helpers of ``nodes.base.TreeCompiler``.
"""

from __future__ import annotations

import re

from .. import ir
from ..ir import behavior_exprs
from .base import (
    CompiledBehavior,
    Writer,
    emit_assigns,
    emit_drive,
    emit_hook,
    used_functions,
    variables_init,
)


def _ident(text: str) -> str:
    return re.sub(r"\W", "_", text)


class _TreeCompiler:
    def __init__(self, behavior: ir.Behavior, events: bool) -> None:
        self.behavior, self.events = behavior, events
        self.dt = behavior.dt
        self.labels: list[str] = []
        self.owners: list[str] = []  # beside each label: the path of the node it is of
        self.state_vars: list[str] = []
        self._names: dict[tuple[int, str], str] = {}
        self._taken: set[str] = set(behavior.locals)
        # Names a node adds after the tree's own (a machine leaf's states), whether each
        # is a leaf (the machine's own is_leaf: its compound and tree states, and its
        # trees' inner nodes, are not), and the nodes that added them.
        self.extras: list[str] = []
        self.extra_leaves: list[bool] = []
        self.extra_owners: set[int] = set()

    def _local(self, node: ir.Node, role: str) -> str:
        key = (node.index, role)
        if key not in self._names:
            base = f"{role}_{_ident(node.name)}"
            local, n = base, 1
            while local in self._taken:
                n += 1
                local = f"{base}_{n}"
            self._taken.add(local)
            self._names[key] = local
        return self._names[key]

    # -- nodes.base.TreeCompiler ----------------------------------------------------------
    def state(self, node: ir.Node, role: str, initial: str) -> str:
        """A local that keeps the node's state between ticks, set to ``initial`` at start."""
        fresh = (node.index, role) not in self._names
        local = self._local(node, role)
        if fresh:
            self.state_vars.append(f"{local} = {initial}")
        return local

    def scratch(self, node: ir.Node, role: str) -> str:
        """A local the node only uses within one tick."""
        return self._local(node, role)

    def event(self, out: Writer, node: ir.Node, what: str) -> None:
        """``node`` finished (``what``: its outcome and why): an event labelled
        ``NAME: WHAT``, the trace's event column, owned by the node's path."""
        out("nev += 1")
        if self.events:
            out(f"EV.append({len(self.labels)})")
        self.labels.append(f"{node.name}: {what}")
        self.owners.append(node.path)

    def extra_names(self, node: ir.Node, names: list[str], is_leaf: list[bool]) -> int:
        """Add names (a machine leaf's states) after the tree's own, ``is_leaf`` saying
        which can be active alone; returns the active code of the first."""
        assert len(names) == len(is_leaf)
        first = len(self.behavior.nodes()) + len(self.extras)
        self.extras.extend(names)
        self.extra_leaves.extend(is_leaf)
        self.extra_owners.add(node.index)
        return first

    def is_leaf(self) -> list[bool]:
        """Which of the names (the tree's nodes, then the extras) are leaves: a machine
        leaf is not one, its machine's leaves are (summaries, never-entered faults)."""
        own = [n.is_leaf and n.index not in self.extra_owners for n in self.behavior.nodes()]
        return own + self.extra_leaves

    def extra_labels(self, labels: list[str], owners: list[str]) -> int:
        """Add a block of event labels (a machine's transitions) and the paths of what
        each is of; returns the first code."""
        assert len(labels) == len(owners)
        first = len(self.labels)
        self.labels.extend(labels)
        self.owners.extend(owners)
        return first

    def node(self, out: Writer, node: ir.Node) -> None:
        if not node.is_leaf:
            out.where(node.yaml_path)
        node.kind.emit(self, out, node)

    def halt(self, out: Writer, node: ir.Node) -> None:
        """Halt a whole subtree: every node resets itself (leaves run their on_halt)."""
        for n in node.walk():
            n.kind.halt(self, out, n)

    def hook(self, out: Writer, hook: ir.Hook) -> None:
        emit_hook(out, hook)

    def assigns(self, out: Writer, assigns: list[ir.Assign]) -> None:
        emit_assigns(out, assigns)

    def drive(self, out: Writer, drive: ir.Drive | None) -> None:
        emit_drive(out, drive)

    def where(self, out: Writer, node: ir.Node, what: str = "") -> None:
        """A comment giving the YAML line the code below comes from: the node, or one of
        its keys (for a leaf, in its definition)."""
        base = node.definition_path or node.yaml_path
        out.where((*base, what) if what else base)


def compile_bt(behavior: ir.Behavior, *, events: bool = False) -> CompiledBehavior:
    assert behavior.tree is not None
    compiler = _TreeCompiler(behavior, events)
    tick = Writer(behavior.source)
    compiler.node(tick, behavior.tree)
    init = variables_init(behavior)
    for line in compiler.state_vars:
        init(line)
    init("active = -1")
    init("st = 0")
    functions, draws = used_functions(behavior_exprs(behavior))
    nodes = behavior.nodes()
    return CompiledBehavior(
        kind="bt",
        name=behavior.name,
        names=[n.path for n in nodes] + compiler.extras,
        is_leaf=compiler.is_leaf(),
        init=init.lines,
        tick=tick.lines,
        active_local="active",
        status_local="st",
        event_labels=compiler.labels,
        event_owners=compiler.owners,
        functions=functions,
        draws=draws,
        reads_time=behavior.reads_time,
        sensors_read=behavior.sensors_read,
        initial_active=-1,
        behavior=behavior,
    )
