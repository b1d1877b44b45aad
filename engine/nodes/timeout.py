"""timeout: FAILURE once the child has run too long."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..model.common import Expression
from .base import FAILURE, RUNNING, DecoratorSpec, TimedDecorator


class TimeoutSpec(DecoratorSpec):
    type: Literal["timeout"] = Field(description="timeout: FAILURE after `seconds` running.")
    seconds: Expression = Field(description="How long the child may run, in seconds (> 0).")


class Timeout(TimedDecorator):
    """Ticks the child while it has been running for fewer than ⌈`seconds`/`dt`⌉ ticks (whole
    ticks: 0.1 s at dt = 1/60 is 6 ticks); on the next tick it halts the child and returns
    FAILURE without ticking it. The count starts afresh whenever the child finishes or the
    timeout is halted."""

    type = "timeout"
    btcpp_element = "Timeout"
    order = 50
    model = TimeoutSpec
    # Not tick for tick (checked against py_trees 2.6 on a simulated clock): py_trees
    # ticks the child first, then fails once more than `duration` has passed.
    py_trees = (
        "`Timeout(duration=...)`, which differs by ticks: it ticks the child first and then "
        "fails once more than `duration` has passed (`seconds: 3` at dt = 1: roombactl ticks "
        "the child on 3 ticks and fails on the 4th without ticking it; "
        "`Timeout(duration=3)` ticks it on 5 ticks and fails on the 5th, after ticking it)"
    )
    btcpp = "`Timeout(msec=...)`"

    def emit(self, c, out, node):
        ran = c.state(node, "ran", "0")
        with out.block(f"if {ran} >= {node.params['ticks']}:"):
            c.halt(out, node.children[0])
            out(f"{ran} = 0")
            out("st = 2")
            c.event(out, node, f"FAILURE (timeout {node.params['seconds']:g} s)")
        with out.block("else:"):
            c.node(out, node.children[0])
            with out.block("if st:"):
                out(f"{ran} = 0")
            with out.block("else:"):
                out(f"{ran} += 1")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'ran', '0')} = 0")

    def outcomes(self, node, kids, ctx):
        child = kids[0] if kids else frozenset({RUNNING})
        return set(child) | ({FAILURE} if RUNNING in child else set())


KINDS = [Timeout()]
