"""An independent reference of the CT-213 Lab 1 Roomba, for the golden tests.

Written the way the lab's own Python framework is: a ``Roomba`` agent with
``set_velocity`` / ``get_bumper_state``, a ``Simulation`` that moves it and applies the
walls, one ``State`` class per FSM state with ``check_transition`` / ``execute``, and
behavior-tree node classes with ``enter`` / ``execute``. It uses nothing from ``engine/``
or ``sim/``: the semantics come straight from issue 2, and the arithmetic is written in
the literal order the issue states, so that the engine must match it bit for bit.

``fsm_rows(seed, steps)`` and ``bt_rows(seed, steps, root=...)`` return one row per step,
``(step, t, x, y, theta, v, w, bumper, active)`` with the meaning of
``sim.api.trace_records``: t = k*dt, the pose at the start of step k, the clamped command
applied during step k, the bumper the behavior saw, and the state (FSM) or the tree path
of the leaf ticked last (BT).
"""

from __future__ import annotations

import math
import random
from enum import Enum

# Simulation parameters of the lab (issue 2, "Robot, world and sim sections").
SAMPLE_TIME = 1.0 / 60.0
ROOM_WIDTH = 6.4
ROOM_HEIGHT = 4.8
ROOMBA_RADIUS = 0.17
MAX_LINEAR_SPEED = 1.0
MAX_ANGULAR_SPEED = 2.0
START = (3.2, 2.4, 0.0)

# Behavior constants (behaviors/fsm.yaml and behaviors/bt.yaml).
MOVE_FORWARD_TIME = 3.0
MOVE_IN_SPIRAL_TIME = 20.0
GO_BACK_TIME = 0.5
FORWARD_SPEED = 0.5
BACKWARD_SPEED = -0.1
INITIAL_RADIUS_SPIRAL = 0.2
SPIRAL_FACTOR = 0.05
ANGULAR_SPEED = 0.5


def clamp(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


# -- the simulator ---------------------------------------------------------------------------
class Roomba:
    """The agent: a pose, a velocity command (clamped when set) and a bumper."""

    def __init__(self, rng: random.Random) -> None:
        self.x, self.y, self.theta = START
        self.linear_speed = 0.0
        self.angular_speed = 0.0
        self.bumper_state = False  # false until the first wall contact
        self.rng = rng  # the run's one random source; behaviors draw from it

    def set_velocity(self, linear_speed: float, angular_speed: float) -> None:
        self.linear_speed = clamp(linear_speed, -MAX_LINEAR_SPEED, MAX_LINEAR_SPEED)
        self.angular_speed = clamp(angular_speed, -MAX_ANGULAR_SPEED, MAX_ANGULAR_SPEED)

    def get_bumper_state(self) -> bool:
        return self.bumper_state

    def move(self) -> None:
        """Unicycle kinematics, exact arc integration, literally as issue 2 writes it."""
        v, w, dt = self.linear_speed, self.angular_speed, SAMPLE_TIME
        if abs(w) < 1e-3:
            self.x += v * dt * math.cos(self.theta + w * dt / 2)
            self.y += v * dt * math.sin(self.theta + w * dt / 2)
        else:
            self.x += (2 * v / w) * math.cos(self.theta + w * dt / 2) * math.sin(w * dt / 2)
            self.y += (2 * v / w) * math.sin(self.theta + w * dt / 2) * math.sin(w * dt / 2)
        self.theta += w * dt


class Simulation:
    """Step k: the behavior ticks (reading the bumper of step k-1), the robot moves by dt,
    then the walls clamp the position and set the bumper."""

    def __init__(self, behavior, seed: int) -> None:
        self.roomba = Roomba(random.Random(seed))
        self.behavior = behavior
        self.behavior.start(self.roomba)
        self.rows: list[tuple] = []

    def check_collision(self) -> None:
        """Each wall the bounding circle touches or crosses clamps the position onto it;
        any of them presses the bumper. Heading and command are left alone."""
        roomba, r = self.roomba, ROOMBA_RADIUS
        bumper = False
        if roomba.x - r <= 0:
            roomba.x = r
            bumper = True
        if roomba.x + r >= ROOM_WIDTH:
            roomba.x = ROOM_WIDTH - r
            bumper = True
        if roomba.y - r <= 0:
            roomba.y = r
            bumper = True
        if roomba.y + r >= ROOM_HEIGHT:
            roomba.y = ROOM_HEIGHT - r
            bumper = True
        roomba.bumper_state = bumper

    def step(self, k: int) -> None:
        roomba = self.roomba
        x, y, theta = roomba.x, roomba.y, roomba.theta
        bumper = roomba.get_bumper_state()
        self.behavior.update(roomba)
        active = self.behavior.active_name()
        v, w = roomba.linear_speed, roomba.angular_speed
        self.rows.append((k, k * SAMPLE_TIME, x, y, theta, v, w, bumper, active))
        roomba.move()
        self.check_collision()

    def run(self, steps: int) -> list[tuple]:
        for k in range(steps):
            self.step(k)
        return self.rows


# -- the finite state machine ----------------------------------------------------------------
class State:
    """A state: ``enter`` resets its timer (and draws what it needs), ``check_transition``
    returns the state to change to (or None), ``execute`` drives and advances the timer."""

    name = ""

    def __init__(self) -> None:
        self.time = 0.0

    def enter(self, agent: Roomba) -> None:
        self.time = 0.0

    def check_transition(self, agent: Roomba) -> State | None:
        return None

    def execute(self, agent: Roomba) -> None:
        self.time += SAMPLE_TIME


class MoveForwardState(State):
    name = "MoveForward"

    def check_transition(self, agent):
        if agent.get_bumper_state():
            return GoBackState()
        if self.time > MOVE_FORWARD_TIME:
            return MoveInSpiralState()
        return None

    def execute(self, agent):
        agent.set_velocity(FORWARD_SPEED, 0.0)
        self.time += SAMPLE_TIME


class MoveInSpiralState(State):
    name = "MoveInSpiral"

    def check_transition(self, agent):
        if agent.get_bumper_state():
            return GoBackState()
        if self.time > MOVE_IN_SPIRAL_TIME:
            return MoveForwardState()
        return None

    def execute(self, agent):
        angular = FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * self.time)
        agent.set_velocity(FORWARD_SPEED, angular)
        self.time += SAMPLE_TIME


