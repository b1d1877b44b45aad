"""What ``roombactl test`` prints: one line per expectation with ✔/✘ and its figure, then
a counterexample for each failure (seed, first failing time, the active state, the trace
rows around it, and the commands that replay it), and the same results as JSON."""

from __future__ import annotations

import math
import shlex
from dataclasses import dataclass

from .model import Expectation
from .runner import SeedOutcome, Verdict

_SYMBOL = {"<": "<", "<=": "≤", ">": ">", ">=": "≥", "==": "=", "!=": "≠"}
CONTEXT_ROWS = 3  # trace rows shown before and after the failing one


MAX_DIGITS = 17  # enough to tell any two floats apart
MAX_WHOLE = 2**63  # whole numbers up to this (int64's range) are written in full


def number(exp: Expectation, value: float, need: float) -> str:
    """``value`` as a spec's report shows it, next to the threshold ``need``: with the
    digits ``need`` itself takes to read back exactly (at least 4 significant ones, or a
    coverage's 1 decimal), and more while it does not read as comparing to ``need`` as it
    does (13495 is not 1.35e+04 against 13496, nor 0.30000000000000004 0.3 against 0.3);
    whole numbers in full up to MAX_WHOLE; -0.0 as 0. A coverage too small for its
    decimals to tell from ``need`` has significant digits instead (1e-318 %, not
    0.00000000000000000 %)."""
    value, need = float(value) + 0.0, float(need) + 0.0  # (x + 0.0: -0.0 is 0.0)
    percent = exp.comparison is not None and exp.comparison.lhs.text.strip() == "coverage"

    def text(x: float, form: tuple[int, bool]) -> str:
        digits, decimals = form  # decimals: a coverage's fixed point (else significant)
        if percent:
            return f"{100 * x + 0.0:.{digits}{'f' if decimals else 'g'}} %"
        if x.is_integer() and abs(x) <= MAX_WHOLE:
            digits = max(digits, len(str(int(abs(x)))))
        return f"{x:.{digits}g}"

    def reads(shown: str) -> float:
        return float(shown.removesuffix(" %")) / 100 if percent else float(shown)

    def least(x: float, start: tuple[int, bool]) -> tuple[int, bool]:
        """The first form from ``start`` on that reads on ``need``'s side, as ``x`` is:
        more decimals, then (a coverage) significant digits."""
        first, decimals = start
        fixed = [(d, True) for d in range(first, MAX_DIGITS)] if decimals else []
        forms = fixed + [(d, False) for d in range(1 if fixed else first, MAX_DIGITS + 1)]
        side = _sign(x - need)
        return next((f for f in forms if _sign(reads(text(x, f)) - need) == side), forms[-1])

    return text(value, least(value, least(need, (1, True) if percent else (4, False))))


def _sign(x: float) -> int:
    return (x > 0) - (x < 0)


def _seconds(value: float) -> str:
    text = f"{value:.6f}".rstrip("0").rstrip(".")
    return text or "0"


def figure(v: Verdict) -> str:
    """The one-line figure of a verdict, e.g. 'mean 62.6 % ≥ 60.0 % over 10 seeds'."""
    exp, outcomes = v.exp, v.outcomes
    n, held = len(outcomes), sum(o.held for o in outcomes)
    comparison = exp.comparison
    if comparison is not None and v.mean is not None:
        values = [o.value for o in outcomes if o.value is not None]
        op = _SYMBOL[comparison.op]
        need = f"(need {op} {number(exp, comparison.rhs, comparison.rhs)})"
        mean = number(exp, v.mean, comparison.rhs)
        if exp.quantifier == "mean":
            return f"mean {mean} {need} over {n} seeds"
        low, high = (number(exp, x, comparison.rhs) for x in (min(values), max(values)))
        spread = f"min {low}, mean {mean}, max {high} {need}"
        return f"{spread}; held on {held}/{n} seeds" + _remarks(_need(exp, n))
    errored = [o for o in outcomes if o.error is not None]
    if errored:  # (a mistake in the spec: it says nothing of the behavior)
        first = errored[0]
        at = f"seed {first.seed} at t = {(first.step or 0) * _dt(v):.3f} s"
        return f"error on {len(errored)}/{n} seeds (first error: {at})"
    notes = _need(exp, n)
    failed = [o for o in outcomes if not o.held]
    if failed and failed[0].whole_run:  # (a fault of the whole run has no instant)
        first = failed[0]
        notes.append(
            f"first failure: seed {first.seed} over the whole run "
            f"({_seconds(round(first.steps * _dt(v), 6))} s)"
        )
    elif failed and failed[0].ended_before_at:
        first = failed[0]
        notes.append(f"first failure: seed {first.seed}: {_ended(v, first)}")
    elif failed and failed[0].step is not None:
        first = failed[0]
        notes.append(f"first failure: seed {first.seed} at t = {first.step * _dt(v):.3f} s")
    if exp.form == "eventually" and held:
        latest = max(o.step for o in outcomes if o.held and o.step is not None)
        notes.append(f"latest first at t = {latest * _dt(v):.3f} s")
    return f"held on {held}/{n} seeds" + _remarks(notes)


