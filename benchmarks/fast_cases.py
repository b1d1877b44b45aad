"""Rows of the compiled fast path (``--engine fast``, numba): against the CPython engine
in one process (target: at least 15x, lab FSM and roomba-bt in furnished-lab), coverage
on and off (target: coverage adds at most 30 %: in one long run, and in compare's unit of
work, a chunk of 600 s runs, where it costs most), and whole commands: compare over 1,000
seeds x 600 s (targets 5 s and 15 s; ``--compare-seeds`` changes the count, and drops
the targets) and sweep. Rows skip themselves without numba.

Every timed run is a second run: bench.py runs each case once untimed first, which also
fills the on-disk cache of compiled loops.
"""

from __future__ import annotations

import importlib.util
import subprocess
from collections.abc import Callable

from harness import ROOT, Case, Options, process, roombactl, shell

ENGINE_FSM_LABEL = "engine: fsm.yaml"  # bench.py's row (CPython)
FAST_FSM_LABEL = "fast: fsm.yaml"
PY_ROOMBA_LABEL = "engine: roomba-bt.yaml (furnished-lab)"
FAST_ROOMBA_LABEL = "fast: roomba-bt.yaml (furnished-lab)"
FAST_COVERAGE_LABEL = "fast: fsm.yaml + coverage (1 cm cells)"
FAST_ROOMBA_COVERAGE_LABEL = "fast: roomba-bt.yaml (furnished-lab) + coverage"
CHUNK_SEEDS = 100  # runs of 600 s in the chunk rows
FAST_CHUNK_LABEL = f"fast: fsm.yaml, {CHUNK_SEEDS} runs of 600 s (as compare)"
FAST_CHUNK_COVERAGE_LABEL = f"fast: fsm.yaml, {CHUNK_SEEDS} runs of 600 s + coverage"


def _no_numba() -> str | None:
    return None if importlib.util.find_spec("numba") else "numba not installed ([fast] extra)"


def _engine(path: str, world: str | None, engine: str, opts: Options, **kw) -> Callable:
    from roombactl.sim.api import prepare, run

    prepared = prepare(str(ROOT / path), world=world)
    duration = opts.steps * prepared.behavior.dt

    def go() -> object:
        result = run(prepared, duration=duration, seed=opts.seed, engine=engine, **kw)
        assert result.steps == opts.steps
        return result.final_pose

    return go


def _chunk(path: str, covered: bool) -> Callable:
    """compare's unit of work: CHUNK_SEEDS runs of 600 s on one compiled loop, with run
    faults, and coverage (1 cm cells, checkpoints 60, 300 and 600 s) or none. Early in a
    run most seconds reach floor not yet done, so coverage costs more a step here than
    in one long run."""
    from roombactl.sim.api import prepare
    from roombactl.sim.fastpath import engine

    prepared = prepare(str(ROOT / path))
    seeds = list(range(CHUNK_SEEDS))
    kw = {"cell": 0.01, "checkpoints": (60.0, 300.0, 600.0)} if covered else {}

    def go() -> object:
        results = engine.run_chunk(prepared, seeds, duration=600.0, diagnostics=True, **kw)
        return results[-1].final_pose

    return go


def in_process(opts: Options) -> list[Case]:
    section = "compiled fast path, in one process"
    skip = _no_numba()

    def fast(path, world, **kw):
        return (lambda: None) if skip else _engine(path, world, "fast", opts, **kw)

    roomba = "behaviors/roomba-bt.yaml"
    return [
        Case(
            section,
            FAST_FSM_LABEL,
            fast("behaviors/fsm.yaml", None),
            opts.steps,
            ENGINE_FSM_LABEL,
            skip=skip,
            speedup_target=15,
        ),
        Case(
            section,
            FAST_COVERAGE_LABEL,
            fast("behaviors/fsm.yaml", None, coverage=True),
            opts.steps,
            FAST_FSM_LABEL,
            ratio_target=1.3,
            skip=skip,
        ),
        Case(
            section, PY_ROOMBA_LABEL, _engine(roomba, "furnished-lab", "python", opts), opts.steps
        ),
        Case(
            section,
            FAST_ROOMBA_LABEL,
            fast(roomba, "furnished-lab"),
            opts.steps,
            PY_ROOMBA_LABEL,
            skip=skip,
            speedup_target=15,
        ),
        Case(
            section,
            FAST_ROOMBA_COVERAGE_LABEL,
            fast(roomba, "furnished-lab", coverage=True),
            opts.steps,
            FAST_ROOMBA_LABEL,
            ratio_target=1.3,
            skip=skip,
        ),
        *(
            Case(
                section,
                FAST_CHUNK_COVERAGE_LABEL if covered else FAST_CHUNK_LABEL,
                (lambda: None) if skip else _chunk("behaviors/fsm.yaml", covered),
                CHUNK_SEEDS * 36_000,
                FAST_CHUNK_LABEL if covered else None,
                ratio_target=1.3 if covered else None,
                skip=skip,
            )
            for covered in (False, True)
        ),
    ]


def _has_command(name: str) -> bool:
    done = subprocess.run(
        [*roombactl(), name, "--help"], cwd=ROOT, capture_output=True, check=False
    )
    return done.returncode == 0


def whole_process(opts: Options) -> list[Case]:
    if not opts.process:
        return []
    skip = _no_numba()
    n = opts.compare_seeds
    seeds = f"0-{n - 1}"
    section = f"compare and sweep, whole command ({n:,} seeds x 600 s)"
    # As a user types them: --engine auto (the default) picks the compiled loop here.
    rows = [
        ("compare fsm.yaml", ["compare", "behaviors/fsm.yaml"], 5.0),
        (
            "compare roomba-bt.yaml (furnished-lab)",
            ["compare", "behaviors/roomba-bt.yaml", "--world", "furnished-lab"],
            15.0,
        ),
        (
            "compare fsm.yaml --no-coverage",
            ["compare", "behaviors/fsm.yaml", "--no-coverage"],
            None,
        ),
    ]
    cases = []
    for label, args, target in rows:
        argv = [*roombactl(), *args, "--seeds", seeds, "--duration", "600"]
        cases.append(
            Case(
                section,
                label,
                process(argv),
                seconds_target=target if n == 1000 and target else None,
                skip=skip,
                command=shell(argv),
            )
        )
    sweep = [
        *roombactl(),
        "sweep",
        "behaviors/fsm.yaml",
        "--vary",
        "FORWARD_SPEED=0.3:0.5:5",
        "--seeds",
        f"0-{max(1, n // 5) - 1}",
        "--duration",
        "600",
    ]
    no_sweep = None if _has_command("sweep") else "no `roombactl sweep` command here"
    cases.append(
        Case(
            section,
            f"sweep fsm.yaml (5 values x {max(1, n // 5)} seeds)",
            process(sweep),
            skip=no_sweep or skip,
            command=shell(sweep),
        )
    )
    return cases
