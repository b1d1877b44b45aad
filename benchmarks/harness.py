"""What benchmark rows are made of, shared by bench.py and any module that adds rows:
``Case`` (one row), ``Options`` (the command line), ``measure_all`` (every case R times,
interleaved, after one untimed warm-up run each; medians and spread), and ``process`` /
``shell`` / ``roombactl`` for rows that time a whole command.

A row provider is a function ``(Options) -> list[Case]``; list it in
``bench.CASE_PROVIDERS``, or put it in a module of its own named ``*_cases.py`` or
``big_*.py`` under benchmarks/ as a function ``cases(opts)``: bench.py finds those.
Example::

    from harness import Case, Options

    def my_cases(opts: Options) -> list[Case]:
        return [Case("my section", "my row", lambda: run_something(opts.steps), opts.steps,
                     baseline="engine: fsm.yaml")]
"""

from __future__ import annotations

import shutil
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


@dataclass
class Options:
    steps: int  # per in-process run
    repeat: int
    process_steps: int  # per whole-process run
    process: bool
    seed: int
    compare_seeds: int = 1000  # seeds per compare / sweep row


@dataclass
class Case:
    """One row. ``run`` does one timed run and returns what it computed (a final pose, or
    None); ``steps`` is what one run simulates (None: not a stepping case)."""

    section: str
    label: str
    run: Callable[[], object]
    steps: int | None = None
    baseline: str | None = None  # label of the row this one is compared with
    ratio_target: float | None = None  # must stay at most this many times the baseline
    seconds_target: float | None = None  # must take less than this
    skip: str | None = None  # why the case cannot run here (shown instead of figures)
    command: str | None = None  # the shell command a process case runs (printed below)
    speedup_target: float | None = None  # must be at least this many times faster


@dataclass
class Measured:
    case: Case
    times: list[float] = field(default_factory=list)
    result: object = None
    error: str | None = None

    @property
    def seconds(self) -> float:
        """The median run (what ratios use)."""
        return statistics.median(self.times) if self.times else 0.0

    @property
    def spread(self) -> tuple[float, float]:
        return (min(self.times), max(self.times)) if self.times else (0.0, 0.0)


def measure_all(cases: list[Case], repeat: int, status=None) -> list[Measured]:
    """Every case once untimed (imports, compile caches: every timed run is a second
    run), then ``repeat`` rounds of every case in turn (A B C A B C ...), so that a
    machine getting busier or quieter shifts every row alike instead of a few."""
    measured = [Measured(c) for c in cases]
    live = [m for m in measured if not m.case.skip]
    for round_ in range(repeat + 1):
        for m in live:
            if m.error:
                continue
            if status is not None:
                what = "warming up" if round_ == 0 else f"round {round_}/{repeat}"
                status.update(f"{what}: {m.case.label}")
            started = time.perf_counter()
            try:
                m.result = m.case.run()
            except Exception as exc:  # one broken case must not hide the other rows
                m.error = f"{type(exc).__name__}: {exc}"
                continue
            if round_ > 0:
                m.times.append(time.perf_counter() - started)
    return measured


def roombactl() -> list[str]:
    script = Path(sys.executable).with_name("roombactl")
    if script.exists():
        return [str(script)]
    found = shutil.which("roombactl")
    return [found] if found else [sys.executable, "-m", "roombactl"]


def process(argv: list[str]) -> Callable[[], object]:
    def go() -> object:
        done = subprocess.run(argv, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(argv)} failed: {done.stderr.decode()[-400:]}")
        return None

    return go


def shell(argv: list[str]) -> str:
    """The command as a reader would type it (paths relative to the repository)."""
    shown = []
    for arg in argv:
        path = Path(arg)
        # (The interpreter and the command first: a virtual environment inside the
        # checkout, as the README makes one, is activated, not typed.)
        if arg == sys.executable:
            arg = "python"
        elif arg in roombactl()[:1] and path.name == "roombactl":  # (the command itself)
            arg = "roombactl"
        elif path.is_absolute() and path.is_relative_to(ROOT):
            arg = str(path.relative_to(ROOT))
        shown.append(arg)
    return " ".join(shown)
