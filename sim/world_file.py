"""World files: loaded and located like behavior files, shape-checked by the pydantic
models of ``world_model``, then checked geometrically. Every problem is reported at
once as ``FILE:LINE:COL: path: message``."""

from __future__ import annotations

from collections.abc import Collection
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError
from roombactl.engine import limits
from roombactl.engine.errors import BehaviorFileError, Diagnostic, in_reading_order
from roombactl.engine.expressions import ExpressionError, constant_number
from roombactl.engine.loader import Loaded, PathKey, SourceMap, Spot, describe, load_file
from roombactl.engine.validate import DEFAULT_ROBOT, pydantic_diagnostics, salvage_fields

from . import geometry as geo
from . import world_model
from .world import World, start_problem
from .world_model import (
    CircleObstacle,
    PolygonObstacle,
    PolygonRoom,
    RectangleObstacle,
    WorldSpec,
)

# A world file on its own is checked for the lab's robot; see world.load_world for the
# radius a behavior's world is checked with.
DEFAULT_RADIUS = DEFAULT_ROBOT.radius
TOLERANCE = 1e-9


def is_world(data: Any) -> bool:
    """Whether a parsed document is a world file: its top-level ``kind`` is ``world``,
    however the YAML spells it (quoted, flow style). Decided on the parsed value, never
    the text: a behavior's inline world or description may hold the line ``kind: world``."""
    return isinstance(data, dict) and data.get("kind") == "world"


def load_world_file(path: str | Path, *, radius: float = DEFAULT_RADIUS) -> World:
    """A world file, checked (start poses for a robot of ``radius``): its load's problems
    (duplicate keys, refused tags) are reported with every other mistake in it, in one
    pass, as a behavior file's are."""
    return check_loaded(load_file(path, salvage=True), radius=radius)


def invalid_world(error: BehaviorFileError, source: SourceMap, ref: str) -> BehaviorFileError:
    """The errors of the world file a behavior's ``world:`` names, and one of the behavior's
    own at that key: a behavior in a world that cannot be built is not checked, and said
    so (validate gave the world's errors alone, not a line for the behavior)."""
    n = len(error.diagnostics)
    why = f"world file {ref!r} is invalid ({n} error{'s' * (n != 1)} in it)"
    line = source.diagnostic(("world",), f"{why}: this behavior cannot be checked", key=True)
    return BehaviorFileError([*error.diagnostics, line])


def check_loaded(loaded: Loaded, *, radius: float = DEFAULT_RADIUS) -> World:
    """The world of a parsed world file (see load_world_file). A behavior file given as
    one is that one mistake, at its kind, not the world's every missing key."""
    kind = loaded.data.get("kind") if isinstance(loaded.data, dict) else None
    if kind in ("fsm", "bt"):
        raise BehaviorFileError(
            [
                loaded.source.diagnostic(
                    ("kind",),
                    f"this is a behavior file (kind: {kind}), not a world file (kind: world): "
                    "run it, or give a world file or a shipped world's name",
                )
            ]
        )
    return loaded.checked(lambda: build_world(loaded.data, loaded.source, radius=radius))


def build_world(
    data: Any, source: SourceMap, prefix: PathKey = (), *, radius: float = DEFAULT_RADIUS
) -> World:
    """Check one world document (or the inline mapping at ``prefix`` of a behavior file);
    its start poses must leave room for a robot of ``radius``."""
    if not isinstance(data, dict):
        got = "a list" if isinstance(data, list) else f"a single value ({describe(data):.40})"
        raise BehaviorFileError([source.diagnostic(prefix, f"a world is a mapping, got {got}")])
    checker = _Checker(source, prefix, radius)
    flawed: set[int] = set()
    try:
        spec = WorldSpec.model_validate(data)
        fields = {name: getattr(spec, name) for name in WorldSpec.model_fields}
    except ValidationError as exc:
        # The parts that pass are still checked below, so that one round of fixes mends
        # the whole file: a bad obstacle must not hide a bad room.
        checker.errors += pydantic_diagnostics(
            exc, data, source, prefix, known_keys=_WORLD_KEYS, model=WorldSpec
        )
        fields = salvage_fields(WorldSpec, data)
        # Obstacles salvaged with a bad field left at its default (an angle, say): their
        # numbers are still checked, but not where they stand, which the default decides.
        flawed = {
            loc[1]
            for err in exc.errors()
            if len(loc := err["loc"]) > 2 and loc[0] == "obstacles" and isinstance(loc[1], int)
        }
    world = checker.world(fields, flawed)
    if checker.errors or world is None:
        raise BehaviorFileError(in_reading_order(checker.errors))
    return world


