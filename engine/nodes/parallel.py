"""parallel: every child ticked every tick, left to right, with memory."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ..model.common import Count, Spec
from .base import FAILURE, RUNNING, SUCCESS, CompositeSpec, NodeKind


class SuccessCount(Spec):
    successes: Count = Field(description="Succeed at this many child successes.")


class ParallelSpec(CompositeSpec):
    type: Literal["parallel"] = Field(description="parallel: ticks every child every tick.")
    policy: Literal["all", "one"] | SuccessCount = Field(
        "all",
        description="all (the default): SUCCESS when every child has succeeded; one: "
        "when any has; {successes: N}: at N successes.",
    )
    failures: Count = Field(
        1,
        description="FAILURE at this many child failures (default 1: the first).",
    )


def _threshold(b, value, path, n: int) -> int:
    """A count of children from 1 to ``n`` (a constant expression, per instance); 1 when
    it is wrong, after saying why."""
    count = b.whole(value, path)
    if count is None:
        return 1
    if count < 1:
        b.error(path, f"must be at least 1, got {count}")
        return 1
    if count > n:
        b.error(path, f"must be at most the number of children ({n}), got {count}")
        return n
    return count


def _drives(node) -> bool:
    """Does anything in the subtree set the velocity command?"""
    for n in node.walk():
        if n.drive is not None or any(h.drive is not None for h in n.hooks()):
            return True
    return False


class Parallel(NodeKind):
    """Ticks every child that has not finished, every tick, in order from left to right, then
    decides: FAILURE once `failures` children have failed (default 1) or too few are left to
    reach the success threshold; else SUCCESS once `policy` is met (`all`: every child
    succeeded, the default; `one`: any child; `{successes: N}`: N children); else RUNNING. With
    memory: a child that finished is not ticked again until the parallel finishes. Finishing, or
    being halted, it halts the children still RUNNING and forgets which had finished. Only one
    child may drive (the robot has one command); the others check conditions or set variables."""

    type = "parallel"
    btcpp_element = "Parallel"
    category = "composite"
    order = 20
    model = ParallelSpec
    params = "`policy`, `failures`"
    symbol = "⇶"
    py_trees = "`Parallel(SuccessOnAll(synchronise=True))`, `Parallel(SuccessOnOne())`"
    btcpp = "`Parallel(success_count, failure_count)` (it decides after each child)"

    def build(self, b, spec, node, path):
        n = len(spec.children)
        policy = spec.policy
        if policy == "all":
            successes = n
        elif policy == "one":
            successes = 1
        else:
            successes = _threshold(b, policy.successes, (*path, "policy", "successes"), n)
        failures = _threshold(b, spec.failures, (*path, "failures"), n)
        label = policy if isinstance(policy, str) else f"{successes} of {n}"
        node.params.update(successes=successes, failures=failures, policy=label)

    def check(self, b, node, path):
        """One velocity command per tick: a second child that drives is an error."""
        driver = None
        for k, child in enumerate(node.children):
            if not _drives(child):
                continue
            if driver is None:
                driver = child
                continue
            b.error(
                (*path, "children", k),
                f"{child.name} drives, and so does {driver.name} before it: the children of "
                "a parallel share the robot's one velocity command, so only one may drive",
            )

    def _decide(self, node) -> tuple[int, int]:
        n = len(node.children)
        successes, failures = node.params["successes"], node.params["failures"]
        # Fewer than `successes` children left that could still succeed: FAILURE.
        return min(failures, n - successes + 1), successes

    def emit(self, c, out, node):
        done = [c.state(node, f"done{k}", "0") for k in range(len(node.children))]
        ok, ko = c.scratch(node, "ok"), c.scratch(node, "ko")
        out(f"{ok} = 0")
        out(f"{ko} = 0")
        for child, flag in zip(node.children, done, strict=True):
            with out.block(f"if {flag} == 0:"):
                c.node(out, child)
                out(f"{flag} = st")
            with out.block(f"if {flag} == 1:"):
                out(f"{ok} += 1")
            with out.block(f"elif {flag} == 2:"):
                out(f"{ko} += 1")
        fail_at, succeed_at = self._decide(node)
        with out.block(f"if {ko} >= {fail_at}:"):
            out("st = 2")
        with out.block(f"elif {ok} >= {succeed_at}:"):
            out("st = 1")
        with out.block("else:"):
            out("st = 0")
        with out.block("if st:"):
            self._finish(c, out, node, done)

    def _finish(self, c, out, node, done) -> None:
        for child, flag in zip(node.children, done, strict=True):
            with out.block(f"if {flag} == 0:"):
                c.halt(out, child)
            out(f"{flag} = 0")

    def halt(self, c, out, node):
        # The caller halts the whole subtree; only the memory of finished children is ours.
        for k in range(len(node.children)):
            out(f"{c.state(node, f'done{k}', '0')} = 0")

    def outcomes(self, node, kids, ctx):
        fail_at, succeed_at = self._decide(node)
        out = set()
        if sum(SUCCESS in k for k in kids) >= succeed_at:
            out.add(SUCCESS)
        if sum(FAILURE in k for k in kids) >= fail_at:
            out.add(FAILURE)
        if any(RUNNING in k for k in kids):
            out.add(RUNNING)
        return out

    def passes_failure(self, node, child):
        return self._decide(node)[0] <= 1

    def why_not(self, node, outcome, why):
        fail_at, succeed_at = self._decide(node)
        if outcome == SUCCESS:
            return f"fewer than {succeed_at} of its children can succeed"
        if outcome == FAILURE:
            return f"fewer than {fail_at} of its children can fail"
        return "none of its children can run"

    def title(self, node):
        extra = f", fail at {node.params['failures']}" if node.params["failures"] > 1 else ""
        return f"{self.symbol} {node.name} ({node.params['policy']}{extra})"

    def btcpp_ports(self, node):
        return {
            "success_count": str(node.params["successes"]),
            "failure_count": str(node.params["failures"]),
        }


KINDS = [Parallel()]
