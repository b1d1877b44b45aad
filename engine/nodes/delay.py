"""delay: wait, then tick the child (BehaviorTree.CPP's Delay)."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..model.common import Expression
from .base import RUNNING, DecoratorSpec, TimedDecorator


class DelaySpec(DecoratorSpec):
    type: Literal["delay"] = Field(description="delay: RUNNING for `seconds`, then the child.")
    seconds: Expression = Field(description="How long to wait after entry, in seconds (> 0).")


class Delay(TimedDecorator):
    """Entered, it returns RUNNING without ticking its child for ⌈`seconds`/`dt`⌉ ticks; from the
    next tick on it ticks the child and returns what the child returns. No leaf runs while it
    waits, so the robot keeps its last command. When the child finishes, or the delay is halted,
    the wait starts afresh on its next tick."""

    type = "delay"
    btcpp_element = "Delay"
    btcpp_msec_port = "delay_msec"
    order = 60
    model = DelaySpec
    py_trees = "none (a `Sequence` of a timer and the child)"
    btcpp = "`Delay(delay_msec=...)`"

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


KINDS = [Delay()]
