"""Benchmark rows for `roombactl test` (issue 11: checking ten expectations adds at most
30 % to a run's time).

The same run of the lab FSM (1 min of simulated time per 3,600 steps), once bare (compile
and the runner's loop, no checks) and once with the ten expectations below compiled into the
loop by the spec runner (early stop off, so both runs make every step); then both again
with floor coverage on, as a default `roombactl run` has it (the tenth expectation reads
coverage at 1 s instead of the distance).

Wire into bench.py with ``spec_cases.in_process(opts)`` next to ``coverage_cases``; or
run alone: ``PYTHONPATH=.. python benchmarks/spec_cases.py [--steps N] [--repeat R]``
(interleaved runs, median and spread of the CPU time of the thread, which a busy machine
disturbs less than wall time).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FSM_FILE = "behaviors/fsm.yaml"
BARE_LABEL = "engine: fsm.yaml, runner loop, no checks"
CHECKED_LABEL = "engine: fsm.yaml + 10 expectations checked per step"
RATIO_TARGET = 1.30

TEN = """\
expect:
  - {after: bumper, then: "in_state('GoBack')", within: dt}
  - {after: "entered('Rotate')", then: "left('Rotate')", within: pi / ANGULAR_SPEED + 2 * dt}
  - {after: "left('GoBack')", then: "in_state('Rotate')", within: 0}
  - {always: "v >= 0 or in_state('GoBack')"}
  - {always: abs(w) <= ANGULAR_SPEED + FORWARD_SPEED / INITIAL_RADIUS_SPIRAL}
  - {never: "in_state('Rotate') and v != 0"}
  - {never: x < 0 or y < 0}
  - {eventually: "in_state('MoveInSpiral')"}
  - {eventually: bumps >= 1000}
  - {at: 1, expect: distance >= 0}
"""


def _spec_file(steps: int, coverage: bool = False) -> str:
    folder = Path(tempfile.mkdtemp(prefix="roombactl-bench-"))
    path = folder / "bench.spec.yaml"
    duration = steps / 60
    ten = TEN.replace("expect: distance >= 0", "expect: coverage >= 0") if coverage else TEN
    path.write_text(
        f"behavior: {ROOT / FSM_FILE}\nduration: {duration!r}\n" + ten, encoding="utf-8"
    )
    return str(path)


def runs(steps: int, seed: int = 0, coverage: bool = False):
    """(bare, checked): callables doing one timed run each: (CPU seconds of the thread,
    what the run did: its steps and state entries, equal for both when they did the same work).
    With ``coverage``, both track floor coverage (1 cm cells) as a default `run` does,
    and the tenth expectation reads it."""
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.api import prepare
    from roombactl.sim.coverage import tracker_for
    from roombactl.sim.runner import simulate
    from roombactl.sim.specs.runner import plan, run_task
    from roombactl.sim.specs.validate import load_spec

    prepared = prepare(str(ROOT / FSM_FILE))
    spec = load_spec(_spec_file(steps, coverage))
    assert len(spec.expectations) == 10
    (task,) = plan([spec], full=True)

    def bare() -> float:
        started = time.thread_time()
        compiled = compile_behavior(prepared.behavior)  # as every run does (api.run too)
        tracker = tracker_for(prepared) if coverage else None
        behavior = prepared.behavior
        result = simulate(
            compiled,
            prepared.world,
            behavior.robot,
            steps=steps,
            seed=seed,
            hook=tracker,
            record_poses=coverage,
        )
        if tracker is not None:
            tracker.attach(result)
        return time.thread_time() - started, (result.steps, tuple(result.entries))

    def checked() -> float:
        started = time.thread_time()
        record = run_task(task)  # validation is cached: this is compile + run + outcomes
        assert record.steps == steps
        return time.thread_time() - started, (record.steps, tuple(record.entries))

    return bare, checked


def in_process(opts) -> list:
    from harness import Case

    cases = []
    for coverage in (False, True):
        bare, checked = runs(opts.steps, opts.seed, coverage)
        suffix = " + coverage" if coverage else ""
        cases += [
            Case("in one process", BARE_LABEL + suffix, lambda b=bare: b()[1], opts.steps),
            Case(
                "in one process",
                CHECKED_LABEL + suffix,
                lambda c=checked: c()[1],
                opts.steps,
                BARE_LABEL + suffix,
                ratio_target=RATIO_TARGET,
            ),
        ]
    return cases


def main(argv: list[str]) -> int:
    import argparse
    import statistics

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=36_000)
    parser.add_argument("--repeat", type=int, default=15)
    args = parser.parse_args(argv)
    for coverage in (False, True):
        bare, checked = runs(args.steps, coverage=coverage)
        bare(), checked()  # warm up
        times: dict[str, list[float]] = {"bare": [], "checked": []}
        for _ in range(args.repeat):  # interleaved: a noisy neighbour hits both alike
            times["bare"].append(bare()[0])
            times["checked"].append(checked()[0])
        print("with coverage (1 cm cells), as `roombactl run` does" if coverage else "no coverage")
        for name, values in times.items():
            per = [1e6 * v / args.steps for v in values]
            quartiles = statistics.quantiles(per, n=4)
            print(
                f"  {name:8} median {statistics.median(per):.3f} µs/step "
                f"(quartiles {quartiles[0]:.3f}-{quartiles[2]:.3f}, min {min(per):.3f})"
            )
        b, c = statistics.median(times["bare"]), statistics.median(times["checked"])
        best = min(times["checked"]) / min(times["bare"])
        print(
            f"  checked / bare = {c / b:.3f} by medians, {best:.3f} by minima "
            f"(target <= {RATIO_TARGET}), {args.steps:,} steps"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
