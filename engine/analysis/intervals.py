"""A small interval analysis of conditions over the timer ``t`` and constant comparisons.

A condition (its constant-folded AST) becomes a disjunction of conjuncts. Each conjunct
holds one interval of ``t`` (the current state's or leaf's timer, never negative)
and a set of opaque literals: boolean sensors, comparisons that are not linear in ``t``,
anything else, each with a polarity. That is enough to decide, soundly but not
completely, three things the checks need:

- a condition can never be true (every conjunct is contradictory);
- a condition implies another (each conjunct lies inside a conjunct of the other);
- a pure-timer condition is certain to fire once the timer reaches its lower end, which
  pre-empts every later transition that could only fire after that.

The timer a condition sees takes the values 0, dt, 2dt, ... (summed in floating point):
exactly 0 at the first check after entry (an FSM state's timer does not advance on its
entry tick; a leaf checks on its entry tick), then one step more per tick.

Anything the analysis cannot model is an opaque literal, so it only ever stays silent.

A bound is exact when the condition compares the bare ``t`` with a constant: the run
compares the same two floats. Arithmetic on ``t`` (`10 * t >= 9`) rounds at run time,
so its bound is only known to within ``ROUNDING``: after nine steps of 0.1, t is
0.8999999999999999 and 10 * t is 9.0. Implications and deadlines compare such a bound only
when the uncertainty cannot change the answer; never-true still reasons over the reals.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass

from ..library import TIMER

MAX_CONJUNCTS = 64  # beyond this the condition is "unknown": no finding is drawn from it
# How far (relative, at least this much absolute) a bound from arithmetic on t may be from
# the one the run's rounding gives: many ulps, far less than any time step.
ROUNDING = 1e-9

_CMP_TEXT = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}
_NEGATED = {"<": ">=", "<=": ">", ">": "<=", ">=": "<", "==": "!=", "!=": "=="}
_FLIPPED = {"<": ">", "<=": ">=", ">": "<", ">=": "<=", "==": "==", "!=": "!="}


@dataclass(frozen=True)
class Interval:
    """A set of reals between ``lo`` and ``hi``; each end open or closed, and known exactly
    or (from arithmetic on t) only to within ``lo_err`` / ``hi_err`` either way."""

    lo: float = 0.0
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = True
    lo_err: float = 0.0
    hi_err: float = 0.0

    @property
    def empty(self) -> bool:
        if self.lo > self.hi:
            return True
        return self.lo == self.hi and (self.lo_open or self.hi_open or math.isinf(self.lo))

    def intersect(self, other: Interval) -> Interval:
        if self.lo > other.lo or (self.lo == other.lo and self.lo_open):
            lo, lo_open = self.lo, self.lo_open
        else:
            lo, lo_open = other.lo, other.lo_open
        if self.hi < other.hi or (self.hi == other.hi and self.hi_open):
            hi, hi_open = self.hi, self.hi_open
        else:
            hi, hi_open = other.hi, other.hi_open
        # The run's lower end is the larger of the two's, wherever each lies within its
        # rounding; its upper end the smaller.
        lo_err = _spread(
            lo,
            max(self.lo - self.lo_err, other.lo - other.lo_err),
            max(self.lo + self.lo_err, other.lo + other.lo_err),
        )
        hi_err = _spread(
            hi,
            min(self.hi - self.hi_err, other.hi - other.hi_err),
            min(self.hi + self.hi_err, other.hi + other.hi_err),
        )
        return Interval(lo, hi, lo_open, hi_open, lo_err, hi_err)

    def within(self, other: Interval) -> bool:
        """True when every point of self is in other (an empty self is within anything),
        however the rounding of either's inexact ends falls."""
        if self.empty:
            return True
        lo_ok = _below(other.lo, other.lo_open, other.lo_err, self.lo, self.lo_open, self.lo_err)
        hi_ok = _below(-other.hi, other.hi_open, other.hi_err, -self.hi, self.hi_open, self.hi_err)
        return lo_ok and hi_ok

    def contains(self, value: float) -> bool:
        return Interval(value, value, False, False).within(self)

    def text(self) -> str:
        lo = "(" if self.lo_open else "["
        hi = ")" if self.hi_open or math.isinf(self.hi) else "]"
        return f"{lo}{self.lo:g}, {self.hi:g}{hi}"


def _spread(end: float, low: float, high: float) -> float:
    """How far the run's end, somewhere in [low, high], may be from ``end``."""
    return 0.0 if math.isinf(end) else max(end - low, high - end)


def _below(
    outer: float,
    outer_open: bool,
    outer_err: float,
    inner: float,
    inner_open: bool,
    inner_err: float,
) -> bool:
    """Whether every point above the lower end ``inner`` is above the lower end ``outer``
    (a higher end negated): exactly, or past both ends' rounding."""
    if outer_err or inner_err:
        return outer + outer_err < inner - inner_err
    return outer < inner or (outer == inner and (not outer_open or inner_open))


