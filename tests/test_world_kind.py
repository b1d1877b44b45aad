"""What a file is (a world file or a behavior) is its parsed top-level ``kind``, for
``validate`` as for ``run`` (trial 73 #2); and a world's start poses are checked for the
robot that runs in it when it is smaller than the lab's (trial 73 #9)."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError
from roombactl.sim import api
from test_cli_hardening import cli  # tests/ is on sys.path

STATES = """\
initial: S
states:
  S:
    final: true
    drive: {linear: 0.05, angular: 0.5}
"""

# Behaviors holding the line `kind: world` that are no world file (the old text scan
# validated them as worlds and refused them).
IN_A_DESCRIPTION = "kind: fsm\nname: kw\ndescription: |\n  kind: world\n" + STATES
INLINE_WORLD = (
    "kind: fsm\nname: inl\nworld:\n  kind: world\n  name: box\n"
    "  room: {width: 3, height: 3}\n  starts:\n    default: {x: 1.5, y: 1.5, theta: 0}\n" + STATES
)

# World files the old scan missed: they were checked as behaviors ("kind must be 'fsm'
# or 'bt', got 'world'").
ROOM = "name: w\nroom: {width: 5, height: 5}\n"
WORLD_SPELLINGS = {
    "quoted": 'kind: "world"\n' + ROOM,
    "two spaces": "kind:  world\n" + ROOM,
    "flow style": "{kind: world, name: w, room: {width: 5, height: 5}}\n",
    "tagged": "kind: !!str world\n" + ROOM,
}


@pytest.mark.parametrize("text", [IN_A_DESCRIPTION, INLINE_WORLD], ids=["description", "inline"])
def test_a_behavior_holding_the_line_kind_world_validates_as_the_behavior_it_runs_as(write, text):
    path = write(text)
    assert api.validate(path) == []
    assert api.run(path, duration=0.5).steps == 30  # run agrees: it is a behavior


@pytest.mark.parametrize("name", sorted(WORLD_SPELLINGS))
def test_a_world_file_is_told_by_its_parsed_kind_however_it_is_spelt(write, name):
    path = write(WORLD_SPELLINGS[name])
    assert api.validate(path) == []
    # The same file is the world --world loads, and run refuses it as a behavior.
    behavior = write("kind: fsm\nname: b\n" + STATES)
    assert api.prepare(behavior, world=path).world.name == "w"
    with pytest.raises(BehaviorFileError) as info:
        api.prepare(path)
    assert "kind must be 'fsm' or 'bt', got 'world'" in info.value.diagnostics[0].message


def test_running_a_world_file_says_how_a_world_file_is_used(write):
    path = write(WORLD_SPELLINGS[sorted(WORLD_SPELLINGS)[0]])
    with pytest.raises(BehaviorFileError) as info:
        api.prepare(path)
    assert [d.message for d in info.value.diagnostics] == [
        "kind must be 'fsm' or 'bt', got 'world': this is a world file: run a behavior in it"
        " with --world FILE (or world=FILE in the API), or name it in the behavior's world: key"
    ]


def test_a_world_files_mistakes_are_a_worlds_in_flow_style_too(write):
    path = write("{kind: world, name: w, room: {width: 5}, extra: 1}\n")
    assert [d.render() for d in api.validate(path)] == [
        f"{path}:1:30: room.height: missing required key 'height'",
        f"{path}:1:42: extra: unknown key 'extra' (valid keys here: kind, name, description,"
        " room, obstacles, labels, starts)",
    ]


def test_a_file_that_does_not_parse_is_reported_once(write):
    path = write("kind: world\nname: [\n")
    found = [d.render() for d in api.validate(path)]
    assert len(found) == 1 and found[0].startswith(f"{path}:3:1: ") and "invalid YAML" in found[0]


def test_cli_validate_of_several_files(write):
    files = [write(text) for text in [IN_A_DESCRIPTION, INLINE_WORLD, *WORLD_SPELLINGS.values()]]
    result = CliRunner().invoke(main, ["validate", *files])
    assert result.exit_code == 0, result.output
    assert result.output.splitlines() == [f"{f}: ok" for f in files]


def test_a_world_file_on_standard_input_is_checked_as_a_world(tmp_path):
    """(The old scan looked only at regular files: a piped world was a behavior.) A
    subprocess: `validate -` reads the real standard input."""
    path = tmp_path / "w.yaml"
    path.write_text("{kind: world, name: w, room: {width: 5}}\n", encoding="utf-8")
    with open(path) as stdin:
        piped = cli("validate", "-", stdin=stdin)
    assert (piped.returncode, piped.stderr) == (
        1,
        "<stdin>:1:30: room.height: missing required key 'height'\n",
    )


# -- start poses and the robot's radius ---------------------------------------------------

SMALL = "kind: fsm\nname: small\nrobot: {radius: 0.05, max_linear_speed: 0.1}\n"
CLOSET = "name: closet\nroom: {width: 0.3, height: 0.3}\nstarts: {default: {x: 0.15, y: 0.15}}\n"


def test_an_inline_worlds_starts_are_checked_for_the_behaviors_smaller_robot(write):
    """A 0.05 m robot in a 0.3 m closet: the start was checked for the lab's 0.17 m robot
    and refused, though the same pose as robot.start was accepted."""
    path = write(SMALL + "world:\n  " + CLOSET.replace("\n", "\n  ") + "\n" + STATES)
    assert api.validate(path) == []
    assert api.run(path, duration=0.5).steps == 30


def test_a_world_files_starts_are_checked_for_the_smaller_robot_that_runs_in_it(write):
    world = write("kind: world\n" + CLOSET, "closet.yaml")
    by_key = write(SMALL + "world: closet.yaml\n" + STATES)
    assert api.validate(by_key) == []
    assert api.run(write(SMALL + STATES), world=world, duration=0.5).steps == 30
    # On its own, a world file is checked for the lab's robot (docs/worlds.md).
    assert [d.render() for d in api.validate(world)] == [
        f"{world}:4:19: starts.default: the robot (radius 0.17 m) at (0.15, 0.15) would "
        "overlap the walls (clearance 0.150 m)"
    ]


def test_a_start_too_tight_even_for_the_small_robot_is_located_in_the_world_file(write):
    world = write(
        "kind: world\nname: nook\nroom: {width: 2, height: 2}\n"
        "starts: {default: {x: 1, y: 1}, nook: {x: 0.03, y: 1}}\n",
        "nook.yaml",
    )
    with pytest.raises(BehaviorFileError) as info:
        api.prepare(write(SMALL + STATES), world=world)
    assert [d.render() for d in info.value.diagnostics] == [
        f"{world}:4:39: starts.nook: the robot (radius 0.05 m) at (0.03, 1) would overlap "
        "the walls (clearance 0.030 m)"
    ]


def test_a_behavior_file_given_as_a_world_is_that_one_mistake():
    """--world behaviors/bt.yaml listed seven schema errors with wrong suggestions (trial
    101 #8): one line at its kind says what it is."""
    from click.testing import CliRunner
    from roombactl.cli import main

    result = CliRunner().invoke(
        main, ["run", "behaviors/fsm.yaml", "--world", "behaviors/bt.yaml", "--duration", "1"]
    )
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        "behaviors/bt.yaml:6:7: kind: this is a behavior file (kind: bt), not a world file "
        "(kind: world): run it, or give a world file or a shipped world's name"
    ]
