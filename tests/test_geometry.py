"""Collision geometry: contact with circles, segments and polygons, the push-out
direction, polygon vertex corner cases, the broad phase, and no tunnelling."""

from __future__ import annotations

import itertools
import math
import random

import pytest
from roombactl.sim import geometry as geo
from roombactl.sim.api import run, trace_records
from roombactl.sim.world import GRID_CELL, World

R = 0.17


def world_with(*obstacles, outline=None) -> World:
    return World(
        name="t", width=10.0, height=10.0, obstacles=tuple(obstacles), outline=outline or ()
    )


def square(cx, cy, side=1.0, angle=0.0) -> geo.Polygon:
    return geo.Polygon(tuple(geo.rectangle(cx, cy, side, side, angle)), "box", "rectangle")


# -- circles ------------------------------------------------------------------------------


def test_circle_contact_pushes_along_the_centre_line():
    w = world_with(geo.Circle(5.0, 5.0, 0.2))
    # Overlapping the leg by 2 cm at 30 degrees from it.
    d = R + 0.2 - 0.02
    x, y = 5.0 + d * math.cos(math.radians(30)), 5.0 + d * math.sin(math.radians(30))
    nx, ny, bits = w.collide(x, y)
    assert bits
    assert math.hypot(nx - 5.0, ny - 5.0) == pytest.approx(R + 0.2)
    assert math.atan2(ny - 5.0, nx - 5.0) == pytest.approx(math.radians(30))


def test_circle_touching_counts_as_contact_and_clear_does_not():
    w = world_with(geo.Circle(5.0, 5.0, 0.2))
    assert w.collide(5.0 + R + 0.2 - 1e-12, 5.0)[2]  # touching, like the lab's walls
    assert w.collide(5.0 + R + 0.2 + 1e-6, 5.0) == (5.0 + R + 0.2 + 1e-6, 5.0, 0)


# -- segments and polygons ----------------------------------------------------------------


def test_polygon_face_contact_pushes_along_the_face_normal():
    w = world_with(square(5.0, 5.0))  # faces at x = 4.5 and 5.5, y = 4.5 and 5.5
    x, y, bits = w.collide(4.5 - R + 0.03, 5.2)
    assert bits
    assert (x, y) == pytest.approx((4.5 - R, 5.2))


def test_rotated_rectangle_face_normal():
    angle = math.radians(30)
    w = world_with(square(5.0, 5.0, 1.0, angle))
    normal = (math.cos(angle), math.sin(angle))  # the +x face, rotated
    depth = 0.5 + R - 0.04  # 4 cm inside
    x, y, bits = w.collide(5.0 + depth * normal[0], 5.0 + depth * normal[1])
    assert bits
    assert math.hypot(x - 5.0, y - 5.0) == pytest.approx(0.5 + R)
    assert math.atan2(y - 5.0, x - 5.0) == pytest.approx(angle)


def test_convex_vertex_pushes_radially_from_the_corner():
    w = world_with(square(5.0, 5.0))
    corner = (5.5, 5.5)
    d = R - 0.02
    x, y, bits = w.collide(corner[0] + d / math.sqrt(2), corner[1] + d / math.sqrt(2) * 1.0)
    assert bits
    assert math.hypot(x - corner[0], y - corner[1]) == pytest.approx(R)
    assert x - corner[0] == pytest.approx(y - corner[1])  # still on the diagonal


def test_concave_corner_of_an_l_shaped_obstacle_pushes_out_of_both_edges():
    # An L: the notch's corner is at (5, 5), its edges run to +x and +y.
    shape = geo.Polygon(((4, 4), (7, 4), (7, 5), (5, 5), (5, 7), (4, 7)), "L")
    w = world_with(shape)
    x, y, bits = w.collide(5.0 + R - 0.03, 5.0 + R - 0.05)
    assert bits
    assert x == pytest.approx(5.0 + R)
    assert y == pytest.approx(5.0 + R)


