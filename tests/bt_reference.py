"""A plain, object-per-node behavior-tree interpreter written from docs/nodes.md, as the
independent reference for the compiled trees (tests/test_nodes.py).

Leaves are scripted: an action runs ``runs`` ticks, then returns its ``outcome``; a
condition returns the outcome its script gives for the tick. Each can write the command
(``v``) where the engine's leaf would drive: ``drive`` while running, ``exit_drive``
when it finishes, ``halt_drive`` when halted. Nothing here is shared with the engine.
"""

from __future__ import annotations

import math
from typing import ClassVar

RUNNING, SUCCESS, FAILURE = "RUNNING", "SUCCESS", "FAILURE"


class World:
    """What leaves write and read: the command, the last leaf ticked, the tick's time."""

    def __init__(self, dt: float) -> None:
        self.dt, self.v, self.active, self.k = dt, 0.0, "", 0

    @property
    def time(self) -> float:
        return self.k * self.dt


class Node:
    name = ""
    children: list[Node]

    def tick(self, world: World) -> str:
        raise NotImplementedError

    def halt(self, world: World) -> None:
        for child in self.children:
            child.halt(world)


class Action(Node):
    def __init__(self, name, runs, outcome, drive=None, exit_drive=None, halt_drive=None):
        self.name, self.runs, self.outcome = name, runs, outcome
        self.drive, self.exit_drive, self.halt_drive = drive, exit_drive, halt_drive
        self.children = []
        self.entered, self.count = False, 0

    def tick(self, world):
        world.active = self.name
        if not self.entered:
            self.entered, self.count = True, 0
        if self.count >= self.runs:
            self.entered = False
            if self.exit_drive is not None:
                world.v = self.exit_drive
            return self.outcome
        if self.drive is not None:
            world.v = self.drive
        self.count += 1
        return RUNNING

    def halt(self, world):
        if self.entered:
            self.entered = False
            if self.halt_drive is not None:
                world.v = self.halt_drive


class Condition(Node):
    def __init__(self, name, true_at: set[int]):
        self.name, self.true_at, self.children = name, true_at, []

    def tick(self, world):
        world.active = self.name
        return SUCCESS if world.k in self.true_at else FAILURE


class Sequence(Node):
    """Memory: resume the running child; ``go_on`` hands over within the tick."""

    go_on, stop = SUCCESS, FAILURE

    def __init__(self, name, children):
        self.name, self.children, self.at = name, children, 0

    def tick(self, world):
        while True:
            status = self.children[self.at].tick(world)
            if status == self.go_on and self.at < len(self.children) - 1:
                self.at += 1
                continue
            if status != RUNNING:
                self.at = 0
            return status

    def halt(self, world):
        super().halt(world)
        self.at = 0


class Selector(Sequence):
    go_on, stop = FAILURE, SUCCESS


class ReactiveSequence(Node):
    go_on = SUCCESS

    def __init__(self, name, children):
        self.name, self.children, self.running = name, children, None

    def tick(self, world):
        for k, child in enumerate(self.children):
            status = child.tick(world)
            if status != self.go_on or k == len(self.children) - 1:
                break
        if self.running is not None and self.running > k:
            self.children[self.running].halt(world)
        self.running = k if status == RUNNING else None
        return status

    def halt(self, world):
        super().halt(world)
        self.running = None


class ReactiveSelector(ReactiveSequence):
    go_on = FAILURE


class Parallel(Node):
    def __init__(self, name, children, successes=None, failures=1):
        self.name, self.children = name, children
        self.successes = len(children) if successes is None else successes
        self.failures = failures
        self.finished: dict[int, str] = {}

    def tick(self, world):
        for k, child in enumerate(self.children):
            if k not in self.finished:
                status = child.tick(world)
                if status != RUNNING:
                    self.finished[k] = status
        ok = sum(s == SUCCESS for s in self.finished.values())
        ko = sum(s == FAILURE for s in self.finished.values())
        if ko >= self.failures or len(self.children) - ko < self.successes:
            result = FAILURE
        elif ok >= self.successes:
            result = SUCCESS
        else:
            return RUNNING
        for k, child in enumerate(self.children):
            if k not in self.finished:
                child.halt(world)
        self.finished = {}
        return result

    def halt(self, world):
        super().halt(world)
        self.finished = {}


class Inverter(Node):
    swap: ClassVar[dict[str, str]] = {SUCCESS: FAILURE, FAILURE: SUCCESS, RUNNING: RUNNING}

    def __init__(self, child):
        self.name, self.children = "inverter", [child]

    def tick(self, world):
        return self.swap[self.children[0].tick(world)]


class ForceSuccess(Inverter):
    swap: ClassVar[dict[str, str]] = {SUCCESS: SUCCESS, FAILURE: SUCCESS, RUNNING: RUNNING}


class ForceFailure(Inverter):
    swap: ClassVar[dict[str, str]] = {SUCCESS: FAILURE, FAILURE: FAILURE, RUNNING: RUNNING}


class Repeat(Node):
    again = SUCCESS

    def __init__(self, child, n):
        self.name, self.children, self.n, self.count = "repeat", [child], n, 0

    def tick(self, world):
        status = self.children[0].tick(world)
        if status == self.again:
            self.count += 1
            if self.n < 0 or self.count < self.n:
                return RUNNING
            self.count = 0
        elif status != RUNNING:
            self.count = 0
        return status

    def halt(self, world):
        super().halt(world)
        self.count = 0


class Retry(Repeat):
    again = FAILURE


def ticks_of(seconds: float, dt: float) -> int:
    return max(1, math.ceil(seconds / dt - 1e-9))


class Timeout(Node):
    def __init__(self, child, seconds, dt):
        self.name, self.children = "timeout", [child]
        self.limit, self.ran = ticks_of(seconds, dt), 0

    def tick(self, world):
        if self.ran >= self.limit:
            self.children[0].halt(world)
            self.ran = 0
            return FAILURE
        status = self.children[0].tick(world)
        self.ran = 0 if status != RUNNING else self.ran + 1
        return status

    def halt(self, world):
        super().halt(world)
        self.ran = 0


class Delay(Node):
    def __init__(self, child, seconds, dt):
        self.name, self.children = "delay", [child]
        self.wait, self.waited = ticks_of(seconds, dt), 0

    def tick(self, world):
        if self.waited < self.wait:
            self.waited += 1
            return RUNNING
        status = self.children[0].tick(world)
        if status != RUNNING:
            self.waited = 0
        return status

    def halt(self, world):
        super().halt(world)
        self.waited = 0


class Cooldown(Node):
    """After the child finishes: FAILURE on ticks less than ``seconds`` later."""

    def __init__(self, child, seconds):
        self.name, self.children, self.seconds = "cooldown", [child], seconds
        self.finished_at = None

    def tick(self, world):
        if self.finished_at is not None and world.time - self.finished_at < self.seconds - 1e-6:
            return FAILURE
        status = self.children[0].tick(world)
        if status != RUNNING:
            self.finished_at = world.time
        return status


class RunOnce(Node):
    def __init__(self, child):
        self.name, self.children, self.kept = "run_once", [child], None

    def tick(self, world):
        if self.kept is not None:
            return self.kept
        status = self.children[0].tick(world)
        if status != RUNNING:
            self.kept = status
        return status


def run(root: Node, steps: int, dt: float) -> list[tuple[str, str, float]]:
    """(root status, last leaf ticked, command) after each tick."""
    world, out = World(dt), []
    for k in range(steps):
        world.k = k
        status = root.tick(world)
        out.append((status, world.active, world.v))
    return out
