"""Temporal forms as monitors: a few generated lines per step, run inside the run loop.

Each monitor turns one expectation into source lines over the loop's locals (see
LoopChecks in sim.runner) and reads its result back from the few locals it keeps. The
forms, over the rows k = 0 .. n-1 of a run (row k: the pose at t = k·dt, the command of
step k, the bumper the behavior saw, the state that ran):

- ``always P``: P holds on every row; fails at the first row where it does not.
- ``never P``: ``always not P``.
- ``eventually P``: P holds on some row; ``within S``: on some row with k·dt <= S.
- ``after P then Q within S``: every row k where P holds is followed by a row j with
  k <= j and (j - k)·dt <= S where Q holds. A trigger whose window runs past the end of
  the run and has not been answered yet is not a failure (the run cannot refute it).
- ``at T``: the expression is read at the instant T, after round(T/dt) steps.

Windows are whole steps: ``within S`` allows floor(S/dt + 1e-9) steps, so a response at
exactly its limit holds. Per step a monitor costs its conditions and one integer test.

An expression that fails at run time (a division by zero, a math domain error) is its
expectation's error, not the run's: each evaluation sits in a ``try`` (free until it
raises), whose handler keeps the row, the field and the exception in the local ``error``
and decides the expectation, unless it was decided already (a failure before the error
stays a failure, so the outcome does not depend on the run stopping early).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from roombactl.sim.runner import RUN_FAILURES_SOURCE


def _indent(lines: Sequence[str], levels: int = 1) -> list[str]:
    return ["    " * levels + line for line in lines]


def window_steps(seconds: float, dt: float) -> int:
    """Whole steps in ``seconds`` (a limit that is a whole number of steps counts fully)."""
    return math.floor(seconds / dt + 1e-9)


@dataclass
class Outcome:
    """One expectation on one run. ``step`` is the row where it failed (or first held,
    for eventually); ``until`` the last row of a failed response's window."""

    held: bool | None  # None: not known yet (at: evaluated by the runner)
    step: int | None = None
    until: int | None = None
    snapshot: tuple | None = None
    # (field, exception): the monitor's expression ``field`` (0: its condition or
    # trigger, 1: a response's ``then``) failed at row ``step``.
    error: tuple[int, BaseException] | None = None


class Monitor:
    """Source lines for one expectation; the locals in ``state`` are what it remembers
    (an expression's error last, when it has expressions: see ``guarded``)."""

    state: tuple[str, ...] = ()

    def __init__(self, prefix: str) -> None:
        self.p = prefix
        self.error = f"{prefix}x"  # None, or (row, field, exception)

    def guarded(self, lines: list[str], field: int) -> list[str]:
        """``lines``, which evaluate the expression ``field``, in a try: its run-time
        failure is recorded and decides the expectation (``failed``), once."""
        record = f"{self.p}x = (k, {field}, {self.p}e)"
        caught = f"except {RUN_FAILURES_SOURCE} as {self.p}e:"
        return ["try:", *_indent(lines), caught, *_indent(self.failed(record))]

    def failed(self, record: str) -> list[str]:
        """Lines that run ``record`` (the error's assignment) and decide the expectation,
        when it is not decided yet."""
        raise NotImplementedError

    @staticmethod
    def errored(error: tuple) -> Outcome:
        row, field, exc = error
        return Outcome(False, row, error=(field, exc))

    def init(self) -> list[str]:
        return []

    def row(self) -> list[str]:
        return []

    def end(self) -> list[str]:
        return []

    def block(self) -> list[str]:
        """Lines run after every block of steps (``done`` steps done), before the hook."""
        return []

    def decided(self, values: Sequence, done: int) -> bool:
        """Whether the rest of the run can no longer change the outcome."""
        return False

    def outcome(self, values: Sequence, steps: int) -> Outcome:
        raise NotImplementedError


class Always(Monitor):
    """``shown``: locals whose values at the first failing row are kept (the report's)."""

    def __init__(self, prefix: str, condition: str, shown: Sequence[str] = ()) -> None:
        super().__init__(prefix)
        self.condition = condition
        self.shown = tuple(shown)
        self.state = (f"{prefix}f", f"{prefix}s", self.error)

    def init(self) -> list[str]:
        return [f"{self.p}f = -1; {self.p}s = None; {self.p}x = None"]

    def test(self) -> str:
        return f"not ({self.condition})"

    def row(self) -> list[str]:
        p = self.p
        keep = f"; {p}s = (" + "".join(f"{n}, " for n in self.shown) + ")" if self.shown else ""
        lines = [f"if {self.test()}:", f"    if {p}f < 0:", f"        {p}f = k{keep}"]
        return self.guarded(lines, 0)

    def failed(self, record):
        return [f"if {self.p}f < 0:", f"    {self.p}f = k; {record}"]

    def decided(self, values, done):
        return values[0] >= 0

    def outcome(self, values, steps):
        failed, snapshot, error = values
        if error is not None:
            return self.errored(error)
        return Outcome(failed < 0, failed if failed >= 0 else None, snapshot=snapshot)


class Never(Always):
    def test(self) -> str:
        return self.condition


