"""Outcome inference for behavior trees: which of SUCCESS, FAILURE, RUNNING each node can
ever return, and which nodes can ever be ticked.

Leaves are judged by their conditions (interval analysis over ``t``); inner nodes by the
rules of the node catalogue. The inference over-approximates: an outcome it rules out is
truly impossible, one it allows may still never happen in a given world.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .. import ir
from ..expressions import Expr
from . import intervals

SUCCESS, FAILURE, RUNNING = "SUCCESS", "FAILURE", "RUNNING"
ORDER = (SUCCESS, FAILURE, RUNNING)

Outcomes = frozenset[str]


@dataclass
class Inference:
    outcomes: dict[int, Outcomes] = field(default_factory=dict)  # by node index
    reachable: set[int] = field(default_factory=set)  # nodes that can ever be ticked

    def can(self, node: ir.Node, outcome: str) -> bool:
        return outcome in self.outcomes[node.index]

    def text(self, node: ir.Node) -> str:
        found = [o for o in ORDER if o in self.outcomes[node.index]]
        return ", ".join(found) if found else "nothing"


def infer(tree: ir.Node, dt: float, dnf: Callable[[Expr | None], intervals.Dnf]) -> Inference:
    result = Inference()
    _Infer(result, dt, dnf).visit(tree)
    _mark_reachable(tree, result)
    return result


class _Infer:
    def __init__(self, result: Inference, dt: float, dnf) -> None:
        self.result, self.dt, self.dnf = result, dt, dnf

    def visit(self, node: ir.Node) -> Outcomes:
        for child in node.children:
            self.visit(child)
        kids = [self.result.outcomes[c.index] for c in node.children]
        found = frozenset(self._rule(node, kids))
        self.result.outcomes[node.index] = found
        return found

    def _rule(self, node: ir.Node, kids: list[Outcomes]) -> set[str]:
        kind = node.base_type
        if kind == "action":
            return self._action(node)
        if kind == "condition":
            d = self.dnf(node.when)
            out = set()
            if not intervals.never_true(d):
                out.add(SUCCESS)
            if not intervals.always_true(d):
                out.add(FAILURE)
            return out
        if kind in ("sequence", "selector"):
            go_on = SUCCESS if kind == "sequence" else FAILURE
            stop = FAILURE if kind == "sequence" else SUCCESS
            out = set()
            for k in kids:  # child k+1 runs only after child k returned go_on
                out |= k & {stop, RUNNING}
                if go_on not in k:
                    return out
            return out | {go_on}
        child = kids[0] if kids else frozenset({RUNNING})
        if kind == "inverter":
            swap = {SUCCESS: FAILURE, FAILURE: SUCCESS, RUNNING: RUNNING}
            return {swap[o] for o in child}
        if kind == "force_success":
            return {SUCCESS if o == FAILURE else o for o in child}
        if kind == "force_failure":
            return {FAILURE if o == SUCCESS else o for o in child}
        if kind in ("repeat", "retry"):
            again = SUCCESS if kind == "repeat" else FAILURE
            out = set(child) - {again}
            if again in child:
                if node.n != 1:
                    out.add(RUNNING)  # between runs, and forever when n = -1
                if node.n > 0:
                    out.add(again)
            return out
        if kind == "timeout":
            return set(child) | ({FAILURE} if RUNNING in child else set())
        return {SUCCESS, FAILURE, RUNNING}  # unknown node type: assume anything

    def _action(self, node: ir.Node) -> set[str]:
        fail, succ = self.dnf(node.failure), self.dnf(node.success)
        out = set()
        if node.failure is not None and not intervals.never_true(fail):
            out.add(FAILURE)
        # The failure condition is checked first: it may pre-empt success for good.
        if (
            node.success is not None
            and not intervals.never_true(succ)
            and intervals.pre_empted(succ, [fail], self.dt) is None
        ):
            out.add(SUCCESS)
        if not (intervals.true_at_entry(fail) or intervals.true_at_entry(succ)):
            out.add(RUNNING)
        return out


def _mark_reachable(node: ir.Node, result: Inference) -> None:
    result.reachable.add(node.index)
    if node.base_type in ("sequence", "selector"):
        go_on = SUCCESS if node.base_type == "sequence" else FAILURE
        for child in node.children:
            _mark_reachable(child, result)
            if go_on not in result.outcomes[child.index]:
                break
        return
    for child in node.children:
        _mark_reachable(child, result)


def blocking_child(node: ir.Node, result: Inference) -> tuple[ir.Node, list[ir.Node]] | None:
    """For a composite: the child that stops the rest from ever running, and the rest."""
    if node.base_type not in ("sequence", "selector"):
        return None
    go_on = SUCCESS if node.base_type == "sequence" else FAILURE
    for k, child in enumerate(node.children[:-1]):
        if go_on not in result.outcomes[child.index]:
            return child, node.children[k + 1 :]
    return None
