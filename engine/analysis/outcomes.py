"""Outcome inference for behavior trees: which of SUCCESS, FAILURE, RUNNING each node can
ever return, and which nodes can ever be ticked.

Leaves are judged by their conditions (interval analysis over ``t``); inner nodes by their
kind's outcome rule in the node catalogue (``engine.nodes``). The inference
over-approximates: an outcome it rules out is truly impossible, one it allows may still
never happen in a given world.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from .. import ir
from ..expressions import Expr
from ..nodes.base import FAILURE, ORDER, RUNNING, SUCCESS, Outcomes
from . import intervals

__all__ = ["FAILURE", "ORDER", "RUNNING", "SUCCESS", "Inference", "Outcomes", "infer"]


@dataclass
class Inference:
    outcomes: dict[int, Outcomes] = field(default_factory=dict)  # by node index
    reachable: set[int] = field(default_factory=set)  # nodes that can ever be ticked

    def can(self, node: ir.Node, outcome: str) -> bool:
        return outcome in self.outcomes[node.index]

    def text(self, node: ir.Node) -> str:
        found = [o for o in ORDER if o in self.outcomes[node.index]]
        return ", ".join(found) if found else "nothing"

    def kids(self, node: ir.Node) -> list[Outcomes]:
        return [self.outcomes[c.index] for c in node.children]


@dataclass
class _Context:
    dt: float
    dnf: Callable[[Expr | None], intervals.Dnf]


def infer(tree: ir.Node, dt: float, dnf: Callable[[Expr | None], intervals.Dnf]) -> Inference:
    result = Inference()
    ctx = _Context(dt, dnf)

    def visit(node: ir.Node) -> None:
        for child in node.children:
            visit(child)
        result.outcomes[node.index] = frozenset(node.kind.outcomes(node, result.kids(node), ctx))

    visit(tree)
    _mark_reachable(tree, result)
    return result


def _mark_reachable(node: ir.Node, result: Inference) -> None:
    result.reachable.add(node.index)
    for child in node.kind.ticked_children(node, result.kids(node)):
        _mark_reachable(child, result)
