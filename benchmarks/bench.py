"""The benchmark: how fast the engine runs the shipped behaviors, next to the same behaviors
written by hand and built with py_trees, in one process, plus whole-process timings of the
CLI against its targets, the compiled fast path, compare and sweep, and CLI start-up.

    python benchmarks/bench.py [--steps N] [--repeat R] [--process-steps N] [--no-process]

Every case runs once untimed (imports, caches), then R times, interleaved with the other
cases (A B C A B C ...); the figure is the median, with the spread (fastest-slowest) next
to it. Ratios are median time ratios per step against the row named in "vs": 1.5x means
1.5 times as long as that baseline, 0.05x twenty times faster. "same" checks that a row
and its baseline end on the bit-identical pose (so the comparison is between equal work).

Adding rows: write a function ``(Options) -> list[Case]`` in its own module under
benchmarks/ (``Case`` and helpers are in harness.py) and list it in ``CASE_PROVIDERS``
below, or name the module ``*_cases.py`` / ``big_*.py`` and call the function ``cases``:
such modules are found on their own (``optional_providers``). A case may name any other
row as its baseline by label (the ``*_LABEL`` constants).
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import sys
from collections.abc import Callable
from pathlib import Path

import coverage_cases
import fast_cases
import handwritten
import pytrees_twin
import world_cases
from harness import ROOT, Case, Measured, Options, measure_all, process, roombactl, shell

FSM_FILE = "behaviors/fsm.yaml"
BT_FILE = "behaviors/bt.yaml"
DT = 1.0 / 60.0
TARGET_STEPS = 1_200_000  # the 1.5x whole-process target is set for runs of this length

# Row labels (unique: a case names its baseline by label).
HAND_FSM_LABEL = "hand-written FSM loop"
TUNED_FSM_LABEL = "tuned hand-written FSM loop"
ENGINE_FSM_LABEL = "engine: fsm.yaml"
HAND_BT_LABEL = "hand-written BT twin"
ENGINE_BT_LABEL = "engine: bt.yaml"
PYTREES_LABEL = "py_trees BT (memory=True)"
PROCESS_HAND_LABEL = "handwritten.py {kind}"
PROCESS_TUNED_LABEL = "handwritten.py fsm-tuned"
PROCESS_ENGINE_LABEL = "roombactl run {kind}.yaml"
PYTHON_LABEL = "python -c pass"
VALIDATE_LABEL = "roombactl validate fsm.yaml"


# -- the cases -------------------------------------------------------------------------------
def in_process_cases(opts: Options) -> list[Case]:
    import inspect

    from roombactl.sim.api import prepare, run

    steps, seed = opts.steps, opts.seed
    # The CLI's run also watches for run faults (a block hook); time that path too.
    no_diagnostics = (
        None if "diagnostics" in inspect.signature(run).parameters else "no run diagnostics"
    )

    def engine(path: str, **options) -> Callable[[], object]:
        prepared = prepare(str(ROOT / path))  # validation is not part of the measurement
        duration = steps * prepared.behavior.dt
        run(prepared, duration=prepared.behavior.dt, seed=seed, **options)  # lazy imports

        def go() -> object:
            result = run(prepared, duration=duration, seed=seed, **options)  # compiles, runs
            assert result.steps == steps
            return result.final_pose

        return go

    def hand(loop) -> Callable[[], object]:
        return lambda: loop(steps, seed)[:3]

    def engine_pair(path: str, label: str, baseline: str) -> list[Case]:
        return [
            Case(section, label, engine(path), steps, baseline),
            Case(
                section,
                f"{label} + diagnostics",
                engine(path, diagnostics=True) if no_diagnostics is None else lambda: None,
                steps,
                baseline,
                skip=no_diagnostics,
            ),
        ]

    section = "in one process"
    return [
        Case(section, TUNED_FSM_LABEL, hand(handwritten.run_fsm_tuned), steps),
        Case(section, HAND_FSM_LABEL, hand(handwritten.run_fsm), steps, TUNED_FSM_LABEL),
        *engine_pair(FSM_FILE, ENGINE_FSM_LABEL, TUNED_FSM_LABEL),
        Case(section, HAND_BT_LABEL, hand(handwritten.run_bt), steps),
        *engine_pair(BT_FILE, ENGINE_BT_LABEL, HAND_BT_LABEL),
        Case(
            section,
            PYTREES_LABEL,
            hand(pytrees_twin.run_bt),
            steps,
            HAND_BT_LABEL,
            skip=pytrees_twin.available(),
        ),
    ]


def whole_process_cases(opts: Options) -> list[Case]:
    if not opts.process:
        return []
    steps = opts.process_steps
    duration = f"{steps * DT:g}"
    section = f"whole process ({steps:,} steps)"
    hand_script = str(Path(__file__).with_name("handwritten.py"))
    tuned = [sys.executable, hand_script, "fsm-tuned", str(steps)]
    cases = [Case(section, PROCESS_TUNED_LABEL, process(tuned), steps, command=shell(tuned))]
    for kind, path in (("fsm", FSM_FILE), ("bt", BT_FILE)):
        hand = [sys.executable, hand_script, kind, str(steps)]
        engine = [*roombactl(), "run", path, "--duration", duration]
        hand_label = PROCESS_HAND_LABEL.format(kind=kind)
        # The FSM (compiled: --engine auto) against the tuned loop, the issue-12 target;
        # the BT against its hand-written twin, the earlier 1.5x target.
        base, target = (PROCESS_TUNED_LABEL, 1.0) if kind == "fsm" else (hand_label, 1.5)
        cases += [
            Case(section, hand_label, process(hand), steps, command=shell(hand)),
            Case(
                section,
                PROCESS_ENGINE_LABEL.format(kind=kind),
                process(engine),
                steps,
                base,
                ratio_target=target if steps == TARGET_STEPS else None,
                command=shell(engine),
            ),
        ]
    for engine in ("python", "fast"):
        argv = [*roombactl(), "run", FSM_FILE, "--duration", duration, "--engine", engine]
        cases.append(
            Case(
                section,
                f"roombactl run fsm.yaml --engine {engine}",
                process(argv),
                steps,
                PROCESS_TUNED_LABEL,
                ratio_target=1.0 if engine == "fast" and steps == TARGET_STEPS else None,
                skip=fast_cases._no_numba() if engine == "fast" else None,
                command=shell(argv),
            )
        )
    return cases


def startup_cases(opts: Options) -> list[Case]:
    section = "start-up"
    python = [sys.executable, "-c", "pass"]
    validate = [*roombactl(), "validate", FSM_FILE]
    return [
        Case(section, PYTHON_LABEL, process(python), command=shell(python)),
        Case(
            section,
            VALIDATE_LABEL,
            process(validate),
            baseline=PYTHON_LABEL,
            seconds_target=0.5,
            command=shell(validate),
        ),
    ]


# Row providers, in table order. Other benchmarks append theirs here.
CASE_PROVIDERS: list[Callable[[Options], list[Case]]] = [
    in_process_cases,
    coverage_cases.in_process,
    world_cases.in_process,
    fast_cases.in_process,
    whole_process_cases,
    coverage_cases.whole_process,
    fast_cases.whole_process,
    startup_cases,
]


def optional_providers() -> list[Callable[[Options], list[Case]]]:
    """``cases(opts)``, ``in_process(opts)`` and ``whole_process(opts)`` of every
    benchmarks/*_cases.py and big_*.py module not listed above (rows other features add:
    spec_cases.py's expectations, big_fsm.py's 5,000-state FSM), in name order."""
    import importlib

    listed = {p.__module__ for p in CASE_PROVIDERS}
    here = Path(__file__).parent
    found = []
    for path in sorted([*here.glob("*_cases.py"), *here.glob("big_*.py")]):
        if path.stem in listed:
            continue
        module = importlib.import_module(path.stem)
        for name in ("cases", "in_process", "whole_process"):
            if callable(getattr(module, name, None)):
                found.append(getattr(module, name))
    return found


# -- measuring and reporting -----------------------------------------------------------------
def _per_step(m: Measured) -> float:
    return m.seconds / m.case.steps if m.case.steps else m.seconds


def render(measured: list[Measured], opts: Options):
    from rich import box
    from rich.table import Table

    number = {m.case.label: i for i, m in enumerate(measured, 1)}
    by_label = {m.case.label: m for m in measured}
    table = Table(
        title=f"roombactl benchmark: medians of {opts.repeat} interleaved runs, seed {opts.seed}",
        box=box.SIMPLE_HEAD,
        title_justify="left",
    )
    for name, justify in [
        ("#", "right"),
        ("case", "left"),
        ("time", "right"),
        ("spread", "right"),
        ("steps/s", "right"),
        ("ratio", "right"),
        ("vs", "right"),
        ("target", "left"),
        ("same", "left"),
    ]:
        table.add_column(name, justify=justify)
    section = None
    for i, m in enumerate(measured, 1):
        case = m.case
        if case.section != section:
            if section is not None:
                table.add_section()
            table.add_row("", f"[bold]{case.section}[/bold]")
            section = case.section
        if case.skip or m.error:
            why = f"skipped: {case.skip}" if case.skip else f"[red]failed: {m.error}[/red]"
            table.add_row(str(i), case.label, why)
            continue
        base = by_label.get(case.baseline) if case.baseline else None
        if base is not None and (base.case.skip or base.error):
            base = None
        ratio = _per_step(m) / _per_step(base) if base else None
        target = ""
        if case.ratio_target is not None and ratio is not None:
            met = ratio <= case.ratio_target
            target = f"≤ {case.ratio_target:g}x " + ("ok" if met else "[red]MISSED[/red]")
        if case.speedup_target is not None and ratio is not None:
            met = ratio > 0 and 1 / ratio >= case.speedup_target
            target = f"≥ {case.speedup_target:g}x faster ({1 / ratio:.1f}x) " + (
                "ok" if met else "[red]MISSED[/red]"
            )
        if case.seconds_target is not None:
            met = m.seconds <= case.seconds_target
            target = f"≤ {case.seconds_target:g} s " + ("ok" if met else "[red]MISSED[/red]")
        same = ""
        if base is not None and m.result is not None and base.result is not None:
            same = "yes" if m.result == base.result else "[red]NO[/red]"
        table.add_row(
            str(i),
            case.label,
            f"{m.seconds:.3f} s",
            f"{m.spread[0]:.3f}–{m.spread[1]:.3f}",
            f"{case.steps / m.seconds:,.0f}" if case.steps else "",
            f"{ratio:.2f}x" if ratio is not None else "",
            f"#{number[base.case.label]}" if base else "",
            target,
            same,
        )
    return table


def _footnotes(measured: list[Measured]) -> list[str]:
    notes = [
        "time: median of the timed runs; spread: fastest–slowest. ratio: median time per step "
        "against row 'vs' (lower is faster). same: both rows ended on the bit-identical pose, "
        "i.e. they did the same work. Cases are interleaved round by round after one untimed "
        "warm-up each, so every timed run of a compiled loop loads it from the disk cache.",
        "engine rows time sim.api.run on a validated file (compilation included, no trace); "
        "'+ diagnostics' adds the run-fault watch that roombactl run turns on.",
        "whole-process rows time the command from process start to exit; the 1.5x target "
        f"applies to {TARGET_STEPS:,}-step runs (the default --process-steps).",
    ]
    notes += [f"#{i}: {m.case.command}" for i, m in enumerate(measured, 1) if m.case.command]
    return notes


def _environment() -> str:
    from importlib import metadata

    try:
        trees = f"py_trees {metadata.version('py_trees')}"
    except metadata.PackageNotFoundError:
        trees = "py_trees not installed"
    return (
        f"Python {platform.python_version()} ({platform.python_implementation()}), "
        f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs, {trees}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Steps per second of the engine, hand-written loops and py_trees, "
        "side by side; whole-process CLI timings against the 1.5x target; CLI start-up.",
        epilog="examples:\n"
        "  python benchmarks/bench.py                        # every row, 5 runs each\n"
        "  COLUMNS=130 python benchmarks/bench.py --repeat 3 # as the README's table\n"
        "  python benchmarks/bench.py --no-process --steps 50000  # in-process rows, quick",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--steps", type=int, default=200_000, help="steps per in-process run")
    parser.add_argument(
        "--repeat", type=int, default=5, help="timed runs per case; the median counts"
    )
    parser.add_argument(
        "--process-steps",
        type=int,
        default=TARGET_STEPS,
        help="steps per whole-process run (default 1.2 M = roombactl run --duration 20000)",
    )
    parser.add_argument("--no-process", action="store_true", help="skip whole-process rows")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--compare-seeds",
        type=int,
        default=1000,
        help="seeds per compare row (the 5 s / 15 s targets are set for 1,000); sweep: a fifth",
    )
    args = parser.parse_args(argv)
    if min(args.steps, args.repeat, args.process_steps, args.compare_seeds) < 1:
        parser.error("--steps, --repeat, --process-steps and --compare-seeds must be positive")
    opts = Options(
        args.steps,
        args.repeat,
        args.process_steps,
        not args.no_process,
        args.seed,
        args.compare_seeds,
    )

    from rich.console import Console

    # Wide enough for the table even when the output goes to a file or a pipe.
    console = Console(highlight=False, width=max(100, shutil.get_terminal_size().columns))
    console.print(_environment())
    providers = [*CASE_PROVIDERS, *optional_providers()]
    cases = [case for provider in providers for case in provider(opts)]
    with console.status("measuring") as status:
        measured = measure_all(cases, opts.repeat, status)
    console.print(render(measured, opts))
    for note in _footnotes(measured):
        console.print(note, soft_wrap=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
