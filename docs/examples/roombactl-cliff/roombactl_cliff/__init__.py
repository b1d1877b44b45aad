"""An example roombactl extension.

* ``smoothstep(edge0, edge1, x)``: 0 below edge0, 1 above edge1, a smooth S in between
  (a pure function of numbers: roombactl checks its arity like a built-in's).
* ``cliff`` (bool): true when the floor ends just ahead of the robot, as a Roomba's
  downward-looking cliff sensors see a stair edge. In the simulator the room's outline is
  the edge of the floor: three sensors (straight ahead and ``CLIFF_SPREAD`` to either
  side) look ``CLIFF_LOOKAHEAD`` beyond the body's edge; any of them off the floor is a
  cliff.
* ``front_distance`` (number): distance from the front of the body to the nearest wall
  or obstacle straight ahead, up to ``FRONT_RANGE`` (inf beyond).

On a real robot (``roombactl.Controller``) both sensors are read as the attributes
``robot.cliff`` and ``robot.front_distance`` of your robot object.
"""

from __future__ import annotations

import math

from roombactl import Function, Sensor
from roombactl.sim import geometry

CLIFF_LOOKAHEAD = 0.03  # metres beyond the body's edge
CLIFF_SPREAD = math.radians(60)  # the side sensors' angle from straight ahead
FRONT_RANGE = 1.0  # metres


def _smoothstep(edge0: float, edge1: float, x: float) -> float:
    if edge1 == edge0:
        return 0.0 if x < edge0 else 1.0
    u = min(max((x - edge0) / (edge1 - edge0), 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


smoothstep = Function("smoothstep", 3, 3, "smoothstep(edge0, edge1, x): smooth 0 -> 1", _smoothstep)


def _inside(outline: tuple, x: float, y: float) -> bool:
    """Even-odd test, in plain Python: it runs once per sensor per step."""
    inside = False
    x1, y1 = outline[-1]
    for x2, y2 in outline:
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
        x1, y1 = x2, y2
    return inside


def _simulate_cliff(world, radius: float):
    outline = tuple(world.outline)
    reach = radius + CLIFF_LOOKAHEAD
    angles = (0.0, CLIFF_SPREAD, -CLIFF_SPREAD)

    def cliff(x: float, y: float, theta: float) -> bool:
        for a in angles:
            if not _inside(
                outline, x + reach * math.cos(theta + a), y + reach * math.sin(theta + a)
            ):
                return True
        return False

    return cliff


def _simulate_front(world, radius: float):
    prims = tuple(world.primitives())

    def front_distance(x: float, y: float, theta: float) -> float:
        dx, dy = math.cos(theta), math.sin(theta)
        ox, oy = x + radius * dx, y + radius * dy
        return geometry.ray_distance(ox, oy, dx, dy, prims, FRONT_RANGE)

    return front_distance


cliff = Sensor("cliff", "bool", "true when the floor ends just ahead of the robot", _simulate_cliff)
front_distance = Sensor(
    "front_distance",
    "number",
    f"distance ahead to the nearest wall or obstacle, up to {FRONT_RANGE:g} m; inf beyond",
    _simulate_front,
)