def _ended(v: Verdict, o: SeedOutcome) -> str:
    """Why an ``at: T`` has nothing to read: its run ended first (a final state)."""
    return f"the run ended at t = {(o.step or 0) * _dt(v):.3f} s, before t = {_seconds(v.exp.at)} s"


def _remarks(notes: list[str]) -> str:
    """A figure's remarks, in one parenthetical: ' (a; b)'."""
    return f" ({'; '.join(notes)})" if notes else ""


def _need(exp: Expectation, n: int) -> list[str]:
    if exp.quantifier == "fraction":
        return [f"need {math.ceil(exp.fraction * n - 1e-9)}, {100 * exp.fraction:g} %"]
    return []


def _dt(v: Verdict) -> float:
    from .runner import _prepare

    return _prepare(v.spec.behavior_file, v.exp.settings).behavior.dt


@dataclass
class Counterexample:
    seed: int
    step: int | None  # None: a fault of the whole run, which no row shows
    time: float | None
    active: str
    message: str
    rows: list[tuple]
    trace_command: str
    plot_command: str
    whole_run: bool = False  # a fault of the whole run: no step, no time, no rows
    ended_before_at: bool = False  # at: T after the run's end: step is its last row

    def to_json(self) -> dict:
        return {
            "seed": self.seed,
            "whole_run": self.whole_run,
            "ended_before_at": self.ended_before_at,
            "step": self.step,
            "time": self.time,
            "active": self.active,
            "message": self.message,
            "rows": [list(r) for r in self.rows],
            "replay": self.trace_command,
            "plot": self.plot_command,
        }


def _options(v: Verdict, seed: int) -> str:
    settings = v.exp.settings
    parts = [f"--seed {seed}"]
    if settings.world is not None:
        parts.append(f"--world {shlex.quote(settings.world)}")
    parts += [f"--set {shlex.quote(f'{k}={val}')}" for k, val in settings.overrides]
    return " ".join(parts)


def counterexample(v: Verdict, outcome: SeedOutcome) -> Counterexample:
    """Replay the failing seed up to just past the failure and describe it."""
    from roombactl.sim.api import trace_records

    from .runner import _prepare

    if outcome.whole_run:
        return _whole_run(v, outcome)
    exp = v.exp
    prepared = _prepare(v.spec.behavior_file, exp.settings)
    dt = prepared.behavior.dt
    step = outcome.step if outcome.step is not None else max(outcome.steps - 1, 0)
    # The replay runs a little past the failure (past a fault's detection, for no_faults).
    last = max(step, outcome.until if outcome.until is not None else step) + CONTEXT_ROWS
    last = min(last, round(exp.settings.duration / dt) - 1)
    duration = (last + 1) * dt
    rows = trace_records(prepared, duration=duration, seed=outcome.seed)  # type: ignore[arg-type]
    until = outcome.until
    shown = [
        r
        for r in rows
        if abs(r[0] - step) <= CONTEXT_ROWS or (until is not None and abs(r[0] - until) <= 1)
    ]
    active = next((r[8] for r in rows if r[0] == step), "")
    file = shlex.quote(v.spec.behavior_file)
    options = _options(v, outcome.seed)
    trace = f"roombactl trace {file} {options} --duration {_seconds(duration)}"
    t = step * dt
    # A missed deadline (after ... within S) is drawn from its trigger to past the deadline,
    # where it failed, not just around the trigger.
    end = until * dt if exp.form == "after" and until is not None else t
    lo, hi = max(0.0, t - 2.0), min(exp.settings.duration, end + 2.0)
    plot = (
        f"roombactl plot {file} {options} --window {_seconds(round(lo, 2))}:"
        f"{_seconds(round(hi, 2))} -o counterexample.png"
    )
    message = _message(exp, outcome, dt, active)
    return Counterexample(
        outcome.seed,
        step,
        t,
        active,
        message,
        shown,
        trace,
        plot,
        ended_before_at=outcome.ended_before_at,
    )


