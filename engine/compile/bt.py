"""Behavior-tree code generation: the whole tree unrolled into one flat tick.

Every node leaves its status in ``st`` (0 RUNNING, 1 SUCCESS, 2 FAILURE). A node that
finishes resets itself, so only nodes on the running path hold state; that makes
"entering a node resets it" free, and halting a subtree a handful of assignments.
Flat `if` chains (never one nesting level per child) keep wide trees compilable.
"""

from __future__ import annotations

import math

from .. import ir
from ..ir import behavior_exprs
from .base import (
    FAILURE,
    SUCCESS,
    CompiledBehavior,
    Writer,
    emit_drive,
    emit_hook,
    used_functions,
    variables_init,
)


class _TreeCompiler:
    def __init__(self, behavior: ir.Behavior, events: bool) -> None:
        self.behavior, self.events = behavior, events
        self.dt = repr(behavior.dt)
        self.labels: list[str] = []
        self.state_vars: list[str] = []

    def event(self, out: Writer, label: str) -> None:
        out("nev += 1")
        if self.events:
            out(f"EV.append({len(self.labels)})")
        self.labels.append(label)

    def var(self, name: str, initial: str) -> str:
        self.state_vars.append(f"{name} = {initial}")
        return name

    def node(self, out: Writer, node: ir.Node) -> None:
        getattr(self, f"_{node.base_type}")(out, node)

    def halt(self, out: Writer, node: ir.Node) -> None:
        """Reset a whole subtree: its next tick enters it afresh."""
        for n in node.walk():
            if n.type == "action":
                out(f"e{n.index} = False")
            elif n.base_type in ("sequence", "selector"):
                out(f"c{n.index} = -1" if n.reactive else f"c{n.index} = 0")
            elif n.type in ("repeat", "retry"):
                out(f"n{n.index} = 0")
            elif n.type == "timeout":
                out(f"d{n.index} = 0")

    # -- leaves ----------------------------------------------------------------------------
    def _action(self, out: Writer, node: ir.Node) -> None:
        i = node.index
        self.var(f"e{i}", "False")
        self.var(f"T{i}", "0.0")
        with out.block(f"if not e{i}:"):
            out(f"e{i} = True")
            out(f"T{i} = 0.0")
            out(f"entries[{i}] += 1")
            emit_hook(out, node.on_enter)
        out(f"active = {i}")
        checks = [(node.failure, FAILURE, "FAILURE"), (node.success, SUCCESS, "SUCCESS")]
        first = True
        for cond, status, word in checks:
            if cond is None:
                continue
            with out.block(f"{'if' if first else 'elif'} {cond.source}:"):
                out(f"st = {status}")
                out(f"e{i} = False")
                self.event(out, f"{node.name}: {word} ({cond.text})")
            first = False
        if first:
            self._running(out, node)
        else:
            with out.block("else:"):
                self._running(out, node)

    def _running(self, out: Writer, node: ir.Node) -> None:
        emit_drive(out, node.drive)
        out(f"T{node.index} += {self.dt}")
        out("st = 0")

    def _condition(self, out: Writer, node: ir.Node) -> None:
        i = node.index
        out(f"entries[{i}] += 1")
        out(f"active = {i}")
        assert node.when is not None
        out(f"st = 1 if {node.when.source} else 2")

    # -- composites ------------------------------------------------------------------------
    def _sequence(self, out: Writer, node: ir.Node) -> None:
        self._composite(out, node, SUCCESS)

    def _selector(self, out: Writer, node: ir.Node) -> None:
        self._composite(out, node, FAILURE)

    def _composite(self, out: Writer, node: ir.Node, go_on: int) -> None:
        if node.reactive:
            self._reactive(out, node, go_on)
        else:
            self._memory(out, node, go_on)

    def _memory(self, out: Writer, node: ir.Node, go_on: int) -> None:
        """Resume the running child; a child returning `go_on` hands over within the tick."""
        c = self.var(f"c{node.index}", "0")
        last = len(node.children) - 1
        for k, child in enumerate(node.children):
            with out.block(f"if {c} == {k}:"):
                self.node(out, child)
                if k < last:
                    with out.block(f"if st == {go_on}:"):
                        out(f"{c} = {k + 1}")
        # Finished (either way): forget the position so the next tick starts afresh.
        with out.block("if st:"):
            out(f"{c} = 0")

    def _reactive(self, out: Writer, node: ir.Node, go_on: int) -> None:
        """Start from the first child every tick; halt a running child we moved away from."""
        i = node.index
        c = self.var(f"c{i}", "-1")  # index of the child left RUNNING last tick
        q = f"q{i}"
        out(f"{q} = 0")
        for k, child in enumerate(node.children):
            if k == 0:
                self.node(out, child)
                continue
            with out.block(f"if st == {go_on}:"):
                out(f"{q} = {k}")
                self.node(out, child)
        for k, child in enumerate(node.children):
            if k == 0:
                continue
            with out.block(f"if {c} == {k} and {q} < {k}:"):
                self.halt(out, child)
        out(f"{c} = {q} if st == 0 else -1")

    # -- decorators ------------------------------------------------------------------------
    def _inverter(self, out: Writer, node: ir.Node) -> None:
        self.node(out, node.children[0])
        with out.block("if st:"):
            out("st = 3 - st")

    def _force_success(self, out: Writer, node: ir.Node) -> None:
        self.node(out, node.children[0])
        with out.block("if st == 2:"):
            out("st = 1")

    def _force_failure(self, out: Writer, node: ir.Node) -> None:
        self.node(out, node.children[0])
        with out.block("if st == 1:"):
            out("st = 2")

    def _repeat(self, out: Writer, node: ir.Node) -> None:
        self._counted(out, node, SUCCESS)

    def _retry(self, out: Writer, node: ir.Node) -> None:
        self._counted(out, node, FAILURE)

    def _counted(self, out: Writer, node: ir.Node, again: int) -> None:
        """repeat: on SUCCESS run the child again until n successes; retry: likewise on
        FAILURE. RUNNING between runs, so a child that finishes at once cannot spin."""
        n = self.var(f"n{node.index}", "0")
        self.node(out, node.children[0])
        with out.block(f"if st == {again}:"):
            if node.n < 0:
                out("st = 0")
            else:
                out(f"{n} += 1")
                with out.block(f"if {n} >= {node.n}:"):
                    out(f"{n} = 0")
                with out.block("else:"):
                    out("st = 0")
        with out.block(f"elif st == {3 - again}:"):
            out(f"{n} = 0")

    def _timeout(self, out: Writer, node: ir.Node) -> None:
        """The child may stay RUNNING for ``seconds``, counted in whole ticks (a float sum
        of dt would make 0.1 s last 7 ticks at dt = 1/60 instead of 6)."""
        d = self.var(f"d{node.index}", "0")
        ticks = max(1, math.ceil(node.seconds / self.behavior.dt - 1e-9))
        with out.block(f"if {d} >= {ticks}:"):
            self.halt(out, node.children[0])
            out(f"{d} = 0")
            out("st = 2")
            self.event(out, f"{node.name}: FAILURE (timeout {node.seconds:g} s)")
        with out.block("else:"):
            self.node(out, node.children[0])
            with out.block("if st:"):
                out(f"{d} = 0")
            with out.block("else:"):
                out(f"{d} += 1")


def compile_bt(behavior: ir.Behavior, *, events: bool = False) -> CompiledBehavior:
    assert behavior.tree is not None
    compiler = _TreeCompiler(behavior, events)
    tick = Writer()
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
        names=[n.path for n in nodes],
        is_leaf=[n.is_leaf for n in nodes],
        init=init.lines,
        tick=tick.lines,
        active_local="active",
        status_local="st",
        event_labels=compiler.labels,
        functions=functions,
        draws=draws,
        reads_time=behavior.reads_time,
        sensors_read=behavior.sensors_read,
        initial_active=-1,
        behavior=behavior,
    )
