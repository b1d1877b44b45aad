"""The two leaves: ``action`` (drives, may run for many ticks) and ``condition``.

Their expressions are compiled by validation (they are also written once under
``leaves:`` and referenced by name); everything else about them lives here.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..ir import assigns_text
from ..model.common import Drive, Expression, Hook, Name
from .base import (
    FAILURE,
    FAILURE_CODE,
    RUNNING,
    SUCCESS,
    SUCCESS_CODE,
    NodeKind,
    NodeSpec,
    instance_ports,
)


class ActionLeaf(NodeSpec):
    """Each tick: failure holds -> FAILURE; else success holds -> SUCCESS; else each_tick,
    drive, t += dt, RUNNING. on_enter runs when the leaf is entered (t = 0), before the
    checks; on_exit when it finishes; on_halt when a parent halts it while it runs."""

    type: Literal["action"] = Field(
        "action", description="action (the default): a leaf that drives."
    )
    name: Name | None = Field(None, description="The leaf's name (inline leaves need one).")
    description: str = Field("", description="Free text about the leaf.")
    on_enter: Hook = Field(
        default_factory=Hook,
        description="Runs when the leaf is entered (t = 0), before its checks: "
        "assignments, then an optional drive.",
    )
    each_tick: dict[Name, Expression] = Field(
        default_factory=dict,
        description="Assignments evaluated in order on every tick the leaf returns "
        "RUNNING, before its drive (which may read them).",
    )
    drive: Drive | None = Field(
        None,
        description="Command applied on every tick the leaf returns RUNNING; omitted: kept as is.",
    )
    failure: Expression | None = Field(None, description="Checked first; FAILURE when true.")
    success: Expression | None = Field(None, description="Checked second; SUCCESS when true.")
    on_exit: Hook = Field(
        default_factory=Hook,
        description="Runs on the tick the leaf finishes (SUCCESS or FAILURE): assignments, "
        "then an optional drive.",
    )
    on_halt: Hook = Field(
        default_factory=Hook,
        description="Runs when a parent halts the leaf while it is RUNNING (a reactive "
        "composite, timeout or parallel pre-empting it): assignments, then an optional drive.",
    )


class ConditionLeaf(NodeSpec):
    """SUCCESS when the condition holds, FAILURE otherwise; never RUNNING, no action."""

    type: Literal["condition"] = Field(description="condition: SUCCESS when `when` holds.")
    name: Name | None = Field(None, description="The leaf's name (inline leaves need one).")
    description: str = Field("", description="Free text about the leaf.")
    when: Expression


class InlineAction(ActionLeaf):
    """An action leaf written inside the tree: type and name are required."""

    type: Literal["action"] = Field(description="action: a leaf that drives.")  # type: ignore[assignment]
    name: Name = Field(description="The leaf's name.")


class InlineCondition(ConditionLeaf):
    """A condition leaf written inside the tree: the name is required."""

    name: Name = Field(description="The leaf's name.")


def _btcpp_leaf_ports(node) -> dict[str, str]:
    """A leaf's parameters as BehaviorTree.CPP ports, the expressions as written."""
    ports = {}
    if node.on_enter:
        ports["on_enter"] = node.on_enter.text
    if node.when is not None:
        ports["when"] = node.when.text
    if node.failure is not None:
        ports["failure"] = node.failure.text
    if node.success is not None:
        ports["success"] = node.success.text
    if node.each_tick:
        ports["each_tick"] = assigns_text(node.each_tick)
    if node.drive is not None:  # the speeds written (one left out is 0, not a port)
        ports.update((k, getattr(node.drive, k).text) for k in node.drive.written)
    for hook in ("on_exit", "on_halt"):  # as on_enter: a C++ leaf's onHalted runs on_halt
        if getattr(node, hook):
            ports[hook] = getattr(node, hook).text
    return {**ports, **instance_ports(node)}  # an included file's leaf: its with/remap