def _whole_run(v: Verdict, outcome: SeedOutcome) -> Counterexample:
    """A fault of the whole run: no row shows it, so none is shown; the commands replay
    and draw the whole run."""
    file = shlex.quote(v.spec.behavior_file)
    span = f"{_options(v, outcome.seed)} --duration {_seconds(v.exp.settings.duration)}"
    return Counterexample(
        outcome.seed,
        None,
        None,
        "",
        outcome.detail,
        [],
        f"roombactl trace {file} {span}",
        f"roombactl plot {file} {span} -o counterexample.png",
        whole_run=True,
    )


def _message(exp: Expectation, o: SeedOutcome, dt: float, active: str) -> str:
    if o.error is not None:
        return o.error.render()
    t = f"{(o.step or 0) * dt:.3f}"
    where = f" in {active}" if active else ""
    if exp.form == "always":
        return f"`{exp.condition.text}` is false at t = {t} s (step {o.step}){where}{_read(o)}"
    if exp.form == "never":
        return f"`{exp.condition.text}` holds at t = {t} s (step {o.step}){where}{_read(o)}"
    if exp.form == "eventually":
        span = f"within {_seconds(exp.within)} s" if exp.within is not None else "in the run"
        return f"`{exp.condition.text}` never held {span} (checked up to t = {t} s)"
    if exp.form == "after":
        until = f"{(o.until or 0) * dt:.3f}"
        return (
            f"`{exp.condition.text}` at t = {t} s (step {o.step}){where}, and "
            f"`{exp.then.text}` did not follow by t = {until} s (step {o.until})"
        )
    if exp.form == "at" and o.ended_before_at:
        return (
            f"`{exp.expect.text}` cannot be read at t = {_seconds(exp.at)} s: the run ended "
            f"at t = {t} s (step {o.step}){where}"
        )
    if exp.form == "at":
        value = ""
        if o.value is not None:
            shown = number(exp, o.value, exp.comparison.rhs)
            value = f" ({exp.comparison.lhs.text} = {shown})"
        return f"at t = {t} s: `{exp.expect.text}` is false{value}"
    return o.detail


def _read(o: SeedOutcome) -> str:
    """The values the failed condition read at that row: ', with turn_time = 161.3'."""
    if not o.shown:
        return ""
    values = [f"{name} = {_value(value)}" for name, value in o.shown]
    return ", with " + ", ".join(values)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"{float(value) + 0.0:.6g}"  # (+ 0.0: -0.0 is 0)