TIME_DOMAIN = Interval()  # t >= 0: the timer starts at 0 and only grows


@dataclass(frozen=True)
class Conjunct:
    """t in ``t`` and every literal (text, polarity) holds."""

    t: Interval = TIME_DOMAIN
    literals: frozenset[tuple[str, bool]] = frozenset()

    @property
    def satisfiable(self) -> bool:
        if self.t.empty:
            return False
        return not any((text, not pol) in self.literals for text, pol in self.literals)

    @property
    def pure_timer(self) -> bool:
        """Depends on nothing but the timer."""
        return not self.literals

    def both(self, other: Conjunct) -> Conjunct:
        return Conjunct(self.t.intersect(other.t), self.literals | other.literals)

    def within(self, other: Conjunct) -> bool:
        """self implies other."""
        return other.literals <= self.literals and self.t.within(other.t)


Dnf = list[Conjunct] | None  # None: too complex to model


def dnf(tree: ast.expr) -> Dnf:
    """The satisfiable conjuncts of a boolean expression over t >= 0 (None if unknown)."""
    out = _dnf(tree, True)
    if out is None:
        return None
    return [c for c in out if c.satisfiable]


def _true() -> list[Conjunct]:
    return [Conjunct()]


def _dnf(node: ast.expr, positive: bool) -> Dnf:
    if isinstance(node, ast.Constant) and isinstance(node.value, bool):
        return _true() if node.value == positive else []
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
        return _dnf(node.operand, not positive)
    if isinstance(node, ast.BoolOp):
        parts = [_dnf(v, positive) for v in node.values]
        if any(p is None for p in parts):
            return None
        conjunctive = isinstance(node.op, ast.And) == positive  # De Morgan
        return _all(parts) if conjunctive else _any(parts)  # type: ignore[arg-type]
    if isinstance(node, ast.Compare):
        pairs = []
        left = node.left
        for op, right in zip(node.ops, node.comparators, strict=True):
            text = _CMP_TEXT[type(op)]
            pairs.append(_compare(left, text if positive else _NEGATED[text], right))
            left = right
        if any(p is None for p in pairs):
            return None
        # a < b < c is a conjunction; its negation a disjunction of the negated pairs.
        return _all(pairs) if positive else _any(pairs)  # type: ignore[arg-type]
    return [Conjunct(literals=frozenset({(ast.unparse(node), positive)}))]


def _all(parts: list[list[Conjunct]]) -> Dnf:
    acc = _true()
    for part in parts:
        acc = [a.both(b) for a in acc for b in part]
        acc = [c for c in acc if c.satisfiable]
        if len(acc) > MAX_CONJUNCTS:
            return None
    return acc


def _any(parts: list[list[Conjunct]]) -> Dnf:
    out = [c for part in parts for c in part]
    return out if len(out) <= MAX_CONJUNCTS else None


def _compare(left: ast.expr, op: str, right: ast.expr) -> list[Conjunct]:
    """One comparison `left op right`: an interval of t when linear in t, else a literal."""
    a, b = _linear(left), _linear(right)
    if a is not None and b is not None:
        coef, const = a[0] - b[0], a[1] - b[1]  # coef * t + const  op  0
        if coef == 0:
            return _true() if _holds(const, op, 0.0) else []
        if math.isfinite(coef) and math.isfinite(const):
            bound = -const / coef
            if coef < 0:
                op = _FLIPPED[op]
            bare = (_is_timer(left) and b[0] == 0) or (_is_timer(right) and a[0] == 0)
            err = 0.0 if bare else ROUNDING * max(1.0, abs(bound))
            return [Conjunct(t=i.intersect(TIME_DOMAIN)) for i in _bound(op, bound, err)]
    return [_opaque(left, op, right)]


def _holds(value: float, op: str, other: float) -> bool:
    return {
        "<": value < other,
        "<=": value <= other,
        ">": value > other,
        ">=": value >= other,
        "==": value == other,
        "!=": value != other,
    }[op]


def _bound(op: str, c: float, e: float) -> list[Interval]:
    """The t-intervals where `t op c`, ``c`` known to within ``e``."""
    inf = math.inf
    return {
        ">": [Interval(c, inf, True, True, e)],
        ">=": [Interval(c, inf, False, True, e)],
        "<": [Interval(-inf, c, True, True, hi_err=e)],
        "<=": [Interval(-inf, c, True, False, hi_err=e)],
        "==": [Interval(c, c, False, False, e, e)],
        "!=": [Interval(-inf, c, True, True, hi_err=e), Interval(c, inf, True, True, e)],
    }[op]


def _is_timer(node: ast.expr) -> bool:
    return isinstance(node, ast.Name) and node.id == TIMER