def test_reflex_room_vertex_is_a_contact_point():
    # An L-shaped room; the corner at (5, 5) pokes into the floor (a doorway's jamb).
    outline = ((0, 0), (10, 0), (10, 5), (5, 5), (5, 10), (0, 10))
    w = world_with(outline=outline)
    d = R - 0.03
    x, y, bits = w.collide(5.0 + d * math.cos(0.9), 5.0 + d * math.sin(0.9))
    assert bits
    assert math.hypot(x - 5.0, y - 5.0) == pytest.approx(R)
    # Along the wall that ends there, the face pushes straight out.
    x, y, bits = w.collide(5.0 - R + 0.02, 7.0)
    assert bits
    assert (x, y) == (5.0 - R, 7.0)


def test_room_polygon_with_slanted_wall():
    outline = ((0, 0), (10, 0), (10, 10), (0, 4))  # the left wall slants
    w = world_with(outline=outline)
    length = math.hypot(10, 6)
    inward = (6 / length, -10 / length)  # normal of the edge (10,10)->(0,4), into the room
    foot = (5.0, 7.0)  # on that wall
    x, y, bits = w.collide(foot[0] + inward[0] * (R - 0.05), foot[1] + inward[1] * (R - 0.05))
    assert bits
    assert geo.distance_to_segment(x, y, (10, 10), (0, 4)) == pytest.approx(R)


def test_wedge_narrower_than_the_robot_keeps_the_start_position():
    legs = (geo.Circle(5.0, 5.0, 0.02), geo.Circle(5.0, 5.3, 0.02))  # 0.28 m gap
    w = world_with(*legs)
    x, y, bits = w.collide(5.0, 5.15, start=(4.7, 5.15))
    assert bits
    assert (x, y) != pytest.approx((5.0, 5.15))
    for leg in legs:
        assert math.hypot(x - leg.x, y - leg.y) >= R + leg.radius - 1e-6


# -- the lab's box through the generic path ------------------------------------------------


def test_box_walls_clamp_like_the_lab_rule():
    w = World()
    prims = w.primitives()
    for x, y in [(0.1, 2.0), (6.35, 2.0), (3.0, 0.16), (3.0, 4.79), (0.05, 0.05), (6.39, 4.7)]:
        nx, ny, bits = geo.resolve(
            x, y, 0.0, x, y, R, prims, range(len(prims)), 0, len(prims), R / 2
        )
        ex = R if x - R <= 0.0 else (6.4 - R if x + R >= 6.4 else x)
        ey = R if y - R <= 0.0 else (4.8 - R if y + R >= 4.8 else y)
        assert (nx, ny) == (ex, ey)  # bit for bit
        assert bits


# -- broad phase ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["furnished-lab", "apartment"])
def test_grid_candidates_give_the_same_answer_as_every_primitive(name):
    from roombactl.sim.world import load_world

    w = load_world(name)
    b = w.bindings(R, 1 / 60)
    grid, prims = b["W_G"], w.primitives()
    x0, y0, inv, _, ny = geo.Grid.layout(w.bounds, GRID_CELL)
    rng = random.Random(7)
    x_lo, y_lo, x_hi, y_hi = w.bounds
    checked = 0
    while checked < 3000:
        x, y = rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)
        if w.clearance(x, y)[0] < R - 1 / 60:
            continue  # deeper than one step can reach
        cell = grid[int((x - x0) * inv) * ny + int((y - y0) * inv)]
        full = geo.resolve(x, y, 0.3, x, y, R, prims, range(len(prims)), 0, len(prims), R / 2)
        fast = (
            geo.resolve(x, y, 0.3, x, y, R, prims, cell, 0, len(cell), R / 2) if cell else (x, y, 0)
        )
        assert fast == pytest.approx(full)
        assert bool(fast[2]) == bool(full[2])
        checked += 1


def test_most_of_a_furnished_floor_is_near_nothing():
    from roombactl.sim.world import load_world

    cells = load_world("furnished-lab").bindings(R, 1 / 60)["W_G"]
    assert sum(1 for c in cells if not c) > 0.5 * len(cells)


# -- no tunnelling -------------------------------------------------------------------------

THIN_WALL = """
kind: fsm
name: ram
robot: {{max_linear_speed: {vmax}, start: {{x: 1.0, y: 1.5}}}}
world:
  name: thin-wall
  room: {{width: 6.0, height: 3.0}}
  obstacles:
    - {{type: rectangle, name: foil, center: [3.0, 1.5], size: [0.01, 2.0]}}
initial: Go
states:
  Go:
    drive: {{linear: {vmax}, angular: 0.0}}
"""


