"""`parallel` against py_trees' own Parallel, tick for tick: `policy: all` is
`SuccessOnAll(synchronise=True)` (both keep a finished child's success until the parallel
finishes), `policy: one` is `SuccessOnOne()`. Random trees of parallels, memory sequences
and selectors over scripted leaves. Runs when py_trees is installed (the bench extra)."""

from __future__ import annotations

import random

import pytest
import yaml
from roombactl.engine.runtime import Controller
from roombactl.engine.validate import validate_text

py_trees = pytest.importorskip("py_trees")
Status = py_trees.common.Status

DT = 0.1
STEPS = 30


class Clock:
    k = 0


class Scripted(py_trees.behaviour.Behaviour):
    """RUNNING for ``runs`` ticks after it is (re)initialised, then ``outcome``."""

    def __init__(self, name: str, runs: int, outcome: Status) -> None:
        super().__init__(name)
        self.runs, self.outcome, self.count = runs, outcome, 0

    def initialise(self) -> None:
        self.count = 0

    def update(self) -> Status:
        if self.count >= self.runs:
            return self.outcome
        self.count += 1
        return Status.RUNNING


class ScriptedCondition(py_trees.behaviour.Behaviour):
    def __init__(self, name: str, clock: Clock, true_at: set[int]) -> None:
        super().__init__(name)
        self.clock, self.true_at = clock, true_at

    def update(self) -> Status:
        return Status.SUCCESS if self.clock.k in self.true_at else Status.FAILURE


class _Gen:
    def __init__(self, rng: random.Random, clock: Clock) -> None:
        self.rng, self.clock, self.count = rng, clock, 0

    def name(self, prefix: str) -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def leaf(self):
        rng, name = self.rng, self.name("L")
        if rng.random() < 0.3:
            true_at = {k for k in range(STEPS) if rng.random() < 0.5}
            text = " or ".join(
                f"(time > {(k - 0.5) * DT!r} and time < {(k + 0.5) * DT!r})"
                for k in sorted(true_at)
            )
            spec = {"type": "condition", "name": name, "when": text or "false"}
            return spec, ScriptedCondition(name, self.clock, true_at)
        runs, success = rng.randint(0, 4), rng.random() < 0.6
        key = "success" if success else "failure"
        spec = {"type": "action", "name": name, key: f"t > {(runs - 0.5) * DT!r}"}
        return spec, Scripted(name, runs, Status.SUCCESS if success else Status.FAILURE)

    def node(self, depth: int):
        rng = self.rng
        if depth == 0 or rng.random() < 0.3:
            return self.leaf()
        kids = [self.node(depth - 1) for _ in range(rng.randint(1, 4))]
        specs = [s for s, _ in kids]
        twins = [t for _, t in kids]
        name = self.name("N")
        kind = rng.choice(["parallel", "parallel", "sequence", "selector"])
        if kind == "parallel":
            policy = rng.choice(["all", "one"])
            twin_policy = (
                py_trees.common.ParallelPolicy.SuccessOnAll(synchronise=True)
                if policy == "all"
                else py_trees.common.ParallelPolicy.SuccessOnOne()
            )
            spec = {"type": "parallel", "name": name, "policy": policy, "children": specs}
            return spec, py_trees.composites.Parallel(name, twin_policy, twins)
        cls = py_trees.composites.Sequence if kind == "sequence" else py_trees.composites.Selector
        spec = {"type": kind, "name": name, "children": specs}
        return spec, cls(name, memory=True, children=twins)


class _Robot:
    bumper, x, y, theta = False, 0.0, 0.0, 0.0

    def set_velocity(self, linear, angular):
        pass


@pytest.mark.parametrize("seed", range(150))
def test_parallel_matches_py_trees_tick_for_tick(seed):
    clock = Clock()
    spec, twin = _Gen(random.Random(seed), clock).node(3)
    doc = {"kind": "bt", "name": "t", "sim": {"dt": DT}, "tree": spec}
    controller = Controller(validate_text(yaml.safe_dump(doc, sort_keys=False)))
    robot = _Robot()
    ours, theirs = [], []
    for k in range(STEPS):
        clock.k = k
        controller.tick(robot, k * DT)
        ours.append(controller.status)
        twin.tick_once()
        theirs.append(twin.status.name)
    assert ours == theirs