def render(verdicts: list[Verdict], *, counterexamples: dict, coverage=None, invalid: int = 0):
    """The report as rich renderables; ``invalid``: how many specs were invalid (their
    diagnostics went to standard error), said in the summary."""
    from rich.table import Table
    from rich.text import Text

    out: list = []
    by_spec: dict[str, list[Verdict]] = {}
    for v in verdicts:
        by_spec.setdefault(v.spec.label, []).append(v)
    for group in by_spec.values():
        spec = group[0].spec
        head = Text(spec.file, style="bold")  # (its behavior follows: the label's, too)
        head.append(f" · {spec.behavior_name} ({spec.behavior_file})", style="dim")
        out.append(head)
        for v in group:
            line = Text("  ")
            line.append("✔ " if v.passed else "✘ ", style="green" if v.passed else "red bold")
            line.append(v.exp.name)
            line.append(f": {figure(v)}", style="dim" if v.passed else "")
            out.append(line)
        out.append(Text(""))
    for v in verdicts:
        for cx in counterexamples.get(id(v), []):
            out.append(Text(f"✘ {v.exp.name} · {v.spec.label} · seed {cx.seed}", style="red bold"))
            out.append(Text(f"  {cx.message}"))
            table = Table(box=None, pad_edge=False, padding=(0, 1))
            for col in ("step", "time", "x", "y", "θ", "v", "w", "bumper", "active"):
                table.add_column(col, justify="left" if col == "active" else "right")
            for r in cx.rows:
                mark = "bold" if r[0] == cx.step else ""
                table.add_row(
                    str(r[0]),
                    f"{r[1]:.3f}",
                    f"{r[2]:.3f}",
                    f"{r[3]:.3f}",
                    f"{r[4]:.3f}",
                    f"{r[5]:.3f}",
                    f"{r[6]:.3f}",
                    "●" if r[7] else "·",
                    r[8],
                    style=mark,
                )
            if cx.rows:  # (a fault of the whole run has none)
                out.append(_indent(table))
            out.append(Text(f"  replay: {cx.trace_command}"))
            out.append(Text(f"  see it: {cx.plot_command}"))
            out.append(Text(""))
    passed = sum(v.passed for v in verdicts)
    failed = len(verdicts) - passed
    summary = Text(f"{passed} passed", style="green")
    if failed:
        summary.append(", ")
        summary.append(f"{failed} failed", style="red bold")
    errors = sum(map(errored, verdicts))
    if errors:
        summary.append(f" ({errors} errored)")
    if invalid:
        summary.append(", ")
        summary.append(f"{invalid} invalid spec{'s' * (invalid != 1)}", style="red bold")
        summary.append(" (not run: see the errors above)")
    out.append(summary)
    if coverage is not None:
        out.append(Text(""))
        out.extend(coverage)
    return out


def errored(v: Verdict) -> bool:
    """An expression of the expectation failed at run time, on some seed."""
    return any(o.error is not None for o in v.outcomes)


def _indent(renderable):
    from rich.padding import Padding

    return Padding(renderable, (0, 0, 0, 2), expand=False)


JSON_DIGITS = 15  # significant digits of a figure in --json: past them, a double's noise


def _clean(value: float | None, exp: Expectation) -> float | None:
    """A figure as ``--json`` gives it: to JSON_DIGITS significant digits (a mean of 0.172858
    and 0.172809 is 0.1728335, not 0.17283349999999997), unless that would read on the
    other side of the threshold than the figure is (0.39999999999999997 against 0.4 stays
    as it is: it failed)."""
    if value is None or exp.comparison is None or not math.isfinite(value):
        return value
    need = exp.comparison.rhs
    short = float(f"{value:.{JSON_DIGITS}g}")
    return short if _sign(short - need) == _sign(value - need) else value


def to_json(verdicts: list[Verdict], counterexamples: dict) -> dict:
    items = []
    for v in verdicts:
        exp = v.exp
        items.append(
            {
                "spec": v.spec.file,
                "behavior": v.spec.behavior_file,
                "name": exp.name,
                "form": exp.form,
                "text": exp.text,
                "line": exp.line,
                "passed": v.passed,
                "figure": figure(v),
                "for": exp.quantifier
                if exp.quantifier != "fraction"
                else {"fraction": exp.fraction},
                "mean": _clean(v.mean, exp),
                "settings": {
                    "world": exp.settings.world,
                    "duration": exp.settings.duration,
                    "set": dict(exp.settings.overrides),
                },
                "seeds": [
                    {
                        "seed": o.seed,
                        "held": o.held,
                        "whole_run": o.whole_run,
                        "ended_before_at": o.ended_before_at,
                        "step": o.step,
                        "value": _clean(o.value, exp),
                        "steps": o.steps,
                        "stopped_early": o.stopped_early,
                        # (in the spec file, as "spec" names it: not escaped)
                        "error": None
                        if o.error is None
                        else {**o.error.to_json(), "file": v.spec.file},
                    }
                    for o in v.outcomes
                ],
                "counterexamples": [cx.to_json() for cx in counterexamples.get(id(v), [])],
            }
        )
    passed = sum(v.passed for v in verdicts)
    # (errors: the invalid specs' diagnostics, filled in by command.TestReport.to_json;
    # errored: the failed expectations whose expression failed at run time)
    return {
        "passed": passed,
        "failed": len(verdicts) - passed,
        "errored": sum(map(errored, verdicts)),
        "errors": [],
        "expectations": items,
    }