class GoBackState(State):
    name = "GoBack"

    def check_transition(self, agent):
        if self.time > GO_BACK_TIME:
            return RotateState()
        return None

    def execute(self, agent):
        agent.set_velocity(BACKWARD_SPEED, 0.0)
        self.time += SAMPLE_TIME


class RotateState(State):
    name = "Rotate"

    def enter(self, agent):
        self.time = 0.0
        self.turn_time = agent.rng.uniform(-math.pi / ANGULAR_SPEED, math.pi / ANGULAR_SPEED)

    def check_transition(self, agent):
        if self.time > self.turn_time:
            return MoveForwardState()
        return None

    def execute(self, agent):
        agent.set_velocity(0.0, ANGULAR_SPEED)
        self.time += SAMPLE_TIME


class FiniteStateMachine:
    """Per tick: the first transition that holds fires (the target is entered), then the
    current state executes. At most one transition per tick."""

    def __init__(self, state: State) -> None:
        self.state = state

    def start(self, agent: Roomba) -> None:
        self.state.enter(agent)

    def change_state(self, state: State, agent: Roomba) -> None:
        self.state = state
        state.enter(agent)

    def update(self, agent: Roomba) -> None:
        target = self.state.check_transition(agent)
        if target is not None:
            self.change_state(target, agent)
        self.state.execute(agent)

    def active_name(self) -> str:
        return self.state.name


# -- the behavior tree -----------------------------------------------------------------------
class ExecutionStatus(Enum):
    SUCCESS = 0
    FAILURE = 1
    RUNNING = 2


class TreeNode:
    def __init__(self, node_name: str) -> None:
        self.node_name = node_name
        self.parent: TreeNode | None = None

    @property
    def path(self) -> str:
        if self.parent is None:
            return self.node_name
        return f"{self.parent.path}/{self.node_name}"

    def enter(self, agent: Roomba) -> None:
        pass

    def execute(self, agent: Roomba) -> ExecutionStatus:
        raise NotImplementedError


