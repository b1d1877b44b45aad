"""The shipped behavior tree built with py_trees (``memory=True`` composites), on the same
simulator as the hand-written baselines. Optional: ``available()`` says whether py_trees
can be imported (``pip install .[bench]``).

The leaves share one small ``Robot`` object (bumper in, command out) instead of a
blackboard, which is the cheapest way py_trees allows: the measured cost is the tree's.
"""

from __future__ import annotations

import math
import random

from handwritten import (
    ANGULAR_SPEED,
    BACKWARD_SPEED,
    DT,
    FORWARD_SPEED,
    GO_BACK_TIME,
    INITIAL_RADIUS_SPIRAL,
    MOVE_FORWARD_TIME,
    MOVE_IN_SPIRAL_TIME,
    SPIRAL_FACTOR,
    sim_step,
)


def available() -> str | None:
    """None if py_trees is importable, else why not."""
    try:
        import py_trees  # noqa: F401
    except ImportError as exc:
        return f"py_trees not importable ({exc}); pip install '.[bench]'"
    return None


class Robot:
    __slots__ = ("bumper", "rng", "v", "w")

    def __init__(self, seed: int) -> None:
        self.bumper = False
        self.v = self.w = 0.0
        self.rng = random.Random(seed)


def build_tree(robot: Robot):
    from py_trees.behaviour import Behaviour
    from py_trees.common import Status
    from py_trees.composites import Selector, Sequence

    running, success, failure = Status.RUNNING, Status.SUCCESS, Status.FAILURE

    class Leaf(Behaviour):
        """On entry: t = 0 and the entry command, if any. Each tick: failure condition,
        success condition, else drive (if it drives while running), t += dt, RUNNING."""

        def initialise(self) -> None:
            self.t = 0.0
            self.enter()

        def enter(self) -> None:
            pass

        def failed(self) -> bool:
            return False

        def succeeded(self) -> bool:
            return False

        def drive(self) -> None:
            pass

        def update(self) -> Status:
            if self.failed():
                return failure
            if self.succeeded():
                return success
            self.drive()
            self.t += DT
            return running

    class MoveForward(Leaf):
        def failed(self):
            return robot.bumper

        def succeeded(self):
            return self.t > MOVE_FORWARD_TIME

        def enter(self):
            robot.v, robot.w = FORWARD_SPEED, 0.0

    class MoveInSpiral(Leaf):
        def failed(self):
            return robot.bumper

        def succeeded(self):
            return self.t > MOVE_IN_SPIRAL_TIME

        def drive(self):
            robot.v = FORWARD_SPEED
            robot.w = FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * self.t)

    class GoBack(Leaf):
        def succeeded(self):
            return self.t > GO_BACK_TIME

        def enter(self):
            robot.v, robot.w = BACKWARD_SPEED, 0.0

    class Rotate(Leaf):
        def enter(self):
            limit = math.pi / ANGULAR_SPEED
            self.turn_time = robot.rng.uniform(-limit, limit)
            robot.v, robot.w = 0.0, ANGULAR_SPEED

        def succeeded(self):
            return self.t > self.turn_time

    node1 = Sequence(
        "node1", memory=True, children=[MoveForward("MoveForward"), MoveInSpiral("MoveInSpiral")]
    )
    node2 = Sequence("node2", memory=True, children=[GoBack("GoBack"), Rotate("Rotate")])
    return Selector("root", memory=True, children=[node1, node2])


def run_bt(steps: int, seed: int = 0) -> tuple[float, float, float, int]:
    robot = Robot(seed)
    tick = build_tree(robot).tick_once
    x, y, theta = 3.2, 2.4, 0.0
    bumper = False
    bumps = 0
    for _ in range(steps):
        robot.bumper = bumper
        tick()
        # One call per step is noise next to a py_trees tick (a few percent at most).
        x, y, theta, hit = sim_step(x, y, theta, robot.v, robot.w)
        if hit and not bumper:
            bumps += 1
        bumper = hit
    return x, y, theta, bumps
