"""World files: the shipped worlds, resolution (--world and the behavior's world: key),
start poses, the floor mask, and every validation error, located."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError, UsageError
from roombactl.sim.api import prepare, trace
from roombactl.sim.world import LAB, load_world, shipped_worlds
from roombactl.sim.world_file import load_world_file

GOOD = """\
kind: world
name: test-room
room: {width: 4.0, height: 3.0}
obstacles:
  - {type: circle, name: leg, center: [1.0, 1.0], radius: 0.05}
  - {type: rectangle, name: box, center: [3.0, 2.0], size: [0.6, 0.4], angle: pi / 6}
  - {type: polygon, name: tri, points: [[0, 3], [0.5, 3], [0, 2.5]]}
starts:
  default: {x: 2.0, y: 1.5}
  corner: {x: 0.3, y: 0.3, theta: pi / 4}
"""


@pytest.fixture
def world_file(tmp_path):
    def _write(text: str, name: str = "w.yaml") -> str:
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return str(path)

    return _write


def errors(path: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        load_world_file(path)
    return [d.render() for d in info.value.diagnostics]


def test_duplicate_keys_and_refused_tags_come_with_the_worlds_other_mistakes(world_file):
    """A world file's load problems are reported in the same pass as its other mistakes,
    in reading order (a bad room and a bad obstacle were hidden until they were fixed); a
    world whose only mistake is a duplicate key is still refused."""
    path = world_file(
        """\
        kind: world
        name: w
        name: w2
        room: {width: -6.4, height: !foo 4.8}
        obstacles:
          - {type: circle, name: a, center: [1, 1], radius: -1}
        """
    )
    assert [e.split(": ", 2)[:2] for e in errors(path)] == [
        [f"{path}:3:1", "name"],
        [f"{path}:4:15", "room.width"],
        [f"{path}:4:29", "room.height"],
        [f"{path}:6:53", "obstacles[0].radius"],
    ]
    only = world_file("kind: world\nname: w\nroom: {width: 6, height: 4}\nname: v\n", "d.yaml")
    assert [e.split(": ", 2)[1] for e in errors(only)] == ["name"]


# -- shipped worlds -----------------------------------------------------------------------


def test_three_worlds_ship():
    assert {"lab", "furnished-lab", "apartment"} <= set(shipped_worlds())


def test_lab_file_is_exactly_the_lab_box():
    lab = load_world("lab")
    assert lab.is_box
    assert (lab.width, lab.height) == (6.4, 4.8)
    assert lab.outline == LAB.outline
    assert lab.start_poses["default"] == (3.2, 2.4, 0.0)


def test_furnished_lab_has_twenty_obstacles_of_every_kind():
    w = load_world("furnished-lab")
    assert len(w.obstacles) == 20
    assert {s.kind for s in w.obstacles} == {"circle", "rectangle", "polygon"}
    assert w.outline == LAB.outline


def test_apartment_doorways_are_between_0_6_and_0_9_m():
    w = load_world("apartment")
    walls = {s.name: s for s in w.obstacles if s.name.startswith("wall-")}
    south, north = walls["wall-bedroom-south"].bbox(), walls["wall-bedroom-north"].bbox()
    west, east = walls["wall-study-west"].bbox(), walls["wall-study-east"].bbox()
    assert 0.6 <= north[1] - south[3] <= 0.9
    assert 0.6 <= east[0] - west[2] <= 0.9
    assert len(w.outline) == 6  # an L-shaped polygon


def test_world_shapes_and_start_poses(world_file):
    w = load_world_file(world_file(GOOD))
    assert w.name == "test-room"
    assert [s.kind for s in w.obstacles] == ["circle", "rectangle", "polygon"]
    assert w.start_poses["corner"][2] == pytest.approx(np.pi / 4)
    assert w.start_poses["default"] == (2.0, 1.5, 0.0)


def test_floor_mask_excludes_walls_and_obstacles(world_file):
    w = load_world_file(world_file(GOOD))
    xs = np.array([2.0, 1.0, 3.0, 0.1, -0.1, 4.5])
    ys = np.array([1.5, 1.0, 2.0, 2.9, 1.0, 1.0])
    assert w.floor_mask(xs, ys).tolist() == [True, False, False, False, False, False]
    grid = w.floor_mask(np.linspace(0.005, 3.995, 400)[None, :], np.full((3, 1), 1.5))
    assert grid.shape == (3, 400)


# -- validation errors, located ---------------------------------------------------------------


def test_obstacle_outside_the_walls(world_file):
    text = GOOD.replace("center: [1.0, 1.0], radius: 0.05", "center: [0.02, 1.0], radius: 0.05")
    (message,) = errors(world_file(text))
    assert message.endswith(
        "w.yaml:5:5: obstacles[0]: obstacle 'leg' reaches outside the room's walls"
    )


def test_rectangle_crossing_the_walls(world_file):
    text = GOOD.replace(
        "center: [3.0, 2.0], size: [0.6, 0.4]", "center: [3.9, 2.0], size: [0.6, 0.4]"
    )
    (message,) = errors(world_file(text))
    assert ":6:5: obstacles[1]: obstacle 'box' reaches outside the room's walls" in message


def test_obstacle_touching_the_walls_is_fine(world_file):
    load_world_file(world_file(GOOD))  # the triangle lies along two walls


def test_self_crossing_room(world_file):
    text = GOOD.replace(
        "room: {width: 4.0, height: 3.0}", "room:\n  points: [[0, 0], [4, 3], [4, 0], [0, 3]]"
    )
    found = errors(world_file(text))
    assert any(":4:" in m and "room.points" in m and "crosses itself" in m for m in found)


def test_self_crossing_obstacle(world_file):
    text = GOOD.replace("[[0, 3], [0.5, 3], [0, 2.5]]", "[[1, 1.5], [2, 2.5], [2, 1.5], [1, 2.5]]")
    found = errors(world_file(text))
    assert any("obstacles[2].points" in m and "crosses itself" in m for m in found)


def test_start_pose_on_an_obstacle_or_outside(world_file):
    text = GOOD.replace("default: {x: 2.0, y: 1.5}", "default: {x: 1.1, y: 1.0}").replace(
        "corner: {x: 0.3, y: 0.3, theta: pi / 4}", "corner: {x: 5.0, y: 0.3}"
    )
    found = errors(world_file(text))
    assert any(":9:12: starts.default:" in m and "overlap obstacle 'leg'" in m for m in found)
    assert any(":10:11: starts.corner:" in m and "outside the room" in m for m in found)


def test_start_pose_against_a_wall(world_file):
    text = GOOD.replace("default: {x: 2.0, y: 1.5}", "default: {x: 2.0, y: 0.1}")
    (message,) = errors(world_file(text))
    assert "starts.default" in message and "overlap the walls" in message


def test_shape_errors_are_all_reported_at_once(world_file):
    text = GOOD.replace("radius: 0.05", "radius: -1").replace("type: polygon", "type: blob")
    text = text.replace("name: test-room", "name: test-room\ncolour: red")
    found = errors(world_file(text))
    assert len(found) >= 2
    assert any(":3:1: colour: unknown key 'colour'" in m for m in found)
    assert any("obstacles[2]" in m for m in found)


def test_an_unknown_obstacle_type_hides_no_other_mistake(world_file):
    text = """\
    kind: world
    name: hex
    room:
      points: [[0, 0], [4, 0]]
    obstacles:
      - {type: circle, center: [1, 1], radius: -1}
      - {type: hexagon}
    """
    assert [m.split("w.yaml:")[1] for m in errors(world_file(text))] == [
        "4:11: room.points: the room needs at least 3 points, got 2",
        "6:44: obstacles[0].radius: must be from 0.001 to 10000 m, got -1",
        "7:12: obstacles[1].type: unknown obstacle type 'hexagon'; "
        "types: circle, rectangle, polygon",
    ]


def test_an_obstacle_with_a_bad_field_is_not_placed_by_that_fields_default(world_file):
    """A bad angle is dropped when the obstacle is salvaged, and its default (0) would put
    this rectangle across the walls: the one mistake is the angle (with angle 1.5708 the
    file is ok)."""
    text = """\
    kind: world
    name: narrow
    room: {width: 3, height: 1}
    obstacles:
      - {type: rectangle, center: [1.5, 0.5], size: [0.2, 2.5], angle: [1.5708]}
    """
    assert [m.split("w.yaml:")[1] for m in errors(world_file(text))] == [
        "5:68: obstacles[0].angle: expected a number or an expression, got a list"
    ]
    assert load_world_file(world_file(text.replace("[1.5708]", "1.5708"))).name == "narrow"


def test_bad_obstacles_are_each_reported_beside_the_room(world_file):
    # A misspelt, missing or unhashable type, a non-mapping, and an unknown key (which
    # does not hide that obstacle's own bad number), with a bad room point.
    text = """\
    kind: world
    name: many
    room: {points: [[0, 0], [4, 0], [4, x]]}
    obstacles:
      - {type: polgon, points: [[0, 0], [1, 0], [0, 1]]}
      - {center: [2, 2], radius: 0.1}
      - hexagon
      - {type: [circle]}
      - {type: circle, center: [1, 1], radius: -1, colour: red}
    starts:
      default: {x: 1e9, y: 1}
    """
    types = "types: circle, rectangle, polygon"
    mapping = "an obstacle is a mapping whose type is one of: circle, rectangle, polygon"
    assert [m.split("w.yaml:")[1] for m in errors(world_file(text))] == [
        "3:37: room.points[2][1]: unknown name 'x'",
        f"5:12: obstacles[0].type: unknown obstacle type 'polgon' (did you mean 'polygon'?); {types}",
        f"6:5: obstacles[1]: {mapping}",
        f"7:5: obstacles[2]: {mapping}, got 'hexagon'",
        f"8:12: obstacles[3].type: unknown obstacle type ['circle'] (did you mean 'circle'?); {types}",
        "9:44: obstacles[4].radius: must be from 0.001 to 10000 m, got -1",
        "9:48: obstacles[4].colour: unknown key 'colour' (valid keys here: type, name, center, radius)",
        "11:16: starts.default.x: must be from -10000 to 10000 m, got 1e+09",
    ]


def test_a_misspelt_required_key_is_one_mistake_in_a_world(world_file):
    text = """\
    kind: world
    name: w
    room: {width: 6.4, height: 4.8}
    obstacles:
      - {type: circle, center: [4.0, 3.0], radus: 0.1}
      - {type: circle, center: [4.0, 3.0]}
    """
    radus = textwrap.dedent(text).splitlines()[4].index("radus") + 1
    assert [m.split("w.yaml:")[1] for m in errors(world_file(text))] == [
        f"5:{radus}: obstacles[0].radus: unknown key 'radus' (did you mean 'radius'?)",
        "6:5: obstacles[1].radius: missing required key 'radius'",
    ]


def test_the_validate_command_prints_every_world_mistake(world_file):
    text = GOOD.replace("radius: 0.05", "radius: -1").replace("type: polygon", "type: hexagn")
    result = CliRunner().invoke(main, ["validate", world_file(text)])
    assert result.exit_code == 1 and "Traceback" not in result.output
    lines = result.output.splitlines()
    assert len(lines) == 2
    assert lines[0].endswith(":5:59: obstacles[0].radius: must be from 0.001 to 10000 m, got -1")
    assert lines[1].endswith(
        ":7:12: obstacles[2].type: unknown obstacle type 'hexagn'; "
        "types: circle, rectangle, polygon"
    )


def test_bad_numbers_are_located(world_file):
    text = GOOD.replace("radius: 0.05", "radius: -0.05").replace("angle: pi / 6", "angle: foo")
    found = errors(world_file(text))
    assert any("obstacles[0].radius: must be from 0.001 to" in m for m in found)
    assert any("obstacles[1].angle: unknown name 'foo'" in m for m in found)


def test_too_few_points(world_file):
    text = GOOD.replace("[[0, 3], [0.5, 3], [0, 2.5]]", "[[0, 3], [0.5, 3]]")
    assert any("needs at least 3 points" in m for m in errors(world_file(text)))


# -- resolution ----------------------------------------------------------------------------

BEHAVIOR = """\
kind: fsm
name: b
{extra}
initial: Go
states:
  Go:
    drive: {{linear: 0.3, angular: 0.2}}