@pytest.mark.parametrize("vmax", [1.0, 25.0, 200.0])
def test_no_tunnelling_through_a_1cm_wall_at_max_speed(write, vmax):
    path = write(THIN_WALL.format(vmax=vmax))  # starts left of the foil, heading at it
    rows = trace_records(path, duration=5.0)
    xs = [row[2] for row in rows]
    assert max(xs) <= 3.0 - 0.005 - R + 1e-9
    assert max(xs) == pytest.approx(3.0 - 0.005 - R)
    assert any(row[7] for row in rows)  # the bumper saw it


def test_fast_robot_also_never_leaves_the_room(write):
    path = write(THIN_WALL.format(vmax=200.0).replace("angular: 0.0", "angular: 1.3"))
    result = run(path, duration=20.0)
    x, y, _ = result.final_pose
    assert R - 1e-9 <= x <= 6.0 - R + 1e-9
    assert R - 1e-9 <= y <= 3.0 - R + 1e-9


# -- polygon predicates --------------------------------------------------------------------


def test_self_crossing_detection():
    assert geo.self_crossing([(0, 0), (1, 0), (1, 1), (0, 1)]) is None
    assert geo.self_crossing([(0, 0), (1, 1), (1, 0), (0, 1)]) is not None  # a bow tie
    assert geo.self_crossing([(0, 0), (2, 0), (1, 0), (1, 1)]) is not None  # folds back
    assert geo.self_crossing([(0, 0), (1, 0), (1, 0), (0, 1)]) is not None  # repeated point


def test_points_in_polygon_is_vectorised():
    import numpy as np

    pts = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]  # an L
    xs = np.array([0.5, 1.5, 1.5, 3.0])
    ys = np.array([1.5, 0.5, 1.5, 0.5])
    assert geo.points_in_polygon(pts, xs, ys).tolist() == [True, True, False, False]


def test_one_point_in_polygon_answers_as_the_vectorised_test():
    """point_in_polygon is plain floats (validate does not import numpy): on vertices,
    edges, horizontal edges and random points it answers as points_in_polygon does."""
    import numpy as np

    rng = random.Random(3)
    shapes = [
        [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)],  # an L, integer corners
        [(0.1, 0.2), (3.7, 0.2), (2.2, 2.9), (1.1, 1.3)],
        [(rng.uniform(-5, 5), rng.uniform(-5, 5)) for _ in range(9)],  # may cross itself
    ]
    for pts in shapes:
        probes = list(pts)  # the vertices, the edges' midpoints, random points
        probes += [((a[0] + b[0]) / 2, (a[1] + b[1]) / 2) for a, b in itertools.pairwise(pts)]
        probes += [(rng.uniform(-6, 6), rng.uniform(-6, 6)) for _ in range(500)]
        xs, ys = np.array([p[0] for p in probes]), np.array([p[1] for p in probes])
        expected = geo.points_in_polygon(pts, xs, ys).tolist()
        assert [geo.point_in_polygon(pts, x, y) for x, y in probes] == expected


@pytest.mark.parametrize("path", ["behaviors/fsm.yaml", "behaviors/bt.yaml"])
def test_generic_path_in_the_lab_is_bit_identical_to_the_inline_rule(path):
    """A behavior reading the side sensors takes the generic collision path even in the
    lab's box; its positions must not differ in the last bit."""
    import dataclasses

    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.api import prepare
    from roombactl.sim.runner import simulate

    prepared = prepare(path)
    compiled = compile_behavior(prepared.behavior)
    generic = dataclasses.replace(
        compiled, sensors_read=compiled.sensors_read | {"bumper_left", "wall_distance"}
    )
    assert prepared.world.contact_code(0.17, [], [], compiled.sensors_read, step=1 / 60) != (
        prepared.world.contact_code(0.17, [], [], generic.sensors_read, step=1 / 60)
    )
    for seed in (0, 1):
        rows = []
        for c in (compiled, generic):
            out: list[tuple] = []
            simulate(
                c,
                prepared.world,
                prepared.behavior.robot,
                steps=7200,
                seed=seed,
                sink=lambda *a, out=out: out.append(a[:7]),
            )
            rows.append(out)
        assert rows[0] == rows[1]
        assert any(row[6] for row in rows[0])  # the walls were hit
