"""repeat and retry: run the child again after a SUCCESS (repeat) or a FAILURE (retry)."""

from __future__ import annotations

from typing import ClassVar, Literal

from pydantic import Field

from ..model.common import Repeats
from .base import FAILURE, FAILURE_CODE, RUNNING, SUCCESS, SUCCESS_CODE, DecoratorSpec, NodeKind


class RepeatSpec(DecoratorSpec):
    type: Literal["repeat"] = Field(description="repeat: counts the child's successes.")
    n: Repeats = Field(description="How many times; -1 means forever.")


class RetrySpec(DecoratorSpec):
    type: Literal["retry"] = Field(description="retry: counts the child's failures.")
    n: Repeats = Field(description="How many times; -1 means forever.")


class _Counted(NodeKind):
    """On ``again`` run the child again until n of them; RUNNING between runs, so a child
    that finishes at once cannot spin within one tick."""

    category = "decorator"
    params = "`n`"
    again: ClassVar[str]

    @property
    def again_code(self) -> int:
        return SUCCESS_CODE if self.again == SUCCESS else FAILURE_CODE

    def build(self, b, spec, node, path):
        n = b.whole(spec.n, (*path, "n"))
        problem = None if n is None else b.whole_problem(n, "repeat.n")
        if n == 0 or problem:
            b.error((*path, "n"), problem or "must be at least 1 (or -1 for forever)")
        node.params["n"] = 1 if n is None or problem else n

    def emit(self, c, out, node):
        count = c.state(node, "count", "0")
        n = node.params["n"]
        c.node(out, node.children[0])
        with out.block(f"if st == {self.again_code}:"):
            if n < 0:
                out("st = 0")
            else:
                out(f"{count} += 1")
                with out.block(f"if {count} >= {n}:"):
                    out(f"{count} = 0")
                with out.block("else:"):
                    out("st = 0")
        with out.block(f"elif st == {3 - self.again_code}:"):
            out(f"{count} = 0")

    def halt(self, c, out, node):
        out(f"{c.state(node, 'count', '0')} = 0")

    def outcomes(self, node, kids, ctx):
        child = kids[0] if kids else frozenset({RUNNING})
        n = node.params["n"]
        out = set(child) - {self.again}
        if self.again in child:
            if n != 1:
                out.add(RUNNING)  # between runs, and forever when n = -1
            if n > 0:
                out.add(self.again)
        return out

    def passes_failure(self, node, child):
        return self.again == SUCCESS  # repeat fails with its child; retry tries again

    def why_never_finishes(self, node, why):
        if node.params["n"] < 0:
            return f"it is a {node.type} with n = -1 whose child never stops it"
        return why.no(node, SUCCESS)

    def findings(self, node, why, warn):
        child = node.children[0] if node.children else None
        if child is not None and not why.can(child, SUCCESS):
            done = "complete" if self.again == SUCCESS else "succeed"
            warn(
                "repeat-never-done",
                node.yaml_path,
                f"{node.type} {node.name} can never {done}: its child {child.name} can "
                f"never succeed ({why.no(child, SUCCESS)})",
            )

    def detail(self, node):
        return "forever" if node.params["n"] < 0 else f"×{node.params['n']}"


class Repeat(_Counted):
    """Ticks the child; each SUCCESS counts; returns RUNNING until `n` successes, then SUCCESS. The
    child is entered afresh for each run, on the next tick. FAILURE returns FAILURE at once (and
    clears the count). `n: -1` repeats forever. Halting clears the count."""

    type = "repeat"
    btcpp_element = "Repeat"
    order = 40
    model = RepeatSpec
    again = SUCCESS
    py_trees = "`Repeat(num_success=n)`"
    # (BehaviorTree.CPP's loop runs inside one tick while the child finishes at once.)
    btcpp = "`Repeat(num_cycles=n)` (it runs a child that finishes at once again in the same tick)"

    def btcpp_ports(self, node):
        return {"num_cycles": str(node.n)}  # -1: forever, as ours


class Retry(_Counted):
    """Ticks the child; each FAILURE counts; returns RUNNING until `n` failures, then FAILURE.
    SUCCESS returns SUCCESS at once (and clears the count). `n: -1` retries forever. Halting
    clears the count."""

    type = "retry"
    btcpp_element = "RetryUntilSuccessful"
    order = 41
    model = RetrySpec
    again = FAILURE
    py_trees = (
        "`Retry(num_failures=n)` for n ≥ 1 (py_trees' `Retry(-1)` fails at the first failure)"
    )
    btcpp = (
        "`RetryUntilSuccessful(num_attempts=n)` (it runs a child that fails at once again in "
        "the same tick)"
    )

    def btcpp_ports(self, node):
        return {"num_attempts": str(node.n)}


KINDS = [Repeat(), Retry()]