"""


def behavior(write, extra: str = "") -> str:
    return write(BEHAVIOR.format(extra=extra))


def test_world_by_name_in_the_behavior_file(write):
    assert prepare(behavior(write, "world: furnished-lab")).world.name == "furnished-lab"


def test_world_path_relative_to_the_behavior_file(write, tmp_path):
    (tmp_path / "rooms").mkdir()
    (tmp_path / "rooms" / "mine.yaml").write_text(GOOD)
    assert prepare(behavior(write, "world: rooms/mine.yaml")).world.name == "test-room"


def test_inline_world_and_its_errors_located_in_the_behavior(write):
    inline = "world:\n  name: inline\n  room: {width: 6, height: 5}\n"
    assert prepare(behavior(write, inline)).world.name == "inline"
    bad = inline + "  obstacles:\n    - {type: circle, center: [1, 1], radius: 0}\n"
    with pytest.raises(BehaviorFileError) as info:
        prepare(behavior(write, bad))
    (d,) = info.value.diagnostics
    assert (d.line, d.path) == (7, "world.obstacles[0].radius")


def test_missing_world_file_is_located_at_the_world_key(write):
    with pytest.raises(BehaviorFileError) as info:
        prepare(behavior(write, "world: nowhere/none.yaml"))
    (d,) = info.value.diagnostics
    assert (d.line, d.col, d.path) == (3, 8, "world")
    assert "not found" in d.message


def test_unknown_world_name_suggests(write):
    with pytest.raises(BehaviorFileError) as info:
        prepare(behavior(write, "world: apartmnt"))
    assert "did you mean 'apartment'" in info.value.diagnostics[0].message


def test_world_option_overrides_and_unknown_is_a_usage_error(write):
    path = behavior(write, "world: apartment")
    assert prepare(path, world="lab").world.name == "lab"
    with pytest.raises(UsageError):
        prepare(path, world="moon")
    result = CliRunner().invoke(main, ["run", path, "--world", "moon", "--duration", "1"])
    assert result.exit_code == 2


def test_behavior_start_overlapping_furniture_is_located(write):
    extra = "world: furnished-lab\nrobot:\n  start: {x: 2.6, y: 2.1}"
    with pytest.raises(BehaviorFileError) as info:
        prepare(behavior(write, extra))
    (d,) = info.value.diagnostics
    assert (d.line, d.path) == (5, "robot.start")
    assert "the start (2.6, 2.1) lies inside obstacle 'stool'" in d.message  # (not 'overlap')


def test_named_start_pose(write):
    path = behavior(write, "world: apartment\nrobot:\n  start: bedroom")
    first = trace(path, duration=0.1)[0]  # the pose at the start of step 0
    assert (first.x, first.y, first.theta) == (6.5, 1.2, pytest.approx(np.pi / 2))
    with pytest.raises(BehaviorFileError) as info:
        prepare(behavior(write, "world: apartment\nrobot:\n  start: bedrom"))
    assert "did you mean 'bedroom'" in info.value.diagnostics[0].message


def test_world_default_start_is_used_when_the_behavior_gives_none(write, world_file):
    path = world_file(GOOD.replace("default: {x: 2.0, y: 1.5}", "default: {x: 1.5, y: 2.0}"))
    first = trace(behavior(write), world=path, duration=0.1)[0]
    assert (first.x, first.y) == (1.5, 2.0)


def test_validate_command_accepts_world_files(world_file):
    good = world_file(GOOD, "good.yaml")
    bad = world_file(GOOD.replace("radius: 0.05", "radius: 0"), "bad.yaml")
    runner = CliRunner()
    assert runner.invoke(main, ["validate", good]).exit_code == 0
    result = runner.invoke(main, ["validate", bad])
    assert result.exit_code == 1
    assert "bad.yaml:5:" in result.output


def test_run_in_every_shipped_world_from_the_cli():
    runner = CliRunner()
    for name in ("lab", "furnished-lab", "apartment"):
        result = runner.invoke(
            main, ["run", "behaviors/fsm.yaml", "--world", name, "--duration", "5", "--json"]
        )
        assert result.exit_code == 0, result.output


def test_obstacle_across_the_notch_of_an_l_shaped_room(world_file):
    text = """\
    kind: world
    name: notch
    room: {points: [[0, 0], [8, 0], [8, 4.5], [5, 4.5], [5, 6], [0, 6]]}
    obstacles:
      - {type: polygon, name: wedge, points: [[5, 4.5], [8, 4.5], [5, 6]]}
    """
    (message,) = errors(world_file(text))
    assert ":5:5: obstacles[0]: obstacle 'wedge' reaches outside the room's walls" in message


def test_misspelt_keys_suggest_world_keys(world_file):
    text = GOOD.replace("starts:", "start:").replace("obstacles:", "obstacle:")
    found = errors(world_file(text))
    assert any("unknown key 'start' (did you mean 'starts'?)" in m for m in found)
    assert any("unknown key 'obstacle' (did you mean 'obstacles'?)" in m for m in found)


def test_world_option_path_is_relative_to_the_working_directory(write, tmp_path, monkeypatch):
    (tmp_path / "here.yaml").write_text(GOOD)
    path = behavior(write)
    monkeypatch.chdir(tmp_path)
    assert prepare(path, world="here.yaml").world.name == "test-room"
    sub = tmp_path / "sub"
    sub.mkdir()
    monkeypatch.chdir(sub)
    with pytest.raises(UsageError, match="not found"):
        prepare(path, world="here.yaml")


def test_a_huge_room_keeps_its_broad_phase_small(tmp_path):
    from roombactl.sim import geometry as geo
    from roombactl.sim.api import run

    world = tmp_path / "big.yaml"
    world.write_text(
        "kind: world\nname: big\nroom: {width: 2000, height: 2000}\n"
        "obstacles:\n  - {type: circle, name: c, center: [10, 10], radius: 0.5}\n"
        "starts:\n  default: {x: 3.2, y: 2.4, theta: 0}\n"
    )
    assert geo.Grid.cell_size((0, 0, 2000, 2000), 0.02) > 0.02
    result = run("behaviors/fsm.yaml", world=str(world), duration=5)
    assert result.steps == 300 and result.world == "big"


def test_a_behavior_without_a_world_runs_in_the_shipped_lab_with_its_starts(tmp_path):
    """No world: the lab as --world lab gives it, its `corner` start too (trial 101 #1:
    the built-in box had only `default`)."""
    from roombactl.sim.api import run

    path = tmp_path / "c.yaml"
    path.write_text(
        "kind: fsm\nname: c\nrobot: {start: corner}\ninitial: A\n"
        "states:\n  A:\n    drive: {linear: 0.1}\n"
    )
    result = run(str(path), duration=0.5)
    assert result.world == "lab"
    x, y, theta = run(str(path), duration=0.5, world="lab").final_pose
    assert result.final_pose == (x, y, theta) and (x, y) > (0.3, 0.3)
