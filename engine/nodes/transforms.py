"""The decorators that only transform their child's outcome: inverter, force_*."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from .base import FAILURE, RUNNING, SUCCESS, DecoratorSpec, NodeKind


class InverterSpec(DecoratorSpec):
    type: Literal["inverter"] = Field(description="inverter: swaps SUCCESS and FAILURE.")


class ForceSuccessSpec(DecoratorSpec):
    type: Literal["force_success"] = Field(description="force_success: FAILURE -> SUCCESS.")


class ForceFailureSpec(DecoratorSpec):
    type: Literal["force_failure"] = Field(description="force_failure: SUCCESS -> FAILURE.")


class _Transform(NodeKind):
    """Ticks the child every tick it is ticked and maps the child's outcome."""

    category = "decorator"
    mapping: ClassVar[dict[str, str]]
    test: ClassVar[str]  # generated: when to rewrite st
    rewrite: ClassVar[str]

    def emit(self, c, out, node):
        c.node(out, node.children[0])
        with out.block(f"if {self.test}:"):
            out(f"st = {self.rewrite}")

    def outcomes(self, node, kids, ctx):
        child = kids[0] if kids else frozenset({RUNNING})
        return {self.mapping.get(o, o) for o in child}

    def passes_failure(self, node, child):
        return self.mapping.get(FAILURE, FAILURE) == FAILURE

    def why_not(self, node, outcome, why):
        if not node.children:
            return None
        child = node.children[0]
        return f"its child {child.name} can only return {why.text(child)}"


class Inverter(_Transform):
    """SUCCESS ↔ FAILURE; RUNNING unchanged."""

    type = "inverter"
    btcpp_element = "Inverter"
    order = 30
    model = InverterSpec
    mapping: ClassVar[dict[str, str]] = {SUCCESS: FAILURE, FAILURE: SUCCESS}
    test = "st"
    rewrite = "3 - st"
    py_trees = "`Inverter`"
    btcpp = "`Inverter`"


class ForceSuccess(_Transform):
    """FAILURE → SUCCESS."""

    type = "force_success"
    btcpp_element = "ForceSuccess"
    order = 31
    model = ForceSuccessSpec
    mapping: ClassVar[dict[str, str]] = {FAILURE: SUCCESS}
    test = "st == 2"
    rewrite = "1"
    py_trees = "`FailureIsSuccess`"
    btcpp = "`ForceSuccess`"


class ForceFailure(_Transform):
    """SUCCESS → FAILURE."""

    type = "force_failure"
    btcpp_element = "ForceFailure"
    order = 32
    model = ForceFailureSpec
    mapping: ClassVar[dict[str, str]] = {SUCCESS: FAILURE}
    test = "st == 1"
    rewrite = "2"
    py_trees = "`SuccessIsFailure`"
    btcpp = "`ForceFailure`"


KINDS = [Inverter(), ForceSuccess(), ForceFailure()]
