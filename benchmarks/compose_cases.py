"""Benchmark rows for composition (issue 10): the lab FSM run directly, against the same
file included as the only leaf of a one-leaf tree (`tree: {fsm: fsm.yaml}`). Composition
happens at validation, and the machine's code is spliced into the tree's tick, so the two
should cost the same per step, and end on the same pose ("same")."""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

from harness import Case, Options

ROOT = Path(__file__).resolve().parent.parent
DIRECT_LABEL = "engine: fsm.yaml, run directly (compose baseline)"
LEAF = "kind: bt\nname: lab-fsm-as-a-leaf\ntree: {fsm: fsm.yaml, name: lab}\n"


def _engine(path: Path, opts: Options, engine: str = "python") -> Callable[[], object]:
    from roombactl.sim.api import prepare, run

    prepared = prepare(str(path))  # validation (and composition) is not timed
    duration = opts.steps * prepared.behavior.dt
    run(prepared, duration=prepared.behavior.dt, seed=opts.seed, engine=engine)  # imports

    def go() -> object:
        result = run(prepared, duration=duration, seed=opts.seed, engine=engine)
        assert result.steps == opts.steps
        return result.final_pose

    return go


def in_process(opts: Options) -> list[Case]:
    folder = Path(tempfile.mkdtemp(prefix="roombactl-bench-"))
    shutil.copy(ROOT / "behaviors" / "fsm.yaml", folder / "fsm.yaml")
    leaf = folder / "leaf.yaml"
    leaf.write_text(LEAF, encoding="utf-8")
    section = "composition, in one process"
    return [
        Case(section, DIRECT_LABEL, _engine(folder / "fsm.yaml", opts), opts.steps),
        Case(
            section,
            "engine: fsm.yaml as the leaf of a one-leaf tree",
            _engine(leaf, opts),
            opts.steps,
            DIRECT_LABEL,
            ratio_target=1.25,
        ),
    ]
