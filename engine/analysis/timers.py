"""A timer compared for equality: `t == GO_BACK_TIME`. The state's or leaf's timer ``t``
counts 0, dt, 2dt, ... as a running sum in floating point (``t += dt`` each tick), the run's
``time`` as k × dt; a constant neither lands on exactly is (almost) never equal to it, so
`==` never holds and `!=` always does. Only a comparison of the bare name with a constant
is judged, and only when no tick can be shown to land on it: `t == 1` at dt = 0.5 is fine.
"""

from __future__ import annotations

import ast
import functools
import math
from collections.abc import Iterator

from .. import ir
from ..expressions import Expr
from ..library import SIM_TIME, TIMER
from ..loader import PathKey
from .base import Findings, check_parts, quote

MAX_STEPS = 100_000  # a constant further away than this many ticks is not judged

_WHO = {TIMER: "the timer t", SIM_TIME: "time"}
_HOW = {TIMER: "as a running sum in floating point", SIM_TIME: "each computed as k × dt"}


def check_timers(behavior: ir.Behavior, out: Findings) -> None:
    """The behavior's timer equalities and its parts' (``base.parts``), at the run's dt:
    this behavior's."""
    check_parts(behavior, out, lambda part, found: _check(part, behavior.dt, found))


def _check(behavior: ir.Behavior, dt: float, out: Findings) -> None:
    for where, cond in _conditions(behavior):
        for name, op, value, negated in _equalities(cond.tree, False):
            if _reached(name, value, dt):
                continue
            never = (op == "==") != negated  # under a `not`, `!=` is the `==` meant
            out.warn(
                "timer-equality",
                where,
                f"{quote(cond)}: {_WHO[name]} never equals {value:g} exactly (it takes "
                f"the values 0, dt, 2dt, … with dt = {dt:g}, {_HOW[name]}), so `{op}` "
                f"{_holds(op, negated)}; compare with "
                f"{'`>=` or `>`' if never else '`<` or `<=`'}",
            )


def _holds(op: str, negated: bool) -> str:
    """What the comparison does, and the `not` around it (if any)."""
    holds = "always" if op == "!=" else "never"
    flipped = "never" if op == "!=" else "always"
    return f"{holds} holds" + (f", and its `not` {flipped} does" if negated else "")


def _conditions(behavior: ir.Behavior) -> Iterator[tuple[PathKey, Expr]]:
    """Transitions' conditions, and leaves' failure, success and when (once per leaf
    definition)."""
    if behavior.fsm is not None:
        for state in behavior.fsm.states:
            yield from (((*tr.path, "when"), tr.condition) for tr in state.transitions)
    seen = set()
    for node in behavior.leaves():
        for key in ("failure", "success", "when"):
            cond, where = getattr(node, key), (*node.definition_path, key)
            if cond is not None and where not in seen:
                seen.add(where)
                yield where, cond


def _equalities(tree: ast.AST, negated: bool) -> Iterator[tuple[str, str, float, bool]]:
    """(timer name, `==` or `!=`, constant, under an odd number of `not`) for each such
    comparison in the condition."""
    if isinstance(tree, ast.UnaryOp) and isinstance(tree.op, ast.Not):
        yield from _equalities(tree.operand, not negated)
        return
    if isinstance(tree, ast.Compare):
        left = tree.left
        for op, right in zip(tree.ops, tree.comparators, strict=True):
            if isinstance(op, ast.Eq | ast.NotEq):
                found = _timer_and_constant(left, right) or _timer_and_constant(right, left)
                if found is not None:
                    text = "==" if isinstance(op, ast.Eq) else "!="
                    yield found[0], text, found[1], negated
            left = right
    for child in ast.iter_child_nodes(tree):
        yield from _equalities(child, negated)


def _timer_and_constant(name: ast.expr, value: ast.expr) -> tuple[str, float] | None:
    if not (isinstance(name, ast.Name) and name.id in _WHO):
        return None
    if not isinstance(value, ast.Constant) or isinstance(value.value, bool | str):
        return None
    number = float(value.value)
    # A negative one is never-true's (the timer's); one not finite is no time at all.
    return (name.id, number) if math.isfinite(number) and number >= 0 else None


@functools.lru_cache(maxsize=256)
def _reached(name: str, value: float, dt: float) -> bool:
    """Whether some check sees the timer exactly at ``value`` (True when not judged)."""
    steps = value / dt
    if steps > MAX_STEPS:
        return True
    if name == SIM_TIME:
        k = round(steps)
        return any(j * dt == value for j in (k - 1, k, k + 1) if j >= 0)
    t = 0.0
    while t < value:  # the generated code's own sum
        t += dt
    return t == value