class Action(NodeKind):
    """A leaf with optional `on_enter`, `each_tick`, `drive`, `failure`, `success`, `on_exit`,
    `on_halt`. On the tick it is entered, first `t = 0` and `on_enter`: its assignments, then its
    `drive`, if any, which sets the command once. Each tick: `failure` holds → `on_exit`,
    FAILURE; else `success` holds → `on_exit`, SUCCESS; else `each_tick`, `drive`, `t += dt`,
    RUNNING. A leaf without `success` never succeeds; without `failure` it never fails. Halted
    while RUNNING, it runs `on_halt`; its next tick enters it afresh.

    The checks run before the drive, so a leaf that finishes on a tick does not drive on
    it; the command it set last (or its on_exit drive) stays.
    """

    type = "action"
    btcpp_element = "Action"
    category = "leaf"
    order = 90
    model = InlineAction
    definition = ActionLeaf
    py_trees = "a `Behaviour` subclass (`on_enter` is `initialise`, `on_halt` `terminate`)"
    btcpp = "`StatefulActionNode` (`on_enter` is `onStart`, `on_halt` `onHalted`)"

    def emit(self, c, out, node):
        entered = c.state(node, "in", "False")
        timer = node.timer
        c.where(out, node)
        out(f"active = {node.index}")  # before on_enter: a failing one names this leaf
        with out.block(f"if not {entered}:"):
            out(f"{entered} = True")
            out(f"{timer} = 0.0")
            out(f"entries[{node.index}] += 1")
            c.hook(out, node.on_enter)
        checks = [
            (node.failure, FAILURE_CODE, "FAILURE", "failure"),
            (node.success, SUCCESS_CODE, "SUCCESS", "success"),
        ]
        first = True
        for cond, status, word, key in checks:
            if cond is None:
                continue
            c.where(out, node, key)
            with out.block(f"{'if' if first else 'elif'} {cond.source}:"):
                out(f"st = {status}")
                out(f"{entered} = False")
                c.hook(out, node.on_exit)
                c.event(out, node, f"{word} ({cond.text})")
            first = False
        if first:
            self._running(c, out, node)
        else:
            with out.block("else:"):
                self._running(c, out, node)

    def _running(self, c, out, node):
        c.assigns(out, node.each_tick)
        c.drive(out, node.drive)
        out(f"{node.timer} += {c.dt!r}")
        out("st = 0")

    def halt(self, c, out, node):
        entered = c.state(node, "in", "False")
        if node.on_halt:
            with out.block(f"if {entered}:"):
                out(f"{entered} = False")
                c.hook(out, node.on_halt)
        else:
            out(f"{entered} = False")

    def outcomes(self, node, kids, ctx):
        from ..analysis import intervals

        fail, succ = ctx.dnf(node.failure), ctx.dnf(node.success)
        out = set()
        if node.failure is not None and not intervals.never_true(fail):
            out.add(FAILURE)
        # The failure condition is checked first: it may pre-empt success for good.
        if (
            node.success is not None
            and not intervals.never_true(succ)
            and intervals.pre_empted(succ, [fail], ctx.dt) is None
        ):
            out.add(SUCCESS)
        if not (intervals.true_at_entry(fail) or intervals.true_at_entry(succ)):
            out.add(RUNNING)
        return out

    def passes_failure(self, node, child):
        return False  # a leaf has no children

    def why_not(self, node, outcome, why):
        from ..analysis import intervals
        from ..analysis.base import quote

        if outcome == RUNNING:
            return "it finishes on the tick it is entered"
        cond = node.success if outcome == SUCCESS else node.failure
        if cond is None:
            return f"it has no {outcome.lower()} condition"
        if intervals.never_true(why.dnf(cond)):
            return f"{quote(cond)} is never true"
        if outcome == SUCCESS and node.failure is not None:
            return f"its failure condition {quote(node.failure)} always holds first"
        return None

    def title(self, node):
        return node.name

    def btcpp_ports(self, node):
        return _btcpp_leaf_ports(node)


class Condition(NodeKind):
    """SUCCESS when `when` holds, FAILURE otherwise; never RUNNING, no action, no time of its own
    (`t` is not available; use `time`)."""

    type = "condition"
    btcpp_element = "Condition"
    category = "leaf"
    order = 91
    model = InlineCondition
    definition = ConditionLeaf
    py_trees = "a `Behaviour` returning SUCCESS/FAILURE"
    btcpp = "`ConditionNode`"
    symbol = "◇"

    def emit(self, c, out, node):
        assert node.when is not None
        c.where(out, node, "when")
        out(f"entries[{node.index}] += 1")
        out(f"active = {node.index}")
        out(f"st = 1 if {node.when.source} else 2")

    def outcomes(self, node, kids, ctx):
        from ..analysis import intervals

        d = ctx.dnf(node.when)
        out = set()
        if not intervals.never_true(d):
            out.add(SUCCESS)
        if not intervals.always_true(d):
            out.add(FAILURE)
        return out

    def passes_failure(self, node, child):
        return False

    def why_not(self, node, outcome, why):
        from ..analysis.base import quote

        if node.when is None:
            return None
        return f"{quote(node.when)} is {'never' if outcome == SUCCESS else 'always'} true"

    def title(self, node):
        return f"◇ {node.name}"

    def btcpp_ports(self, node):
        return _btcpp_leaf_ports(node)


KINDS = [Action(), Condition()]
