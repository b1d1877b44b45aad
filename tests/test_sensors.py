"""Side bumpers and the right-side wall sensor, read in crafted poses, directly and through
the generated simulation loop."""

from __future__ import annotations

import math

import pytest
from roombactl.sim import geometry as geo
from roombactl.sim.api import trace_records
from roombactl.sim.world import LAB, World

R = 0.17
BOTH, LEFT, RIGHT = geo.BUMP_BOTH, geo.BUMP_LEFT, geo.BUMP_RIGHT


def touching_east_wall(theta: float) -> int:
    """Bumper bits of a robot pressed 1 cm into the lab's east wall, heading ``theta``."""
    return LAB.collide(6.4 - R + 0.01, 2.4, theta)[2]


@pytest.mark.parametrize(
    ("heading_deg", "bits"),
    [
        (0, BOTH),  # head-on
        (19, BOTH),  # within 20 degrees of straight ahead
        (-19, BOTH),
        (21, RIGHT),  # the wall is now to the right of the heading
        (-21, LEFT),
        (80, RIGHT),
        (-80, LEFT),
        (150, RIGHT),  # backing into it: still the side it is on
        (-150, LEFT),
    ],
)
def test_side_bumpers_follow_the_contact_direction(heading_deg, bits):
    assert touching_east_wall(math.radians(heading_deg)) == bits


def test_contact_on_an_obstacle_sets_the_side_it_is_on():
    w = World(obstacles=(geo.Circle(3.0, 2.0, 0.1),))
    # The leg is at 45 degrees to the left of a robot heading +x.
    d = R + 0.1 - 0.01
    x, y = 3.0 - d * math.cos(math.radians(45)), 2.0 - d * math.sin(math.radians(45))
    assert w.collide(x, y, 0.0)[2] == LEFT
    assert w.collide(x, y, math.radians(90))[2] == RIGHT
    assert w.collide(x, y, math.radians(45))[2] == BOTH


def test_two_contacts_in_a_corner_press_both_halves():
    # Facing the north-east corner diagonally: east wall on the right, north on the left.
    assert LAB.collide(6.4 - R + 0.01, 4.8 - R + 0.01, math.radians(45))[2] == BOTH
    # Heading north along the east wall into the corner: north wall ahead (both).
    assert LAB.collide(6.4 - R + 0.01, 4.8 - R + 0.01, math.radians(90))[2] == BOTH


def test_free_robot_has_no_contact():
    assert LAB.collide(3.2, 2.4, 0.3) == (3.2, 2.4, 0)


# -- wall sensor --------------------------------------------------------------------------


def test_wall_sensor_reads_the_gap_on_the_right():
    # Heading +x along the south wall, 10 cm of gap between the right side and the wall.
    assert LAB.sense(1.0, R + 0.1, 0.0) == pytest.approx(0.1)
    assert LAB.sense(1.0, R + 0.3, 0.0) == pytest.approx(0.3)


def test_wall_sensor_is_inf_beyond_its_range_and_on_the_left():
    assert LAB.sense(1.0, R + 0.31, 0.0) == math.inf
    assert LAB.sense(3.2, 2.4, 0.0) == math.inf
    # Same pose facing the other way: the wall is on the left, and nothing is on the right.
    assert LAB.sense(1.0, R + 0.1, math.pi) == math.inf


def test_wall_sensor_touching_reads_zero():
    assert LAB.sense(1.0, R, 0.0) == pytest.approx(0.0, abs=1e-12)


def test_wall_sensor_is_a_ray_out_of_the_right_side():
    # At 30 degrees to the wall, the ray meets it further away than the gap.
    theta = math.radians(30)
    gap = 0.1
    y = R / math.cos(theta) + gap  # the sensor point sits gap m above the wall ...
    sensor_y = y - R * math.cos(theta)
    assert LAB.sense(1.0, y, theta) == pytest.approx(sensor_y / math.cos(theta))


def test_wall_sensor_sees_obstacles():
    w = World(
        obstacles=(
            geo.Circle(3.0, 2.0, 0.1),
            geo.Polygon(tuple(geo.rectangle(5.0, 2.0, 0.4, 0.4)), "box", "rectangle"),
        )
    )
    # The leg straight to the right of a robot heading +x, 5 cm from its side.
    assert w.sense(3.0, 2.0 + 0.1 + 0.05 + R, 0.0) == pytest.approx(0.05)
    # The box's north face, 0.2 m from the side of a robot heading +x ...
    assert w.sense(5.0, 2.2 + 0.2 + R, 0.0) == pytest.approx(0.2)
    # ... and out of sight of the same robot heading -x (its right is then +y).
    assert w.sense(5.0, 2.2 + 0.2 + R, math.pi) == math.inf


# -- through the loop ----------------------------------------------------------------------

SIDES = """
kind: fsm
name: sides
robot:
  sensors: [bumper, bumper_left, bumper_right]
  start: {{x: {x}, y: {y}, theta: {theta}}}
initial: Drive
states:
  Drive:
    drive: {{linear: 0.5, angular: 0}}
    transitions:
      - {{when: bumper_left and bumper_right, to: Both}}
      - {{when: bumper_left, to: Left}}
      - {{when: bumper_right, to: Right}}
  Both: {{drive: {{linear: 0, angular: 0}}}}
  Left: {{drive: {{linear: 0, angular: 0}}}}
  Right: {{drive: {{linear: 0, angular: 0}}}}
"""


@pytest.mark.parametrize(
    ("theta", "expected"),
    [("0", "Both"), ("pi / 3", "Left"), ("-pi / 3", "Right")],
)
def test_loop_sets_side_bumpers(write, theta, expected):
    # Heading at the east wall; at 60 degrees it grazes the north or south wall first.
    y = {"0": 2.4, "pi / 3": 4.3, "-pi / 3": 0.5}[theta]
    path = write(SIDES.format(x=5.9, y=y, theta=theta))
    rows = trace_records(path, duration=3.0)
    assert rows[-1][8] == expected


WALL = """
kind: fsm
name: wall
robot:
  sensors: [bumper, wall_distance]
  start: {{x: 1.0, y: {y}, theta: 0}}
initial: Look
states:
  Look:
    drive: {{linear: 0.1, angular: 0}}
    transitions:
      - {{when: wall_distance < 0.15, to: Near}}
      - {{when: wall_distance <= 0.3, to: InRange}}
      - {{when: time > 0.5, to: Nothing}}
  Near: {{}}
  InRange: {{}}
  Nothing: {{}}
"""


@pytest.mark.parametrize(
    ("y", "expected"), [(R + 0.1, "Near"), (R + 0.25, "InRange"), (2.4, "Nothing")]
)
def test_loop_reads_the_wall_sensor(write, y, expected):
    rows = trace_records(write(WALL.format(y=y)), duration=1.0)
    assert rows[-1][8] == expected
    # The sensor reads the start pose already: the first tick sees the wall.
    if expected == "Near":
        assert rows[0][8] == "Near"
