"""Hierarchical machines against the plain reference interpreter (tests/hfsm_reference.py),
tick for tick: the active path, the command (which shows each level's timer and the
order hooks ran in) and the finish, on hand-written and random machines."""

from __future__ import annotations

import random

import pytest
import yaml
from hfsm_reference import Machine  # tests/ is on sys.path (as for reference.py)
from roombactl.engine.runtime import Controller
from roombactl.engine.validate import validate_text


class Robot:
    def __init__(self) -> None:
        self.bumper = False
        self.x = self.y = self.theta = 0.0
        self.command = (0.0, 0.0)

    def set_velocity(self, linear: float, angular: float) -> None:
        self.command = (linear, angular)


def compare(text: str, ticks: int, seed: int = 0) -> list[str]:
    """Run both for ``ticks`` ticks with a random bumper; assert every tick matches;
    return the active paths."""
    data = yaml.safe_load(text)
    controller = Controller(validate_text(text, "machine.yaml"), seed=0)
    reference = Machine(data)
    robot, bumps = Robot(), random.Random(seed)
    paths = []
    for k in range(ticks):
        robot.bumper = bumps.random() < 0.15
        got = controller.tick(robot)  # (no host clock to compare)
        want = reference.tick(robot.bumper)
        assert (k, got, robot.command) == (k, want, (reference.v, reference.w))
        status = {None: "RUNNING", "success": "SUCCESS", "failure": "FAILURE"}
        finished = reference.finished.outcome if reference.finished else None
        assert controller.status == status[finished]
        paths.append(got)
        if reference.finished is not None:
            break
    return paths


CLEAN_AND_DOCK = """
kind: fsm
name: clean-and-dock
initial: Clean
constants: {LIMIT: 3}
variables: {trail: 0}
states:
  Clean:
    drive: {linear: 100 + t, angular: trail}
    on_exit: {trail: trail * 10 + 1}
    transitions:
      - {when: t > LIMIT, to: Dock}
      - {when: done and outcome == failure, to: Clean}
    initial: Forward
    history: true
    states:
      Forward:
        drive: {linear: 200 + t, angular: trail}
        on_exit: {trail: trail * 10 + 2}
        transitions: [{when: bumper, to: Escape}]
      Escape:
        on_exit: {trail: trail * 10 + 3}
        initial: Back
        states:
          Back:
            drive: {linear: 300 + t, angular: trail}
            on_exit: {trail: trail * 10 + 4}
            transitions: [{when: t > 0.1, to: Turn}]
          Turn:
            transitions: [{when: t > 0.05, to: Forward}, {when: bumper, to: Stuck}]
          Stuck: {final: failure}
  Dock:
    on_enter: {drive: {linear: 0, angular: trail}}
    final: success
"""


def test_clean_and_dock_matches_the_reference():
    paths = compare(CLEAN_AND_DOCK, 2000)
    assert paths[-1] == "Dock" and "Clean/Escape/Back" in paths


def _random_machine(rng: random.Random) -> str:
    """A random machine: up to three levels, finals, history, transitions to any state,
    hooks that leave their order in the variable ``trail``, drives that show their t."""
    names: list[str] = []
    counter = iter(range(1, 1000))

    def states(depth: int, top: bool) -> dict:
        out: dict = {}
        n = rng.randint(2, 4)
        for i in range(n):
            name = f"S{next(counter)}"
            names.append(name)
            out[name] = spec = {}
            ident = len(names)
            if (i > 0 and rng.random() < 0.25 and not top) or (
                top and i == n - 1 and rng.random() < 0.5
            ):
                spec["final"] = rng.choice(["success", "failure"])
                if rng.random() < 0.5:
                    spec["on_enter"] = {"trail": f"(trail * 10 + {ident % 9 + 1}) % 1000003"}
                continue
            if depth < 3 and rng.random() < 0.4:
                spec["states"] = states(depth + 1, False)
                spec["initial"] = rng.choice(
                    [k for k, v in spec["states"].items() if "final" not in v]
                    or list(spec["states"])
                )
                spec["history"] = rng.random() < 0.4
            if rng.random() < 0.7:
                spec["drive"] = {"linear": f"{ident} + t", "angular": "trail"}
            if rng.random() < 0.6:
                spec["on_exit"] = {"trail": f"(trail * 10 + {ident % 9 + 1}) % 1000003"}
            if rng.random() < 0.4:
                spec["on_enter"] = {"n": "n + 1"}
            spec["_ident"] = ident
        return out

    machine = states(0, True)
    conditions = ["bumper", "not bumper", "t > 0.05", "t > 0.2", "t > 0.02 and bumper", "n > 3"]

    def fill(tree: dict) -> None:
        for spec in tree.values():
            spec.pop("_ident", None)
            if "final" in spec:
                continue
            choices = list(conditions)
            if "states" in spec:
                choices += ["done", "done and outcome == success", "outcome == failure"]
            spec["transitions"] = [
                {"when": rng.choice(choices), "to": rng.choice(names)}
                for _ in range(rng.randint(0, 3))
            ]
            if spec["transitions"] and rng.random() < 0.3:
                spec["transitions"][0]["do"] = {"trail": "(trail * 7 + 1) % 1000003"}
            if "states" in spec:
                fill(spec["states"])

    fill(machine)
    first = next(k for k, v in machine.items() if "final" not in v)
    data = {
        "kind": "fsm",
        "name": "random",
        "initial": first,
        "variables": {"trail": 0, "n": 0},
        "sim": {"dt": 0.01},
        "states": machine,
    }
    return yaml.safe_dump(data, sort_keys=False)


@pytest.mark.parametrize("seed", range(60))
def test_random_machines_match_the_reference(seed):
    compare(_random_machine(random.Random(seed)), 600, seed)
