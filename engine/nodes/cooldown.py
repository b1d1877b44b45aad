"""cooldown: a rate limit on its child (the pattern of Nav2's RateController)."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from ..model.common import Expression
from .base import FAILURE, SUCCESS, DecoratorSpec, TimedDecorator

# Simulated time is k * dt: a tick exactly `seconds` after the finish must count as
# "after", whatever the rounding of the two products.
_SLACK = 1e-9


class CooldownSpec(DecoratorSpec):
    type: Literal["cooldown"] = Field(
        description="cooldown: FAILURE for `seconds` after the child finished."
    )
    seconds: Expression = Field(description="How long the child rests, in seconds (> 0).")


class Cooldown(TimedDecorator):
    """Ticks its child and returns what it returns, until the child finishes (SUCCESS or FAILURE);
    then, on every tick less than `seconds` of simulated time after that one, it returns FAILURE
    without ticking the child. The first tick at least `seconds` later ticks the child again
    (entered afresh). The clock is the run's time, so it keeps counting while the cooldown is
    not ticked, and neither halting nor finishing resets it."""

    type = "cooldown"
    btcpp_element = "Cooldown"
    btcpp_custom = "Decorator"  # no BehaviorTree.CPP built-in: a custom decorator
    btcpp_port_docs: ClassVar[dict[str, str]] = {
        "msec": "after the child finishes, FAILURE for this long (ms)"
    }
    order = 61
    model = CooldownSpec
    py_trees = "none (a custom decorator over a clock)"
    btcpp = "none (Nav2's `RateController` is the nearest)"

    def build(self, b, spec, node, path):
        super().build(b, spec, node, path)
        b.uses_time()

    def reads_time(self, node):
        return True

    def emit(self, c, out, node):
        ready = c.state(node, "ready_at", "-1e308")
        with out.block(f"if time_ < {ready}:"):
            out("st = 2")
        with out.block("else:"):
            c.node(out, node.children[0])
            with out.block("if st:"):
                out(f"{ready} = time_ + {node.params['seconds'] - _SLACK!r}")

    def outcomes(self, node, kids, ctx):
        child = set(kids[0] if kids else ())
        return child | ({FAILURE} if child & {SUCCESS, FAILURE} else set())


KINDS = [Cooldown()]
