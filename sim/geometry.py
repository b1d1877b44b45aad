"""2D geometry for worlds: shapes, polygon checks, and the collision and range-sensor
queries the generated simulation loop calls.

The loop stays fast by asking a uniform grid (the broad phase) which primitives lie
near the robot; most of the floor is near nothing, and there the loop never calls into
this module at all. Near walls and furniture, ``Collider.resolve`` pushes the robot disc
out of every primitive it touches along the minimum-translation direction.

Primitives are plain tuples, not objects, because they are read in the hot path:

- ``(EDGE_X, c, lo, hi, side)``: a one-sided room wall on the line x = c, spanning
  y in [lo, hi], the free floor on the side ``side`` (+1: x > c). ``EDGE_Y`` likewise.
  They are tested exactly as the lab's wall rule is written (``x - r <= c``, then
  ``x = c + r``), so a plain box gives bit-identical positions.
- ``(SEGMENT, ax, ay, bx, by, nx, ny)``: any other wall or obstacle edge, free side
  along the unit normal (nx, ny).
- ``(DISC, cx, cy, radius)``: a circular obstacle, or (radius 0) a reflex vertex of the
  room, which the robot can touch with its side at a doorway.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np


EDGE_X, EDGE_Y, SEGMENT, DISC = 0, 1, 2, 3

# A hit within this angle of straight ahead presses both halves of the bumper.
FRONT_HALF_ANGLE = math.radians(20.0)
_COS_FRONT = math.cos(FRONT_HALF_ANGLE)
BUMP_RIGHT, BUMP_LEFT, BUMP_BOTH = 1, 2, 3

# Resolution passes before giving up and staying at the step's start (a wedge).
MAX_PASSES = 4
PENETRATION_TOL = 1e-9

# The narrow phase and the wall sensor below call ``hypot`` by this global name: the
# compiled loop compiles these very functions with CPython's algorithm in its place
# (numba's math.hypot is libm's, which rounds otherwise: sim.fastpath.lib).
hypot = math.hypot

Point = tuple[float, float]


# -- shapes (what world files declare; what plots draw) ----------------------------------


@dataclass(frozen=True)
class Circle:
    """A round obstacle: a chair or table leg, a bin, a plant pot."""

    x: float
    y: float
    radius: float
    name: str = ""
    kind: str = "circle"

    def boundary(self, n: int = 48) -> list[Point]:
        """Vertices of the outline (for drawing)."""
        return [
            (
                self.x + self.radius * math.cos(2 * math.pi * i / n),
                self.y + self.radius * math.sin(2 * math.pi * i / n),
            )
            for i in range(n)
        ]

    def contains(self, xs, ys) -> np.ndarray:
        """Vectorised: True where a point lies inside (or on) the circle."""
        import numpy as np

        return (np.asarray(xs) - self.x) ** 2 + (np.asarray(ys) - self.y) ** 2 <= self.radius**2

    def bbox(self) -> tuple[float, float, float, float]:
        r = self.radius
        return (self.x - r, self.y - r, self.x + r, self.y + r)

    def patch(self, **style):
        """A matplotlib patch (matplotlib is imported only here)."""
        from matplotlib.patches import Circle as MplCircle

        return MplCircle((self.x, self.y), self.radius, **style)


@dataclass(frozen=True)
class Polygon:
    """A polygonal obstacle (a rectangle at any angle is one: sofa, bed, cabinet)."""

    points: tuple[Point, ...]
    name: str = ""
    kind: str = "polygon"  # "rectangle" when declared as one

    def boundary(self, n: int = 0) -> list[Point]:
        return list(self.points)

    def contains(self, xs, ys) -> np.ndarray:
        return points_in_polygon(self.points, xs, ys)

    def bbox(self) -> tuple[float, float, float, float]:
        xs = [p[0] for p in self.points]
        ys = [p[1] for p in self.points]
        return (min(xs), min(ys), max(xs), max(ys))

    def patch(self, **style):
        from matplotlib.patches import Polygon as MplPolygon

        return MplPolygon(self.points, closed=True, **style)


Shape = Circle | Polygon


def rectangle(cx: float, cy: float, width: float, height: float, angle: float = 0.0) -> list[Point]:
    """Corners (counter-clockwise) of a width x height rectangle centred on (cx, cy),
    rotated by ``angle`` radians. Axis-aligned ones keep exact coordinates."""
    hw, hh = width / 2, height / 2
    corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    if angle == 0.0:
        return [(cx + dx, cy + dy) for dx, dy in corners]
    c, s = math.cos(angle), math.sin(angle)
    return [(cx + c * dx - s * dy, cy + s * dx + c * dy) for dx, dy in corners]


# -- polygon predicates -----------------------------------------------------------------


def signed_area(points) -> float:
    """Positive for counter-clockwise vertex order."""
    total = 0.0
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x2, y2 = points[(i + 1) % n]
        total += x1 * y2 - x2 * y1
    return total / 2


def _orient(a: Point, b: Point, c: Point) -> float:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment(a: Point, b: Point, p: Point, eps: float = 1e-12) -> bool:
    return (
        min(a[0], b[0]) - eps <= p[0] <= max(a[0], b[0]) + eps
        and min(a[1], b[1]) - eps <= p[1] <= max(a[1], b[1]) + eps
    )


def segments_intersect(a: Point, b: Point, c: Point, d: Point, *, proper: bool = False) -> bool:
    """Whether segments ab and cd share a point (``proper``: cross at one interior point)."""
    o1, o2, o3, o4 = _orient(a, b, c), _orient(a, b, d), _orient(c, d, a), _orient(c, d, b)
    if ((o1 > 0 and o2 < 0) or (o1 < 0 and o2 > 0)) and (
        (o3 > 0 and o4 < 0) or (o3 < 0 and o4 > 0)
    ):
        return True
    if proper:
        return False
    return (
        (o1 == 0 and _on_segment(a, b, c))
        or (o2 == 0 and _on_segment(a, b, d))
        or (o3 == 0 and _on_segment(c, d, a))
        or (o4 == 0 and _on_segment(c, d, b))
    )


def self_crossing(points) -> tuple[int, int] | None:
    """The first pair of edges (by index) that cross or touch though not neighbours, or a
    repeated vertex; None for a simple polygon."""
    n = len(points)
    for i in range(n):
        a, b = points[i], points[(i + 1) % n]
        if a == b:
            return (i, i)
        for j in range(i + 1, n):
            if j == i + 1 or (i == 0 and j == n - 1):
                continue  # neighbours share a vertex by design
            c, d = points[j], points[(j + 1) % n]
            if segments_intersect(a, b, c, d):
                return (i, j)
    # Neighbouring edges folding back onto each other overlap along a line.
    for i in range(n):
        a, b, c = points[i - 1], points[i], points[(i + 1) % n]
        if _orient(a, b, c) == 0 and (
            (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) < 0
        ):
            return ((i - 1) % n, i)
    return None


def points_in_polygon(points, xs, ys) -> np.ndarray:
    """Vectorised even-odd test; points on an edge may fall either way."""
    import numpy as np

    xs = np.asarray(xs, dtype=float)
    ys = np.asarray(ys, dtype=float)
    inside = np.zeros(np.broadcast(xs, ys).shape, dtype=bool)
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x2, y2 = points[(i + 1) % n]
        if y1 == y2:
            continue
        crosses = (y1 > ys) != (y2 > ys)
        x_at = x1 + (ys - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (xs < x_at)
    return inside


def point_in_polygon(points, x: float, y: float) -> bool:
    """``points_in_polygon`` for one point, in plain floats: the same operations in the
    same order, so the same answer, without importing numpy (``validate`` checks the
    start pose with it)."""
    x, y = float(x), float(y)  # as numpy's float arrays
    inside = False
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x2, y2 = points[(i + 1) % n]
        if y1 == y2:
            continue
        if (y1 > y) != (y2 > y) and x < x1 + (y - y1) * (x2 - x1) / (y2 - y1):
            inside = not inside
    return inside


def distance_to_segment(px: float, py: float, a: Point, b: Point) -> float:
    ax, ay = a
    ex, ey = b[0] - ax, b[1] - ay
    length2 = ex * ex + ey * ey
    u = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * ex + (py - ay) * ey) / length2))
    return math.hypot(px - (ax + u * ex), py - (ay + u * ey))


def distance_to_boundary(points, x: float, y: float) -> float:
    n = len(points)
    return min(distance_to_segment(x, y, points[i], points[(i + 1) % n]) for i in range(n))


def shape_distance(shape: Shape, x: float, y: float) -> float:
    """Distance from a point to a shape (0 inside it)."""
    if isinstance(shape, Circle):
        return max(0.0, math.hypot(x - shape.x, y - shape.y) - shape.radius)
    if point_in_polygon(shape.points, x, y):
        return 0.0
    return distance_to_boundary(shape.points, x, y)


# -- primitives -------------------------------------------------------------------------


def ccw(points) -> list[Point]:
    pts = list(points)
    return pts if signed_area(pts) > 0 else pts[::-1]


def room_primitives(outline) -> list[tuple]:
    """One-sided walls of a room outline, plus its reflex vertices as zero-radius discs."""
    pts = ccw(outline)
    n = len(pts)
    prims: list[tuple] = []
    for i in range(n):
        (ax, ay), (bx, by) = pts[i], pts[(i + 1) % n]
        if ax == bx:  # vertical; counter-clockwise order puts the floor on the left
            side = 1 if by < ay else -1
            prims.append((EDGE_X, ax, min(ay, by), max(ay, by), side))
        elif ay == by:
            side = 1 if bx > ax else -1
            prims.append((EDGE_Y, ay, min(ax, bx), max(ax, bx), side))
        else:
            length = math.hypot(bx - ax, by - ay)
            prims.append((SEGMENT, ax, ay, bx, by, -(by - ay) / length, (bx - ax) / length))
    for i in range(n):
        if _orient(pts[i - 1], pts[i], pts[(i + 1) % n]) < 0:  # a corner poking into the room
            prims.append((DISC, pts[i][0], pts[i][1], 0.0))
    return prims


def shape_primitives(shape: Shape) -> list[tuple]:
    if isinstance(shape, Circle):
        return [(DISC, shape.x, shape.y, shape.radius)]
    pts = ccw(shape.points)
    n = len(pts)
    prims = []
    for i in range(n):
        (ax, ay), (bx, by) = pts[i], pts[(i + 1) % n]
        length = math.hypot(bx - ax, by - ay)
        # Counter-clockwise order: the outside (free side) is on the right.
        prims.append((SEGMENT, ax, ay, bx, by, (by - ay) / length, -(bx - ax) / length))
    return prims


def primitive_distance(prim: tuple, x: float, y: float) -> float:
    """Unsigned distance from a point to a primitive (broad-phase bookkeeping only)."""
    kind = prim[0]
    if kind == EDGE_X:
        return distance_to_segment(x, y, (prim[1], prim[2]), (prim[1], prim[3]))
    if kind == EDGE_Y:
        return distance_to_segment(x, y, (prim[2], prim[1]), (prim[3], prim[1]))
    if kind == SEGMENT:
        return distance_to_segment(x, y, (prim[1], prim[2]), (prim[3], prim[4]))
    return max(0.0, math.hypot(x - prim[1], y - prim[2]) - prim[3])


# -- the narrow phase: push-out and bumper sides -----------------------------------------


def _side_bits(ux: float, uy: float, theta: float) -> int:
    """Which bumper halves a contact in direction (ux, uy) from the centre presses."""
    norm = hypot(ux, uy)
    if norm == 0.0:
        return BUMP_BOTH
    hx, hy = math.cos(theta), math.sin(theta)
    if ux * hx + uy * hy >= _COS_FRONT * norm:
        return BUMP_BOTH
    return BUMP_LEFT if hx * uy - hy * ux > 0 else BUMP_RIGHT


def _resolve_once(
    x: float, y: float, theta: float, r: float, prims, members, a: int, b: int
) -> tuple[float, float, int, bool]:
    """One pass over the primitives ``prims[members[k]]``, a <= k < b: push out of each
    one touched, in order. Returns the new centre, the bumper bits, and whether anything
    was penetrated."""
    bits = 0
    deep = False
    for k in range(a, b):
        p = prims[members[k]]
        kind = p[0]
        if kind == EDGE_X:
            c, lo, hi, side = p[1], p[2], p[3], p[4]
            if lo <= y <= hi:
                if side > 0:
                    if x - r <= c and x > c:
                        deep |= c + r - x > PENETRATION_TOL
                        x = c + r
                        bits |= _side_bits(-1.0, 0.0, theta)
                elif x + r >= c and x < c:
                    deep |= x - (c - r) > PENETRATION_TOL
                    x = c - r
                    bits |= _side_bits(1.0, 0.0, theta)
        elif kind == EDGE_Y:
            c, lo, hi, side = p[1], p[2], p[3], p[4]
            if lo <= x <= hi:
                if side > 0:
                    if y - r <= c and y > c:
                        deep |= c + r - y > PENETRATION_TOL
                        y = c + r
                        bits |= _side_bits(0.0, -1.0, theta)
                elif y + r >= c and y < c:
                    deep |= y - (c - r) > PENETRATION_TOL
                    y = c - r
                    bits |= _side_bits(0.0, 1.0, theta)
        elif kind == SEGMENT:
            ax, ay, bx, by, nx, ny = p[1], p[2], p[3], p[4], p[5], p[6]
            s = (x - ax) * nx + (y - ay) * ny  # signed distance on the free side
            # Behind the edge means beyond the opposite face of a thin wall: that face
            # applies. (Sub-steps keep the centre out of every shape.)
            if s > r or s < 0.0:
                continue
            ex, ey = bx - ax, by - ay
            u = ((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey)
            u = 0.0 if u < 0.0 else 1.0 if u > 1.0 else u
            qx, qy = ax + u * ex, ay + u * ey
            dx, dy = x - qx, y - qy
            d = hypot(dx, dy)
            if d > r:
                continue
            if d == 0.0:
                dx, dy, d = nx, ny, 1.0
            deep |= r - d > PENETRATION_TOL
            x, y = qx + dx * (r / d), qy + dy * (r / d)
            bits |= _side_bits(-dx, -dy, theta)
        else:
            cx, cy, rad = p[1], p[2], p[3]
            reach = r + rad
            dx, dy = x - cx, y - cy
            if -reach <= dx <= reach and -reach <= dy <= reach:
                d = hypot(dx, dy)
                if d <= reach:
                    if d == 0.0:
                        dx, dy, d = 1.0, 0.0, 1.0
                    deep |= reach - d > PENETRATION_TOL
                    x, y = cx + dx * (reach / d), cy + dy * (reach / d)
                    bits |= _side_bits(-dx, -dy, theta)
    return x, y, bits, deep


def resolve(
    x: float,
    y: float,
    theta: float,
    px: float,
    py: float,
    r: float,
    prims,
    members,
    a: int,
    b: int,
    max_step: float,
) -> tuple[float, float, int]:
    """Move from (px, py) to (x, y) and push the disc of radius ``r`` out of every
    primitive ``prims[members[k]]``, a <= k < b (a grid cell's), it touches.
    Long moves are sub-stepped (each sub-step at most ``max_step``) so a thin wall is never
    jumped over. Returns the final centre and the bumper bits (0: no contact).

    Written in the subset of Python numba compiles (no for-else, no tuple-valued
    conditionals): ``sim.fastpath.lib`` compiles this very function for the fast engine."""
    dx, dy = x - px, y - py
    length = hypot(dx, dy)
    n = 1 if length <= max_step else math.ceil(length / max_step)
    bits = 0
    if n == 1:
        cx, cy = x, y
    else:
        cx, cy = px, py
    for _ in range(n):
        lx, ly = cx, cy  # the last resolved (valid) centre
        if n > 1:
            cx, cy = cx + dx / n, cy + dy / n
        wedged = True
        for _ in range(MAX_PASSES):
            cx, cy, hit, deep = _resolve_once(cx, cy, theta, r, prims, members, a, b)
            bits |= hit
            if not deep:
                wedged = False
                break
        if wedged:
            # Wedged between shapes closer than the robot's diameter: stay put.
            if n == 1:
                return px, py, bits
            return lx, ly, bits
    return cx, cy, bits


# -- the right-side range sensor ---------------------------------------------------------


def ray_distance(ox: float, oy: float, dx: float, dy: float, prims, max_range: float) -> float:
    """Distance along the unit ray (ox, oy) + t (dx, dy) to the first primitive hit, or
    inf beyond ``max_range``. Zero-radius discs (room vertices) are covered by the walls."""
    return ray_among(ox, oy, dx, dy, prims, range(len(prims)), 0, len(prims), max_range)


def wall_reading(
    x: float,
    y: float,
    theta: float,
    radius: float,
    prims,
    members,
    a: int,
    b: int,
    max_range: float,
) -> float:
    """The wall sensor's reading at pose (x, y, theta): the range, up to ``max_range``, to
    the first primitive ``prims[members[k]]``, a <= k < b, straight out of the right side
    of a robot of ``radius``."""
    dx, dy = math.sin(theta), -math.cos(theta)
    return ray_among(x + radius * dx, y + radius * dy, dx, dy, prims, members, a, b, max_range)


def ray_among(
    ox: float, oy: float, dx: float, dy: float, prims, members, a: int, b: int, max_range: float
) -> float:
    """``ray_distance`` over the primitives ``prims[members[k]]``, a <= k < b (compiled for
    the fast engine too, as ``resolve``)."""
    best = math.inf
    for k in range(a, b):
        p = prims[members[k]]
        kind = p[0]
        t = math.inf
        if kind == EDGE_X:
            if dx != 0.0:
                t = (p[1] - ox) / dx
                if not p[2] <= oy + t * dy <= p[3]:
                    t = math.inf
        elif kind == EDGE_Y:
            if dy != 0.0:
                t = (p[1] - oy) / dy
                if not p[2] <= ox + t * dx <= p[3]:
                    t = math.inf
        elif kind == SEGMENT:
            ax, ay = p[1], p[2]
            ex, ey = p[3] - ax, p[4] - ay
            denom = dx * ey - dy * ex
            if denom != 0.0:
                wx, wy = ax - ox, ay - oy
                u = (wx * dy - wy * dx) / denom
                if -1e-12 <= u <= 1.0 + 1e-12:
                    t = (wx * ey - wy * ex) / denom
        elif p[3] > 0.0:
            fx, fy = ox - p[1], oy - p[2]
            half = fx * dx + fy * dy
            c = fx * fx + fy * fy - p[3] * p[3]
            disc = half * half - c
            if disc >= 0.0:
                root = math.sqrt(disc)
                t = -half - root
                if t < -1e-9:
                    t = -half + root if c > 0.0 else 0.0
                if c <= 0.0:
                    t = 0.0  # the sensor is inside or on the obstacle
        if -1e-9 <= t < best:
            best = t
    if best > max_range:
        return math.inf
    return best if best > 0.0 else 0.0


# -- the broad phase --------------------------------------------------------------------


MAX_GRID_CELLS = 2_000_000


@dataclass
class Grid:
    """A uniform grid over the room's bounding box: cell -> primitives within ``reach``
    of any point of the cell. Cell index = ix * ny + iy, with one cell of padding."""

    x0: float
    y0: float
    inv: float  # 1 / cell size
    ny: int
    cells: list[tuple]

    @staticmethod
    def layout(bounds, cell: float) -> tuple[float, float, float, int, int]:
        """(x0, y0, 1 / cell, nx, ny) of the grid over ``bounds``, padded by one cell."""
        xmin, ymin, xmax, ymax = bounds
        nx = math.ceil((xmax - xmin) / cell) + 3
        ny = math.ceil((ymax - ymin) / cell) + 3
        return (xmin - cell, ymin - cell, 1.0 / cell, nx, ny)

    @classmethod
    def cell_size(cls, bounds, cell: float) -> float:
        """``cell``, doubled until the grid has at most MAX_GRID_CELLS cells: a huge room
        would need billions (lookups stay exact, each cell just lists more primitives)."""
        while math.prod(cls.layout(bounds, cell)[3:]) > MAX_GRID_CELLS:
            cell *= 2
        return cell

    @classmethod
    def build(cls, prims, bounds, cell: float, reach: float) -> Grid:
        import numpy as np

        cell = cls.cell_size(bounds, cell)
        x0, y0, _, nx, ny = cls.layout(bounds, cell)
        # A primitive belongs to a cell when it is within reach of the cell's centre plus
        # half the cell's diagonal: conservative, so no contact is ever missed.
        limit = reach + cell * math.sqrt(0.5) + 1e-9
        members: dict[int, list[tuple]] = {}
        for p in prims:
            # Only the cells around the primitive's bounding box can be near it.
            bx0, by0, bx1, by1 = _prim_bbox(p)
            i0 = max(0, int((bx0 - limit - x0) / cell))
            i1 = min(nx, int((bx1 + limit - x0) / cell) + 1)
            j0 = max(0, int((by0 - limit - y0) / cell))
            j1 = min(ny, int((by1 + limit - y0) / cell) + 1)
            cx = x0 + (np.arange(i0, i1) + 0.5) * cell
            cy = y0 + (np.arange(j0, j1) + 0.5) * cell
            gx, gy = np.meshgrid(cx, cy, indexing="ij")
            ii, jj = np.nonzero(_distances(p, gx, gy) <= limit)
            for index in ((ii + i0) * ny + (jj + j0)).tolist():
                members.setdefault(index, []).append(p)
        cells: list[tuple] = [()] * (nx * ny)
        for index, near in members.items():
            cells[index] = tuple(near)
        return cls(x0, y0, 1.0 / cell, ny, cells)

    def index(self, x: float, y: float) -> int:
        return int((x - self.x0) * self.inv) * self.ny + int((y - self.y0) * self.inv)

    def occupancy(self) -> float:
        """Fraction of cells with something near (how often the loop calls the narrow phase)."""
        return sum(1 for c in self.cells if c) / len(self.cells)


def _prim_bbox(p: tuple) -> tuple[float, float, float, float]:
    kind = p[0]
    if kind == EDGE_X:
        return (p[1], p[2], p[1], p[3])
    if kind == EDGE_Y:
        return (p[2], p[1], p[3], p[1])
    if kind == SEGMENT:
        return (min(p[1], p[3]), min(p[2], p[4]), max(p[1], p[3]), max(p[2], p[4]))
    return (p[1] - p[3], p[2] - p[3], p[1] + p[3], p[2] + p[3])


def _distances(p: tuple, gx: np.ndarray, gy: np.ndarray) -> np.ndarray:
    """Vectorised ``primitive_distance`` over arrays of points."""
    import numpy as np

    kind = p[0]
    if kind == DISC:
        return np.maximum(0.0, np.hypot(gx - p[1], gy - p[2]) - p[3])
    if kind == EDGE_X:
        (ax, ay), (bx, by) = (p[1], p[2]), (p[1], p[3])
    elif kind == EDGE_Y:
        (ax, ay), (bx, by) = (p[2], p[1]), (p[3], p[1])
    else:
        (ax, ay), (bx, by) = (p[1], p[2]), (p[3], p[4])
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    u = np.clip(((gx - ax) * ex + (gy - ay) * ey) / length2, 0.0, 1.0)
    return np.hypot(gx - (ax + u * ex), gy - (ay + u * ey))
