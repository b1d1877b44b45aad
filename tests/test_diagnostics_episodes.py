"""Run diagnostics, on both engines: stuck is about every pose of its 5 s window (a robot
driving circles is not stuck), and a fault's windows that overlap or touch are one episode,
named by every state it was seen in."""

from __future__ import annotations

import importlib.util

import pytest
from roombactl.sim.api import run
from roombactl.sim.diagnostics import Thresholds

ENGINES = ["python"] + (["fast"] if importlib.util.find_spec("numba") else [])

# One lap every 5 s (radius 0.24 m, far from any wall): back where it was 5 s earlier,
# having driven 1.5 m.
CIRCLE = """\
kind: fsm
name: circle
initial: Circle
states:
  Circle:
    drive: {linear: 0.3, angular: tau / 5}
"""

# Bumps the wall, backs off for 1 s, drives into it again: it shuttles 10 cm, forever.
SHUTTLE = """\
kind: fsm
name: shuttle
initial: P
states:
  P:
    initial: C
    transitions:
      - {when: bumper, to: Recover}
    states:
      C:
        drive: {linear: 0.5}
        transitions:
          - {when: t > 2, to: D}
      D:
        drive: {linear: 0.2}
        transitions:
          - {when: t > 2, to: C}
  Recover:
    drive: {linear: -0.1}
    transitions: [{when: t > 1, to: P}]
"""

# Flips between A and B every 0.1 s, but B holds from time 3.4 to 4 in every 4 s.
BURSTS = """\
kind: fsm
name: bursts
initial: A
states:
  A:
    drive: {linear: 0}
    transitions: [{when: t > 0.1, to: B}]
  B:
    drive: {linear: 0}
    transitions: [{when: t > 0.1 and time % 4 < 3.4, to: A}]
"""


def faults(path, engine, duration, thresholds=None, check=None):
    result = run(path, duration=duration, seed=0, diagnostics=thresholds or True, engine=engine)
    return [d for d in result.extras["diagnostics"] if check is None or d["check"] == check]


@pytest.mark.parametrize("engine", ENGINES)
def test_a_robot_driving_circles_is_not_stuck(write, engine):
    assert faults(write(CIRCLE), engine, 30, check="stuck") == []


@pytest.mark.parametrize("engine", ENGINES)
def test_a_robot_creeping_within_the_distance_is_still_stuck(write, engine):
    # 1.5 mm/s: 7.5 mm in any 5 s, every pose within 1 cm of the window's first.
    text = CIRCLE.replace("{linear: 0.3, angular: tau / 5}", "{linear: 0.0015}")
    (stuck,) = faults(write(text), engine, 20, check="stuck")
    assert (stuck["start"], stuck["end"]) == (0.25, 20.0)
    assert stuck["message"] == (
        "stuck in Circle: stayed within 1 cm for 5 s while commanded to move, for 19.75 s "
        "(still at the end of the run), t = 0.25–20.00 s"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_overlapping_stuck_windows_are_one_episode_in_every_state_seen(write, engine):
    # Within 8 cm, the shuttle is stuck from its first bump on; its sliding windows close
    # and reopen over poses the last one saw, every 1.25 s.
    found = faults(write(SHUTTLE), engine, 60, Thresholds(stuck_distance=0.08), "stuck")
    assert [(d["start"], d["end"], d["name"]) for d in found] == [(8.75, 60.0, "Recover")]
    assert found[0]["message"] == (
        "stuck in Recover, P/C: stayed within 8 cm for 5 s while commanded to move, "
        "for 51.25 s (still at the end of the run), t = 8.75–60.00 s"
    )


@pytest.mark.parametrize("engine", ENGINES)
def test_touching_chattering_windows_are_one_episode(write, engine):
    found = faults(write(BURSTS), engine, 12, check="chattering")
    assert [(d["start"], d["end"], d["name"]) for d in found] == [(0.0, 11.75, "B")]
    assert found[0]["message"].startswith("chattering in B, A: 5 or more transitions")