_WORLD_KEYS = sorted(
    {
        name
        for model in vars(world_model).values()
        if isinstance(model, type) and issubclass(model, BaseModel)
        for name in model.model_fields
    }
)


class _Checker:
    def __init__(self, source: SourceMap, prefix: PathKey, radius: float) -> None:
        self.source, self.prefix, self.radius = source, prefix, radius
        self.errors: list[Diagnostic] = []

    def error(self, path: PathKey, message: str, spot: Spot | None = None) -> None:
        self.errors.append(self.source.diagnostic((*self.prefix, *path), message, spot=spot))

    def number(self, value: Any, path: PathKey, field: str) -> float | None:
        """A number in the range ``limits.WORLD[field]`` (else reported, and None)."""
        try:
            number = constant_number(value, where="in a world file")
        except ExpressionError as exc:
            self.error(path, str(exc), exc.spot)
            return None
        problem = limits.WORLD[field].problem(number)
        if problem:
            self.error(path, problem)
            return None
        return number

    def points(self, raw, path: PathKey, field: str) -> list[geo.Point] | None:
        """The points, or None when any is wrong: each wrong one is reported, not the first."""
        out: list[geo.Point] = []
        ok = True
        for i, point in enumerate(raw):
            if point is None:  # salvaged (see world): pydantic has reported it
                ok = False
                continue
            px, py = (self.number(v, (*path, i, j), field) for j, v in enumerate(point))
            if px is None or py is None:
                ok = False
            else:
                out.append((px, py))
        return out if ok else None

    def polygon(self, raw, path: PathKey, what: str, field: str) -> list[geo.Point] | None:
        pts = self.points(raw, path, field)
        if pts is None:
            return None
        if len(pts) < 3:
            self.error(path, f"{what} needs at least 3 points, got {len(pts)}")
            return None
        crossing = geo.self_crossing(pts)
        if crossing is not None:
            i, j = crossing
            message = (
                f"{what} repeats point {i}"
                if i == j
                else f"{what} crosses itself: edge {i} (points {i}-{(i + 1) % len(pts)}) "
                f"meets edge {j} (points {j}-{(j + 1) % len(pts)})"
            )
            self.error((*path, j), message)
            return None
        if abs(geo.signed_area(pts)) < 1e-12:
            self.error(path, f"{what} has no area")
            return None
        return geo.ccw(pts)

    def world(self, fields: dict[str, Any], flawed: Collection[int] = ()) -> World | None:
        """``fields``: WorldSpec's, salvaged when the shape is wrong (a field missing, None
        for a bad list item, a bad entry dropped), so every part left is still checked;
        ``flawed``: the obstacles salvaged with a field at its default, checked only as
        numbers (where they stand would be the default's doing: no false errors)."""
        room = self.room(fields["room"]) if "room" in fields else None
        obstacles = []
        for i, raw in enumerate(fields.get("obstacles", [])):
            if raw is None:
                continue
            shape = self.obstacle(raw, ("obstacles", i))
            if shape is None or i in flawed:
                continue
            if room is not None:
                self.inside(room, shape, ("obstacles", i))
            obstacles.append(shape)
        # Start poses and labels are checked without a room too: only their fit needs one.
        starts: dict[str, tuple[float, float, float]] = {}
        for name, pose in fields.get("starts", {}).items():
            path = ("starts", name)
            x = self.number(pose.x, (*path, "x"), "starts.x")
            y = self.number(pose.y, (*path, "y"), "starts.y")
            theta = self.number(pose.theta, (*path, "theta"), "starts.theta")
            if x is None or y is None or theta is None:
                continue
            starts[name] = (x, y, theta)
        labels = []
        for i, label in enumerate(fields.get("labels", [])):
            if label is None:
                continue
            at = [
                self.number(v, ("labels", i, "at", j), "labels.at") for j, v in enumerate(label.at)
            ]
            if None not in at:
                labels.append((label.text, float(at[0]), float(at[1])))  # type: ignore[arg-type]
        if room is None:
            return None
        xs, ys = [p[0] for p in room], [p[1] for p in room]
        world = World(
            name=str(fields.get("name")),
            width=max(xs),
            height=max(ys),
            start_poses=starts,
            outline=tuple(room),
            obstacles=tuple(obstacles),
            description=fields.get("description", ""),
            file=self.source.file,
            labels=tuple(labels),
        )
        for name, (x, y, _) in starts.items():
            problem = start_problem(world, x, y, self.radius)
            if problem:
                self.error(("starts", name), problem)
        return world

    def room(self, spec) -> list[geo.Point] | None:
        if isinstance(spec, PolygonRoom):
            return self.polygon(spec.points, ("room", "points"), "the room", "room.points")
        w = self.number(spec.width, ("room", "width"), "room.width")
        h = self.number(spec.height, ("room", "height"), "room.height")
        if w is None or h is None:
            return None
        return [(0.0, 0.0), (w, 0.0), (w, h), (0.0, h)]

    def obstacle(self, spec, path: PathKey) -> geo.Shape | None:
        name = spec.name
        if isinstance(spec, CircleObstacle):
            cx, cy = (
                self.number(v, (*path, "center", i), "obstacles.center")
                for i, v in enumerate(spec.center)
            )
            radius = self.number(spec.radius, (*path, "radius"), "obstacles.radius")
            if cx is None or cy is None or radius is None:
                return None
            return geo.Circle(cx, cy, radius, name)
        if isinstance(spec, RectangleObstacle):
            cx, cy = (
                self.number(v, (*path, "center", i), "obstacles.center")
                for i, v in enumerate(spec.center)
            )
            w, h = (
                self.number(v, (*path, "size", i), "obstacles.size")
                for i, v in enumerate(spec.size)
            )
            angle = self.number(spec.angle, (*path, "angle"), "obstacles.angle")
            if None in (cx, cy, w, h, angle):
                return None
            corners = geo.rectangle(cx, cy, w, h, angle)  # type: ignore[arg-type]
            return geo.Polygon(tuple(corners), name, "rectangle")
        assert isinstance(spec, PolygonObstacle)
        pts = self.polygon(
            spec.points, (*path, "points"), f"obstacle {name or path[-1]!r}", "obstacles.points"
        )
        return geo.Polygon(tuple(pts), name) if pts is not None else None

    def inside(self, room: list[geo.Point], shape: geo.Shape, path: PathKey) -> None:
        """An obstacle may touch the walls but must not reach outside them."""
        label = f"obstacle {shape.name!r}" if shape.name else "this obstacle"
        if isinstance(shape, geo.Circle):
            inside = geo.point_in_polygon(room, shape.x, shape.y)
            reach = geo.distance_to_boundary(room, shape.x, shape.y)
            if not inside or reach < shape.radius - TOLERANCE:
                self.error(path, f"{label} reaches outside the room's walls")
            return
        pts = shape.points
        n = len(pts)
        # Vertices and edge midpoints: an edge between two wall points may still run
        # outside (across the notch of an L-shaped room).
        middles = [
            ((pts[i][0] + pts[(i + 1) % n][0]) / 2, (pts[i][1] + pts[(i + 1) % n][1]) / 2)
            for i in range(n)
        ]
        for x, y in [*pts, *middles]:
            on_wall = geo.distance_to_boundary(room, x, y) <= TOLERANCE
            if not on_wall and not geo.point_in_polygon(room, x, y):
                self.error(path, f"{label} reaches outside the room's walls (at {x:g}, {y:g})")
                return
        m = len(room)
        for i in range(n):
            for j in range(m):
                if geo.segments_intersect(
                    pts[i], pts[(i + 1) % n], room[j], room[(j + 1) % m], proper=True
                ):
                    self.error(path, f"{label} crosses the room's walls")
                    return