def _opaque(left: ast.expr, op: str, right: ast.expr) -> Conjunct:
    """A comparison we do not model, in a canonical form so `a <= b` is `not (a > b)`."""
    lt, rt = ast.unparse(left), ast.unparse(right)
    form = {
        ">": (f"{lt} > {rt}", True),
        "<": (f"{rt} > {lt}", True),
        "<=": (f"{lt} > {rt}", False),
        ">=": (f"{rt} > {lt}", False),
        "==": (f"{lt} == {rt}", True),
        "!=": (f"{lt} == {rt}", False),
    }[op]
    return Conjunct(literals=frozenset({form}))


def _linear(node: ast.expr) -> tuple[float, float] | None:
    """(a, b) with node == a * t + b, or None when node is not linear in t over constants."""
    if isinstance(node, ast.Constant) and not isinstance(node.value, bool):
        return (0.0, float(node.value))
    if isinstance(node, ast.Name):
        return (1.0, 0.0) if node.id == TIMER else None
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub | ast.UAdd):
        inner = _linear(node.operand)
        if inner is None:
            return None
        sign = -1.0 if isinstance(node.op, ast.USub) else 1.0
        return (sign * inner[0], sign * inner[1])
    if isinstance(node, ast.BinOp):
        a, b = _linear(node.left), _linear(node.right)
        if a is None or b is None:
            return None
        if isinstance(node.op, ast.Add):
            return (a[0] + b[0], a[1] + b[1])
        if isinstance(node.op, ast.Sub):
            return (a[0] - b[0], a[1] - b[1])
        if isinstance(node.op, ast.Mult):
            if a[0] == 0:
                return (a[1] * b[0], a[1] * b[1])
            if b[0] == 0:
                return (b[1] * a[0], b[1] * a[1])
            return None
        if isinstance(node.op, ast.Div) and b[0] == 0 and b[1] != 0:
            return (a[0] / b[1], a[1] / b[1])
    return None


# -- questions the checks ask ---------------------------------------------------------------


def never_true(d: Dnf) -> bool:
    return d is not None and not d


def always_true(d: Dnf) -> bool:
    """True at every t >= 0, whatever the sensors say."""
    return d is not None and any(c.pure_timer and TIME_DOMAIN.within(c.t) for c in d)


def true_at_entry(d: Dnf) -> bool:
    """Certainly true at t = 0, whatever the sensors say."""
    return d is not None and any(c.pure_timer and c.t.contains(0.0) for c in d)


@dataclass(frozen=True)
class Deadline:
    """A pure-timer conjunct that is certain to hold at the first check with t past ``at``:
    it holds at t = 0, which the first check after entry sees exactly, or its interval is
    wider than a time step, so the discrete timer cannot skip it."""

    at: float
    open: bool  # the conjunct needs t > at (True) or t >= at (False)
    err: float = 0.0  # ``at`` is known to within this (arithmetic on t rounds)


def deadlines(d: Dnf, dt: float) -> list[Deadline]:
    if d is None:
        return []
    out = []
    for c in d:
        if not c.pure_timer or c.t.empty:
            continue
        if c.t.contains(0.0):
            out.append(Deadline(0.0, False))  # fires at the first check, whatever follows
        elif (c.t.hi - c.t.hi_err) - (c.t.lo + c.t.lo_err) > dt * (1 + 1e-6):
            out.append(Deadline(c.t.lo, c.t.lo_open, c.t.lo_err))
    return out


def after_deadline(c: Conjunct, deadline: Deadline) -> bool:
    """Every t where ``c`` holds is at or past the deadline, so the earlier condition has
    already fired (and the state or leaf been left) before ``c`` could."""
    return _below(deadline.at, deadline.open, deadline.err, c.t.lo, c.t.lo_open, c.t.lo_err)


def pre_empted(later: Dnf, earlier: list[Dnf], dt: float) -> int | None:
    """Index of the first earlier condition that makes ``later`` unable to ever win when
    it is checked after all of ``earlier``; None when ``later`` can still fire."""
    found = culprits(later, earlier, dt)
    return None if found is None else min(found)


def culprits(later: Dnf, earlier: list[Dnf], dt: float) -> dict[int, bool] | None:
    """The earlier conditions that between them keep ``later`` from ever winning when it
    is checked after all of ``earlier``, each (by index) with whether it holds wherever
    ``later`` does that it answers for (True) or fires by a deadline first (False); None
    when ``later`` can still fire."""
    if not later:  # unknown or never true: other checks speak for it
        return None
    found: dict[int, bool] = {}
    for c in later:
        killer = _killer(c, earlier, dt)
        if killer is None:
            return None
        index, implied = killer
        found[index] = found.get(index, True) and implied
    return found


def _killer(c: Conjunct, earlier: list[Dnf], dt: float) -> tuple[int, bool] | None:
    """The first earlier condition that pre-empts the conjunct, and whether it implies it."""
    for i, d in enumerate(earlier):
        if d is None:
            continue
        if any(c.within(e) for e in d):
            return i, True
        if any(after_deadline(c, dl) for dl in deadlines(d, dt)):
            return i, False
    return None


def uses_timer(tree: ast.expr) -> bool:
    return any(isinstance(n, ast.Name) and n.id == TIMER for n in ast.walk(tree))