class Eventually(Monitor):
    def __init__(self, prefix: str, condition: str, limit: int | None = None) -> None:
        super().__init__(prefix)
        self.condition, self.limit = condition, limit
        self.state = (f"{prefix}h", self.error)

    def init(self) -> list[str]:
        # w: still waiting (a bool: cheapest test)
        return [f"{self.p}h = -1; {self.p}w = True; {self.p}x = None"]

    def row(self) -> list[str]:
        bound = "" if self.limit is None else f" and k <= {self.limit}"
        p = self.p
        lines = [f"if {p}w{bound} and ({self.condition}):", f"    {p}h = k; {p}w = False"]
        return self.guarded(lines, 0)

    def failed(self, record):  # (the condition is only evaluated while waiting)
        return [f"{self.p}h = k; {self.p}w = False; {record}"]

    def decided(self, values, done):
        return values[0] >= 0 or (self.limit is not None and done > self.limit)

    def outcome(self, values, steps):
        if values[1] is not None:
            return self.errored(values[1])
        if values[0] >= 0:
            return Outcome(True, values[0])
        last = steps - 1 if self.limit is None else min(self.limit, steps - 1)
        return Outcome(False, max(last, 0))


class Response(Monitor):
    """``after P then Q within N steps``. Only the oldest open trigger matters: a row
    where Q holds answers every open trigger, and the oldest one's window ends first."""

    def __init__(self, prefix: str, trigger: str, response: str, limit: int) -> None:
        super().__init__(prefix)
        self.trigger, self.response, self.limit = trigger, response, limit
        self.state = (
            f"{prefix}w",
            f"{prefix}o",
            f"{prefix}d",
            f"{prefix}f",
            f"{prefix}u",
            self.error,
        )

    def init(self) -> list[str]:
        p = self.p
        # w: a trigger is open (a bool: the cheapest test per step), o its row, d its
        # window's last row; f, u: the first failed trigger and its window's last row.
        return [f"{p}w = False; {p}o = -1; {p}d = 0; {p}f = -1; {p}u = -1; {p}x = None"]

    def row(self) -> list[str]:
        p, q = self.p, self.response
        # The trigger and the answer in tries of their own: an error says which failed.
        answered = self.guarded([f"if {q}:", f"    {p}w = False"], 1)
        opens = [f"if not ({q}):", f"    {p}w = True; {p}o = k; {p}d = k + {self.limit}"]
        triggered = self.guarded([f"if {self.trigger}:", *_indent(self.guarded(opens, 1))], 0)
        return [
            f"if {p}w:",
            f"    if k > {p}d:",
            f"        if {p}f < 0:",
            f"            {p}f = {p}o; {p}u = {p}d",
            f"        {p}w = False",
            "    else:",
            *_indent(answered, 2),
            # With a trigger open, a new one changes nothing: the open one's window ends
            # first, and an answer answers both. Once it failed, the outcome is known.
            "else:",
            *_indent(triggered),
        ]

    def failed(self, record):
        return [f"if {self.p}f < 0:", f"    {self.p}f = k; {self.p}u = k; {record}"]

    def decided(self, values, done):
        return values[3] >= 0

    def outcome(self, values, steps):
        is_open, opened, deadline, failed, until, error = values
        if error is not None:
            return self.errored(error)
        if not is_open:
            opened = -1
        if failed >= 0:
            return Outcome(False, failed, until)
        if opened >= 0 and deadline <= steps - 1:  # its whole window ran, unanswered
            return Outcome(False, opened, deadline)
        return Outcome(True)


class At(Monitor):
    """Keeps the values an ``at: T`` expression reads, at the instant T: after the move
    of step K-1, i.e. when K = round(T/dt) steps are done."""

    def __init__(self, prefix: str, steps: int, values: Sequence[str], block: int = 0) -> None:
        super().__init__(prefix)
        self.steps, self.values = steps, list(values)
        self.state = (f"{prefix}s",)
        # When K ends a block of the run loop, the block's end is the instant T: the
        # snapshot then costs nothing per step.
        self.per_block = block > 0 and steps % block == 0

    def init(self) -> list[str]:
        return [f"{self.p}s = None"]

    def _take(self, test: str) -> list[str]:
        inside = "".join(f"{value}, " for value in self.values)
        return [f"if {test}:", f"    {self.p}s = ({inside})"]

    def end(self) -> list[str]:
        return [] if self.per_block else self._take(f"k == {self.steps - 1}")

    def block(self) -> list[str]:
        return self._take(f"done == {self.steps}") if self.per_block else []

    def decided(self, values, done):
        return values[0] is not None

    def outcome(self, values, steps):
        return Outcome(None, self.steps, snapshot=values[0])


class AfterRun(Monitor):
    """Forms decided from the run's summary (no_faults): no per-step code."""

    def outcome(self, values, steps):
        return Outcome(None)


def run_on_trace(monitors: Sequence[Monitor], columns: dict[str, Sequence]) -> list[Outcome]:
    """Run monitors over a hand-made trace (each column one local, one value per row):
    the same generated lines the simulator runs, without a simulator. For tests."""
    n = len(next(iter(columns.values()))) if columns else 0
    lines = ["def run(C, n):"]
    for m in monitors:
        lines += ["    " + line for line in m.init()]
    lines.append("    for k in range(n):")
    lines += [f"        {name} = C[{name!r}][k]" for name in columns]
    for m in monitors:
        lines += ["        " + line for line in m.row()]
    for m in monitors:
        lines += ["        " + line for line in m.end()]
    lines.append("        pass")
    every = [name for m in monitors for name in m.state]
    lines.append("    return (" + "".join(f"{name}, " for name in every) + ")")
    namespace: dict = {}
    exec(compile("\n".join(lines) + "\n", "<trace-monitors>", "exec"), namespace)
    values = namespace["run"](columns, n)
    out, i = [], 0
    for m in monitors:
        out.append(m.outcome(values[i : i + len(m.state)], n))
        i += len(m.state)
    return out
