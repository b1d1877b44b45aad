"""Generate (and time) a big FSM: N states in a ring, each with a bumper transition and a
timer transition, so that every state is reachable and the run visits many of them.

    python benchmarks/big_fsm.py 5000 > /tmp/big.yaml    # write the file
    python benchmarks/big_fsm.py 5000 --time             # validate/compile/tick
    python benchmarks/big_fsm.py 5000 --process          # `roombactl validate`

The timings are wall clock on whatever machine runs it: noisy on a shared machine, so
they are reported as the median of several repeats.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import textwrap
import time


def big_fsm_text(states: int, transitions: int = 2) -> str:
    """A valid FSM of ``states`` states; state i goes to i+1 after 0.05 s (a ring), and
    to a pseudo-random state on a bump. ``transitions`` >= 2 adds never-true ones."""
    lines = [
        "kind: fsm",
        f"name: big-fsm-{states}",
        "constants:",
        "  STEP: 0.05",
        "  SPEED: 0.3",
        "initial: S0",
        "states:",
    ]
    for i in range(states):
        lines.append(f"  S{i}:")
        lines.append(f"    drive: {{linear: SPEED, angular: {(i % 7) / 10}}}")
        lines.append("    transitions:")
        lines.append(f"      - {{when: bumper, to: S{(i * 7919 + 13) % states}}}")
        for extra in range(transitions - 2):
            lines.append(f"      - {{when: t > 1000 + {extra}, to: S{(i + extra) % states}}}")
        lines.append(f"      - {{when: t > STEP, to: S{(i + 1) % states}}}")
    return "\n".join(lines) + "\n"


def _median(fn, repeats: int) -> tuple[float, float, float, float]:
    """(median wall s, min wall, max wall, median CPU s): on a shared machine the CPU time
    of this process is the steadier figure."""
    walls, cpus = [], []
    for _ in range(repeats):
        started, cpu = time.perf_counter(), time.process_time()
        fn()
        walls.append(time.perf_counter() - started)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), min(walls), max(walls), statistics.median(cpus)


def per_tick_seconds(behavior, steps: int = 20_000, repeats: int = 5) -> float:
    """Median seconds per tick of the behavior's whole simulated step in the lab."""
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.runner import simulate
    from roombactl.sim.world import LAB

    compiled = compile_behavior(behavior)
    walls = [
        simulate(compiled, LAB, behavior.robot, steps=steps, seed=0).wall_time
        for _ in range(repeats)
    ]
    return statistics.median(walls) / steps


def cases(opts) -> list:
    """Rows for benchmarks/bench.py (list ``big_fsm.cases`` in its CASE_PROVIDERS): validate
    a 5,000-state FSM (target <= 2 s). The per-step row needs the loop's own time without
    code generation and compile (``RunResult.wall_time``): see ``per_tick_seconds``."""
    from harness import Case
    from roombactl.engine.validate import validate_text

    big = big_fsm_text(5000)
    section = "big behaviors (benchmarks/big_fsm.py)"
    return [
        Case(section, "5,000-state FSM: validate", lambda: validate_text(big), seconds_target=2.0)
    ]


def process_seconds(text: str, repeats: int) -> list[float]:
    """Wall seconds of whole `roombactl validate FILE` processes, as a user runs it: with
    bytecode caches (PYTHONDONTWRITEBYTECODE unset; one warm-up run writes them)."""
    import os
    import subprocess
    import tempfile
    from pathlib import Path

    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "big.yaml"
        path.write_text(text, encoding="utf-8")
        command = [sys.executable, "-m", "roombactl", "validate", str(path)]
        walls = []
        for _ in range(repeats + 1):
            started = time.perf_counter()
            subprocess.run(command, env=env, check=True, capture_output=True)
            walls.append(time.perf_counter() - started)
    return walls[1:]


def main(argv: list[str] | None = None) -> int:
    head, _, rest = __doc__.partition("\n\n")
    examples, _, _ = rest.partition("\n\n")
    parser = argparse.ArgumentParser(
        description=textwrap.fill(" ".join(head.split()), 88),
        epilog="examples:\n" + examples,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument(
        "states", type=int, nargs="?", default=5000, help="states in the ring (default 5000)"
    )
    parser.add_argument(
        "--transitions", type=int, default=2, help="transitions a state (at least 2; default 2)"
    )
    parser.add_argument("--time", action="store_true", help="time validate, compile, tick")
    parser.add_argument("--process", action="store_true", help="time `roombactl validate`")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats (default 3)")
    args = parser.parse_args(argv)
    if args.states < 1 or args.transitions < 2 or args.repeats < 1:
        parser.error("states and --repeats must be at least 1, --transitions at least 2")
    text = big_fsm_text(args.states, args.transitions)
    if args.process:
        walls = process_seconds(text, args.repeats)
        print(
            f"roombactl validate, {args.states} states, whole process: median "
            f"{statistics.median(walls):.3f} s (min {min(walls):.3f}, max {max(walls):.3f})"
        )
        return 0
    if not args.time:
        sys.stdout.write(text)
        return 0
    from roombactl.engine.compile import compile_behavior
    from roombactl.engine.validate import validate_text

    behavior = validate_text(text, "big.yaml")
    med, lo, hi, cpu = _median(lambda: validate_text(text, "big.yaml"), args.repeats)
    print(
        f"validate {args.states} states: median {med:.3f} s "
        f"(min {lo:.3f}, max {hi:.3f}; CPU {cpu:.3f} s)"
    )
    med, lo, hi, cpu = _median(lambda: compile_behavior(behavior), args.repeats)
    print(f"compile: median {med:.3f} s (min {lo:.3f}, max {hi:.3f}; CPU {cpu:.3f} s)")
    lab = validate_text(big_fsm_text(4), "four.yaml")
    big_tick, small_tick = per_tick_seconds(behavior), per_tick_seconds(lab)
    print(
        f"per tick: {args.states} states {big_tick * 1e9:.0f} ns, 4 states "
        f"{small_tick * 1e9:.0f} ns, ratio {big_tick / small_tick:.2f}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
