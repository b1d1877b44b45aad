"""Benchmark rows for worlds (issue 5): steps/s in the furnished lab (20 obstacles) and the
apartment beside the empty lab room, for the lab FSM (the inline lab wall rule in the
empty room, the grid broad phase elsewhere) and for the Roomba-style tree, which reads
the side bumpers and the wall sensor and so takes the generic path even in the lab.
The issue's aim: at most 2x the empty room's cost with 20 obstacles."""

from __future__ import annotations

from collections.abc import Callable

from harness import ROOT, Case, Options

ENGINE_FSM_LABEL = "engine: fsm.yaml"  # bench.py's row (the empty lab room)
ROOMBA_FILE = "behaviors/roomba-bt.yaml"
ROOMBA_LAB_LABEL = "engine: roomba-bt.yaml (lab)"


def _engine(path: str, world: str, opts: Options) -> Callable[[], object]:
    from roombactl.sim.api import prepare, run

    prepared = prepare(str(ROOT / path), world=world)  # validation and the grid: not timed
    duration = opts.steps * prepared.behavior.dt
    run(prepared, duration=prepared.behavior.dt, seed=opts.seed)  # builds the broad phase

    def go() -> object:
        result = run(prepared, duration=duration, seed=opts.seed)
        assert result.steps == opts.steps
        return None  # another world is other work: no "same pose" check against the lab

    return go


def in_process(opts: Options) -> list[Case]:
    section = "worlds, in one process"
    cases = [
        Case(
            section,
            f"engine: fsm.yaml in {world}",
            _engine("behaviors/fsm.yaml", world, opts),
            opts.steps,
            ENGINE_FSM_LABEL,
            ratio_target=2.0 if world == "furnished-lab" else None,
        )
        for world in ("furnished-lab", "apartment")
    ]
    cases.append(Case(section, ROOMBA_LAB_LABEL, _engine(ROOMBA_FILE, "lab", opts), opts.steps))
    cases += [
        Case(
            section,
            f"engine: roomba-bt.yaml in {world}",
            _engine(ROOMBA_FILE, world, opts),
            opts.steps,
            ROOMBA_LAB_LABEL,
            ratio_target=2.0 if world == "furnished-lab" else None,
        )
        for world in ("furnished-lab", "apartment")
    ]
    return cases
