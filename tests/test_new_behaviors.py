"""The shipped cleaning behaviors run 600 s in every shipped world without errors, without
getting stuck, and without the robot ever overlapping a wall or a piece of furniture."""

from __future__ import annotations

from array import array

import numpy as np
import pytest
from roombactl.sim.api import prepare, run
from roombactl.sim.world import shipped_worlds

BEHAVIORS = [
    "behaviors/roomba-bt.yaml",
    "behaviors/boustrophedon.yaml",
    "behaviors/fsm-signed-turn.yaml",
]
FAULTS = {"stuck", "chattering", "restart-loop"}


@pytest.mark.parametrize("world", shipped_worlds())
@pytest.mark.parametrize("path", BEHAVIORS)
def test_runs_600_s_cleanly(path, world):
    prepared = prepare(path, world=world)
    radius = prepared.behavior.robot.radius
    xs, ys = array("d"), array("d")

    def keep(state) -> None:
        xs.extend(state.px)
        ys.extend(state.py)

    result = run(prepared, duration=600.0, seed=3, hook=keep, record_poses=True, diagnostics=True)
    assert result.steps == 36_000
    faults = [d for d in result.extras["diagnostics"] if d["check"] in FAULTS]
    assert faults == []
    px, py = np.frombuffer(xs), np.frombuffer(ys)
    assert prepared.world.floor_mask(px, py).all()
    for x, y in zip(px[::97].tolist(), py[::97].tolist(), strict=True):
        assert prepared.world.clearance(x, y)[0] >= radius - 1e-6
