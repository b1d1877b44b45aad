"""An independent reference of the CT-213 Lab 1 Roomba, for the golden tests.

Written the way the lab's own Python framework is organised, so that the tick rules come
from that structure instead of being restated:

* a ``Roomba`` agent with ``set_velocity`` (clamped) / ``get_bumper_state`` and ``move``;
* a ``Simulation`` whose ``update`` checks the walls (setting the bumper), then lets the
  robot update its behavior and move, once per step;
* one state object per FSM state, with ``check_transition(agent, fsm)``, which may switch
  the machine to a *new* state object and then advances the timer of the state it was
  called on, and ``execute(agent)``, which drives. Because the switch replaces the state
  object, the increment lands on the state being left: the entered state's first own
  check sees ``time = 0``;
* behavior-tree nodes with ``enter`` / ``execute``; memory composites that remember their
  running child; leaves whose ``enter`` resets the timer and, for MoveForward, GoBack and
  Rotate, sets the command, as the lab report describes them.

It uses nothing from ``engine/`` or ``sim/``, and writes the arithmetic in the literal
order of the lab's formulas, so that the engine must match it bit for bit. Draws come
from the agent's ``random.Random(seed)``, one ``uniform`` per Rotate entry.

``fsm_rows(seed, steps)`` and ``bt_rows(seed, steps, root=...)`` return one row per step,
``(step, t, x, y, theta, v, w, bumper, active)`` with the meaning of
``sim.api.trace_records``: t = k*dt, the pose at the start of step k (after the wall
check), the clamped command applied during step k, the bumper the behavior saw, and the
state (FSM) or the tree path of the leaf ticked last (BT).
"""

from __future__ import annotations

import math
import random
from enum import Enum

# Simulation parameters of the lab.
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


def spiral_speed(time: float) -> float:
    """The spiral's angular speed after ``time`` seconds in it."""
    return FORWARD_SPEED / (INITIAL_RADIUS_SPIRAL + SPIRAL_FACTOR * time)


def draw_turn_time(agent: Roomba) -> float:
    return agent.rng.uniform(-math.pi / ANGULAR_SPEED, math.pi / ANGULAR_SPEED)


# -- the simulator ---------------------------------------------------------------------------
class Roomba:
    """The agent: a pose, a velocity command (clamped when set), a bumper, a behavior."""

    def __init__(self, behavior, rng: random.Random) -> None:
        self.x, self.y, self.theta = START
        self.linear_speed = 0.0
        self.angular_speed = 0.0
        self.bumper_state = False
        self.behavior = behavior
        self.rng = rng  # the run's one random source; behaviors draw from it

    def set_velocity(self, linear_speed: float, angular_speed: float) -> None:
        self.linear_speed = clamp(linear_speed, -MAX_LINEAR_SPEED, MAX_LINEAR_SPEED)
        self.angular_speed = clamp(angular_speed, -MAX_ANGULAR_SPEED, MAX_ANGULAR_SPEED)

    def get_bumper_state(self) -> bool:
        return self.bumper_state

    def move(self) -> None:
        """Unicycle kinematics with exact arc integration (straight line when w is tiny)."""
        v, w, dt = self.linear_speed, self.angular_speed, SAMPLE_TIME
        if abs(w) < 1e-3:
            self.x += v * dt * math.cos(self.theta + w * dt / 2)
            self.y += v * dt * math.sin(self.theta + w * dt / 2)
        else:
            self.x += (2 * v / w) * math.cos(self.theta + w * dt / 2) * math.sin(w * dt / 2)
            self.y += (2 * v / w) * math.sin(self.theta + w * dt / 2) * math.sin(w * dt / 2)
        self.theta += w * dt

    def update(self) -> None:
        self.behavior.update(self)
        self.move()


class Simulation:
    """One ``update`` per step: the walls are checked (clamping the position and setting the
    bumper), then the robot updates its behavior and moves by dt."""

    def __init__(self, behavior, seed: int) -> None:
        self.roomba = Roomba(behavior, random.Random(seed))
        self.rows: list[tuple] = []

    def check_collision(self) -> bool:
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
        return bumper

    def update(self, k: int) -> None:
        roomba = self.roomba
        roomba.bumper_state = self.check_collision()
        pose = (roomba.x, roomba.y, roomba.theta)
        roomba.behavior.update(roomba)
        command = (roomba.linear_speed, roomba.angular_speed)
        active = roomba.behavior.active_name()
        self.rows.append((k, k * SAMPLE_TIME, *pose, *command, roomba.bumper_state, active))
        roomba.move()

    def run(self, steps: int) -> list[tuple]:
        for k in range(steps):
            self.update(k)
        return self.rows


