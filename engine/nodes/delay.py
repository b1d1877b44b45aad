"""delay: wait, then tick the child (BehaviorTree.CPP's Delay)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..model.common import Expression
from .base import RUNNING, DecoratorSpec, NodeKind, whole_ticks


class DelaySpec(DecoratorSpec):
    type: Literal["delay"] = Field(description="delay: RUNNING for `seconds`, then the child.")
    seconds: Expression = Field(description="How long to wait after entry, in seconds (> 0).")


class Delay(NodeKind):
    """Entered, it returns RUNNING without ticking its child for ⌈`seconds`/`dt`⌉ ticks; from the
    next tick on it ticks the child and returns what the child returns. No leaf runs while it
    waits, so the robot keeps its last command. When the child finishes, or the delay is halted,
    the wait starts afresh on its next tick."""

    type = "delay"
    btcpp_element = "Delay"
    category = "decorator"
    order = 60
    model = DelaySpec
    params = "`seconds`"
    py_trees = "none (a `Sequence` of a timer and the child)"
    btcpp = "`Delay(delay_msec=...)`"

    def build(self, b, spec, node, path):
        node.params["seconds"] = b.ranged(spec.seconds, (*path, "seconds"), "timeout.seconds", 1.0)
        node.params["ticks"] = whole_ticks(node.params["seconds"], b.dt)

    def emit(self, c, out, node):
        waited = c.state(node, "waited", "0")
        with out.block(f"if {waited} < {node.params['ticks']}:"):
            out(f"{waited} += 1")
            out("st = 0")
        with out.block("else:"):
            c.node(out, node.children[0])
            with out.block("if st:"):
                out(f"{waited} = 0")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'waited', '0')} = 0")

    def outcomes(self, node, kids, ctx):
        return set(kids[0] if kids else ()) | {RUNNING}

    def passes_failure(self, node, child):
        return True

    def detail(self, node):
        return f"{node.params['seconds']:g} s"

    def btcpp_ports(self, node):
        return {"delay_msec": str(round(node.seconds * 1000))}


KINDS = [Delay()]