class CompositeNode(TreeNode):
    """Resumes its running child; a child that finishes with ``go_on`` hands over to the
    next child within the same tick; a finished composite forgets its position."""

    go_on = ExecutionStatus.SUCCESS

    def __init__(self, node_name: str) -> None:
        super().__init__(node_name)
        self.children: list[TreeNode] = []
        self.running_child: int | None = None

    def add_child(self, child: TreeNode) -> None:
        child.parent = self
        self.children.append(child)

    def enter(self, agent):
        self.running_child = None

    def execute(self, agent):
        if self.running_child is None:
            self.running_child = 0
            self.children[0].enter(agent)
        while True:
            status = self.children[self.running_child].execute(agent)
            if status == ExecutionStatus.RUNNING:
                return status
            if status != self.go_on:
                self.running_child = None
                return status
            self.running_child += 1
            if self.running_child == len(self.children):
                self.running_child = None
                return status
            self.children[self.running_child].enter(agent)


class SequenceNode(CompositeNode):
    go_on = ExecutionStatus.SUCCESS


class SelectorNode(CompositeNode):
    go_on = ExecutionStatus.FAILURE


class LeafNode(TreeNode):
    """A leaf's tick: failure condition, then success condition; otherwise drive, advance
    the timer, RUNNING. It reports itself to the tree as the leaf ticked last."""

    def __init__(self, node_name: str, tree: BehaviorTree) -> None:
        super().__init__(node_name)
        self.tree = tree
        self.time = 0.0

    def enter(self, agent):
        self.time = 0.0

    def failed(self, agent: Roomba) -> bool:
        return False

    def succeeded(self, agent: Roomba) -> bool:
        return False

    def drive(self, agent: Roomba) -> None:
        raise NotImplementedError

    def execute(self, agent):
        self.tree.last_leaf = self
        if self.failed(agent):
            return ExecutionStatus.FAILURE
        if self.succeeded(agent):
            return ExecutionStatus.SUCCESS
        self.drive(agent)
        self.time += SAMPLE_TIME
        return ExecutionStatus.RUNNING


class MoveForwardNode(LeafNode):
    def failed(self, agent):
        return agent.get_bumper_state()

    def succeeded(self, agent):
        return self.time > MOVE_FORWARD_TIME

    def drive(self, agent):
        agent.set_velocity(FORWARD_SPEED, 0.0)


class MoveInSpiralNode(LeafNode):
    def failed(self, agent):
        return agent.get_bumper_state()

    def succeeded(self, agent):
        return self.time > MOVE_IN_SPIRAL_TIME

    def drive(self, agent):
        angular = FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * self.time)
        agent.set_velocity(FORWARD_SPEED, angular)


class GoBackNode(LeafNode):
    def succeeded(self, agent):
        return self.time > GO_BACK_TIME

    def drive(self, agent):
        agent.set_velocity(BACKWARD_SPEED, 0.0)


class RotateNode(LeafNode):
    def enter(self, agent):
        self.time = 0.0
        self.turn_time = agent.rng.uniform(-math.pi / ANGULAR_SPEED, math.pi / ANGULAR_SPEED)

    def succeeded(self, agent):
        return self.time > self.turn_time

    def drive(self, agent):
        agent.set_velocity(0.0, ANGULAR_SPEED)


class BehaviorTree:
    """root -> node1 [MoveForward, MoveInSpiral], node2 [GoBack, Rotate]. ``root`` is
    ``"selector"`` (the shipped tree) or ``"sequence"`` (the report's literal tree)."""

    def __init__(self, root: str = "selector") -> None:
        self.last_leaf: LeafNode | None = None
        composite = {"selector": SelectorNode, "sequence": SequenceNode}[root]
        self.root = composite("root")
        node1 = SequenceNode("node1")
        node2 = SequenceNode("node2")
        self.root.add_child(node1)
        self.root.add_child(node2)
        node1.add_child(MoveForwardNode("MoveForward", self))
        node1.add_child(MoveInSpiralNode("MoveInSpiral", self))
        node2.add_child(GoBackNode("GoBack", self))
        node2.add_child(RotateNode("Rotate", self))

    def start(self, agent: Roomba) -> None:
        self.root.enter(agent)

    def update(self, agent: Roomba) -> ExecutionStatus:
        # A finished root has already forgotten its position: the tree restarts by itself.
        return self.root.execute(agent)

    def active_name(self) -> str:
        return self.last_leaf.path if self.last_leaf is not None else ""


# -- entry points ----------------------------------------------------------------------------
def fsm_rows(seed: int, steps: int) -> list[tuple]:
    return Simulation(FiniteStateMachine(MoveForwardState()), seed).run(steps)


def bt_rows(seed: int, steps: int, root: str = "selector") -> list[tuple]:
    return Simulation(BehaviorTree(root), seed).run(steps)
