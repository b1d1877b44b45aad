"""A setting that takes a number (a timeout's seconds, sim.dt, a robot's speed, an include's
with: value) takes a constant expression: a sensor or a variable there is refused as what it
is, something that changes while the behavior runs, not as an unknown name; `time` and the
draws say the field takes a constant."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_file

SETTING = "this field takes a constant expression (numbers, constants, with: values)"
TREE = """\
kind: bt
name: t
variables: {total: 0}
sim: {dt: DT}
tree:
  type: timeout
  seconds: "SECONDS"
  child: {type: action, name: A, drive: {linear: 0.1, angular: 0}}
"""


def messages(write, seconds: str, dt: str = "0.05") -> list[str]:
    return [
        f"{d.path}: {d.message}"
        for d in errors(write(TREE.replace("SECONDS", seconds).replace("DT", dt)))
    ]


def errors(path: str) -> list:
    with pytest.raises(BehaviorFileError) as info:
        validate_file(path)
    return info.value.diagnostics


@pytest.mark.parametrize(
    "name, what", [("bumper", "a sensor"), ("wall_distance", "a sensor"), ("total", "a variable")]
)
def test_a_sensor_or_variable_in_a_setting_changes_while_the_behavior_runs(write, name, what):
    assert messages(write, f"{name} + 1") == [
        f"tree.seconds: '{name}' changes while the behavior runs: {SETTING}"
    ], what


def test_time_and_draws_in_a_setting_say_it_takes_a_constant(write):
    assert messages(write, "time") == [f"tree.seconds: 'time' is not available here: {SETTING}"]
    assert messages(write, "uniform(1, 2)") == [
        f"tree.seconds: random draws like uniform() are not allowed here: {SETTING}"
    ]


def test_sim_settings_say_so_too(write):
    assert messages(write, "1", dt="bumper") == [
        f"sim.dt: 'bumper' changes while the behavior runs: {SETTING}"
    ]


def test_a_misspelt_constant_is_still_unknown_with_its_suggestion(write):
    path = write(
        TREE.replace("SECONDS", "LIMT")
        .replace("DT", "0.05")
        .replace("variables: {total: 0}", "constants: {LIMIT: 2}")
    )
    (d,) = errors(path)
    assert d.message == "unknown name 'LIMT' (did you mean 'LIMIT'?)"


ROBOT = """\
kind: fsm
name: t
variables: {total: 1.0}
robot: {ROBOT}
sim: {SIM}
initial: A
states:
  A:
    drive: {linear: 0.1}
"""


@pytest.mark.parametrize(
    "robot, sim, path",
    [
        ("{max_linear_speed: NAME}", "{}", "robot.max_linear_speed"),
        ("{max_angular_speed: NAME}", "{}", "robot.max_angular_speed"),
        ("{radius: NAME}", "{}", "robot.radius"),
        ("{start: {x: NAME, y: 0, theta: 0}}", "{}", "robot.start.x"),
        ("{}", "{dt: NAME}", "sim.dt"),
        ("{}", "{duration: NAME}", "sim.duration"),
    ],
)
@pytest.mark.parametrize("name", ["total", "bumper"])
def test_a_variable_or_sensor_in_a_robot_or_sim_number_changes_while_it_runs(
    write, robot, sim, path, name
):
    text = ROBOT.replace("{ROBOT}", robot).replace("{SIM}", sim).replace("NAME", name)
    assert [f"{d.path}: {d.message}" for d in errors(write(text))] == [
        f"{path}: '{name}' changes while the behavior runs: {SETTING}"
    ]


def test_a_variable_in_an_includes_with_value_changes_while_it_runs(write):
    write(
        "kind: bt\nname: part\nconstants: {S: 0.1}\n"
        "tree: {type: action, name: A, drive: {linear: S}}\n",
        name="part.yaml",
    )
    top = write(
        "kind: bt\nname: top\nvariables: {total: 0.2}\n"
        "tree: {include: part.yaml, with: {S: total}}\n"
    )
    assert [f"{d.path}: {d.message}" for d in errors(top)] == [
        f"tree.with.S: 'total' changes while the behavior runs: {SETTING}"
    ]
