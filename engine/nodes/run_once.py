"""run_once: the child runs to completion once; its outcome is then kept forever."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .base import DecoratorSpec, NodeKind


class RunOnceSpec(DecoratorSpec):
    type: Literal["run_once"] = Field(
        description="run_once: ticks the child until it finishes, then returns that outcome."
    )


class RunOnce(NodeKind):
    """Ticks its child until the child finishes, returning RUNNING meanwhile; from then on it
    returns the child's final outcome on every tick without ticking it again, for the rest of
    the run. Halting it while the child runs halts the child (whose next tick starts afresh);
    halting or finishing never clears the kept outcome."""

    type = "run_once"
    btcpp_element = "RunOnce"
    category = "decorator"
    order = 62
    model = RunOnceSpec
    py_trees = "`OneShot(policy=OneShotPolicy.ON_COMPLETION)`"
    btcpp = "`RunOnce(then_skip=false)`"

    def emit(self, c, out, node):
        kept = c.state(node, "kept", "0")
        with out.block(f"if {kept}:"):
            out(f"st = {kept}")
        with out.block("else:"):
            c.node(out, node.children[0])
            out(f"{kept} = st")

    def outcomes(self, node, kids, ctx):
        return set(kids[0] if kids else ())

    def passes_failure(self, node, child):
        return True

    def btcpp_ports(self, node):
        return {"then_skip": "false"}


KINDS = [RunOnce()]
