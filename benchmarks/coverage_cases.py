"""Benchmark rows for floor coverage (issue 4: at most 1.5 µs per step on top of the run).

- in one process: the engine's FSM run with the coverage tracker (1 cm cells; the grid's
  set-up included), against the same run without it. Cost per step on top of the run =
  (its time - the baseline's time) / steps.
- whole process: ``roombactl run fsm.yaml --no-coverage`` beside the default run (coverage
  on), both against the hand-written loop.
"""

from __future__ import annotations

from harness import ROOT, Case, Options, process, roombactl, shell

FSM_FILE = "behaviors/fsm.yaml"
ENGINE_FSM_LABEL = "engine: fsm.yaml"  # bench.py's row
COVERAGE_LABEL = "engine: fsm.yaml + coverage (1 cm cells)"


def in_process(opts: Options) -> list[Case]:
    from roombactl.sim.api import prepare, run
    from roombactl.sim.coverage import tracker_for

    prepared = prepare(str(ROOT / FSM_FILE))
    duration = opts.steps * prepared.behavior.dt

    def go() -> object:
        tracker = tracker_for(prepared)
        result = run(prepared, duration=duration, seed=opts.seed, hook=tracker, record_poses=True)
        tracker.attach(result)
        return result.final_pose

    return [Case("in one process", COVERAGE_LABEL, go, opts.steps, ENGINE_FSM_LABEL)]


def whole_process(opts: Options) -> list[Case]:
    if not opts.process:
        return []
    steps = opts.process_steps
    argv = [*roombactl(), "run", FSM_FILE, "--duration", f"{steps / 60:g}", "--no-coverage"]
    return [
        Case(
            f"whole process ({steps:,} steps)",
            "roombactl run fsm.yaml --no-coverage",
            process(argv),
            steps,
            "handwritten.py fsm",
            command=shell(argv),
        )
    ]