# -- the finite state machine ----------------------------------------------------------------
class FiniteStateMachine:
    def __init__(self, state: State) -> None:
        self.state = state

    def change_state(self, new_state: State) -> None:
        self.state = new_state

    def update(self, agent: Roomba) -> None:
        self.state.check_transition(agent, self)
        self.state.execute(agent)  # the new state's, if the check switched

    def active_name(self) -> str:
        return self.state.name


class State:
    """A state object lives from its entry to its exit; its timer starts at 0."""

    name = ""

    def __init__(self) -> None:
        self.time = 0.0

    def check_transition(self, agent: Roomba, fsm: FiniteStateMachine) -> None:
        raise NotImplementedError

    def execute(self, agent: Roomba) -> None:
        raise NotImplementedError


class MoveForwardState(State):
    name = "MoveForward"

    def check_transition(self, agent, fsm):
        if agent.get_bumper_state():
            fsm.change_state(GoBackState())
        elif self.time > MOVE_FORWARD_TIME:
            fsm.change_state(MoveInSpiralState())
        self.time += SAMPLE_TIME

    def execute(self, agent):
        agent.set_velocity(FORWARD_SPEED, 0.0)


class MoveInSpiralState(State):
    name = "MoveInSpiral"

    def check_transition(self, agent, fsm):
        if agent.get_bumper_state():
            fsm.change_state(GoBackState())
        elif self.time > MOVE_IN_SPIRAL_TIME:
            fsm.change_state(MoveForwardState())
        self.time += SAMPLE_TIME

    def execute(self, agent):
        agent.set_velocity(FORWARD_SPEED, spiral_speed(self.time))


class GoBackState(State):
    name = "GoBack"

    def check_transition(self, agent, fsm):
        if self.time > GO_BACK_TIME:
            fsm.change_state(RotateState(agent))
        self.time += SAMPLE_TIME

    def execute(self, agent):
        agent.set_velocity(BACKWARD_SPEED, 0.0)


class RotateState(State):
    name = "Rotate"

    def __init__(self, agent: Roomba) -> None:
        super().__init__()
        self.turn_time = draw_turn_time(agent)  # drawn when the state is entered

    def check_transition(self, agent, fsm):
        if self.time > self.turn_time:
            fsm.change_state(MoveForwardState())
        self.time += SAMPLE_TIME

    def execute(self, agent):
        agent.set_velocity(0.0, ANGULAR_SPEED)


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
        raise NotImplementedError

    def execute(self, agent: Roomba) -> ExecutionStatus:
        raise NotImplementedError


class CompositeNode(TreeNode):
    """Resumes its running child; a child that finishes with ``go_on`` hands over to the
    next child within the same tick (entering it); a finished composite forgets its
    position, so its next tick starts again at the first child."""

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
    """A leaf reports itself to the tree as the leaf ticked last, whenever it executes."""

    def __init__(self, node_name: str, tree: BehaviorTree) -> None:
        super().__init__(node_name)
        self.tree = tree
        self.time = 0.0

    def execute(self, agent):
        self.tree.last_leaf = self
        return self.tick(agent)

    def tick(self, agent: Roomba) -> ExecutionStatus:
        raise NotImplementedError


class MoveForwardNode(LeafNode):
    def enter(self, agent):
        self.time = 0.0
        agent.set_velocity(FORWARD_SPEED, 0.0)

    def tick(self, agent):
        if agent.get_bumper_state():
            return ExecutionStatus.FAILURE
        if self.time > MOVE_FORWARD_TIME:
            return ExecutionStatus.SUCCESS
        self.time += SAMPLE_TIME
        return ExecutionStatus.RUNNING


class MoveInSpiralNode(LeafNode):
    def enter(self, agent):
        self.time = 0.0

    def tick(self, agent):
        if agent.get_bumper_state():
            return ExecutionStatus.FAILURE
        if self.time > MOVE_IN_SPIRAL_TIME:
            return ExecutionStatus.SUCCESS
        agent.set_velocity(FORWARD_SPEED, spiral_speed(self.time))
        self.time += SAMPLE_TIME
        return ExecutionStatus.RUNNING


class GoBackNode(LeafNode):
    def enter(self, agent):
        self.time = 0.0
        agent.set_velocity(BACKWARD_SPEED, 0.0)

    def tick(self, agent):
        if self.time > GO_BACK_TIME:
            return ExecutionStatus.SUCCESS
        self.time += SAMPLE_TIME
        return ExecutionStatus.RUNNING


class RotateNode(LeafNode):
    def enter(self, agent):
        self.time = 0.0
        self.turn_time = draw_turn_time(agent)
        agent.set_velocity(0.0, ANGULAR_SPEED)

    def tick(self, agent):
        if self.time > self.turn_time:
            return ExecutionStatus.SUCCESS
        self.time += SAMPLE_TIME
        return ExecutionStatus.RUNNING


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
