"""Worlds: the room the robot drives in, its furniture and its named start poses.

The lab's world is an empty 6.4 m x 4.8 m box, and its wall rule is pasted inline into
the simulation loop. Any other world (or a behavior reading the side bumpers or the wall
sensor) goes through the generic path: a uniform grid tells the loop, with one list
lookup, whether anything is near; only then does it call ``geometry.resolve``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from roombactl.engine import inputs

from . import geometry as geo

if TYPE_CHECKING:
    import numpy as np

WALL_SENSOR_RANGE = 0.3  # metres, from the robot's right side
GRID_CELL = 0.02  # metres: the contact broad phase overshoots its range by at most a cell
SENSE_CELL = 0.05  # the wall sensor's reach is 0.47 m: coarser cells do
SIDE_SENSORS = frozenset({"bumper_left", "bumper_right", "wall_distance"})
WORLDS_DIR = Path(__file__).resolve().parent / "worlds"  # package data: works installed
LAB_START = (3.2, 2.4, 0.0)


@dataclass(frozen=True)
class World:
    """A room: an outline (polygon of walls), obstacles and named start poses.

    ``width``/``height`` are the outline's bounding box from the origin; a world made
    only of them is the lab's axis-aligned box."""

    name: str = "lab"
    width: float = 6.4
    height: float = 4.8
    start_poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    outline: tuple[geo.Point, ...] = ()  # counter-clockwise; empty: the width x height box
    obstacles: tuple[geo.Shape, ...] = ()
    description: str = ""
    file: str = ""
    labels: tuple[tuple[str, float, float], ...] = ()  # (text, x, y) drawn in pictures
    _cache: dict = field(default_factory=dict, compare=False, repr=False, hash=False)

    def __post_init__(self) -> None:
        if not self.outline:
            w, h = self.width, self.height
            object.__setattr__(self, "outline", ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h)))

    @property
    def is_box(self) -> bool:
        """True when the lab's wall rule is all the collision there is."""
        w, h = self.width, self.height
        return not self.obstacles and self.outline == ((0.0, 0.0), (w, 0.0), (w, h), (0.0, h))

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        xs = [p[0] for p in self.outline]
        ys = [p[1] for p in self.outline]
        return (min(xs), min(ys), max(xs), max(ys))

    def floor_mask(self, xs, ys) -> np.ndarray:
        """Vectorised: True where (xs, ys) is free floor, inside the room and outside
        every obstacle."""
        import numpy as np

        xs = np.asarray(xs, dtype=float)
        ys = np.asarray(ys, dtype=float)
        mask = geo.points_in_polygon(self.outline, xs, ys)
        for shape in self.obstacles:
            mask &= ~shape.contains(xs, ys)
        return mask

    # -- what the simulation loop needs ---------------------------------------------------
    def primitives(self) -> list[tuple]:
        prims = geo.room_primitives(self.outline)
        for shape in self.obstacles:
            prims += geo.shape_primitives(shape)
        return prims

    def _generic(self, sensors: frozenset[str]) -> bool:
        return not self.is_box or bool(SIDE_SENSORS & sensors)

    @staticmethod
    def _fast(radius: float, step: float | None) -> bool:
        """A robot that can move more than half its radius per step skips the grid and
        sub-steps every move (no tunnelling through thin walls)."""
        return step is None or step > radius / 2

    def contact_code(
        self,
        radius: float,
        on_hit: list[str],
        on_free: list[str],
        sensors: frozenset[str],
        step: float | None = None,
        *,
        arrays: bool = False,
    ) -> list[str]:
        """Source lines run after each move: push the robot out of walls and obstacles,
        then run ``on_hit`` (the bumper is pressed) or ``on_free``. ``step`` is the longest
        move of one step (max linear speed x dt); None means unknown (always sub-step).
        ``arrays``: the compiled loop's form, over ``array_bindings`` (same results)."""
        if not self._generic(sensors):
            return self._lab_code(radius, on_hit, on_free)
        sides = []
        if "bumper_left" in sensors:
            sides.append("bumper_left = hit >= 2")
        if "bumper_right" in sensors:
            sides.append("bumper_right = hit != 2")
        clear = [f"{s.split(' = ')[0]} = False" for s in sides]
        if arrays and self._fast(radius, step):
            lines = ["x, y, hit = W_resolve(x, y, theta, px, py, W_R, W_P, W_ALL, 0, W_NP, W_STEP)"]
        elif arrays:
            lines = [
                f"ci = {self._cell_index(GRID_CELL)}",
                "ga = W_GS[ci]",
                "gb = W_GS[ci + 1]",
                "if ga < gb:",
                "    x, y, hit = W_resolve(x, y, theta, px, py, W_R, W_P, W_GI, ga, gb, W_STEP)",
                "else:",
                "    hit = 0",
            ]
        elif self._fast(radius, step):
            lines = ["x, y, hit = W_resolve(x, y, theta, px, py, W_R, W_PRIMS, W_STEP)"]
        else:
            lines = [
                f"cand = W_GRID[{self._cell_index(GRID_CELL)}]",
                "if cand:",
                "    x, y, hit = W_resolve(x, y, theta, px, py, W_R, cand, W_STEP)",
                "else:",
                "    hit = 0",
            ]
        lines.append("if hit:")
        lines += ["    " + line for line in sides + on_hit]
        lines.append("else:")
        lines += ["    " + line for line in clear + on_free] or ["    pass"]
        return lines

    def _lab_code(self, radius: float, on_hit: list[str], on_free: list[str]) -> list[str]:
        """The lab's rule: each wall the bounding circle touches or crosses clamps the
        position onto it."""
        r, w, h = repr(radius), repr(self.width), repr(self.height)
        right, top = repr(self.width - radius), repr(self.height - radius)
        lines = [
            f"if x - {r} <= 0.0 or x + {r} >= {w} or y - {r} <= 0.0 or y + {r} >= {h}:",
            f"    if x - {r} <= 0.0:",
            f"        x = {r}",
            f"    elif x + {r} >= {w}:",
            f"        x = {right}",
            f"    if y - {r} <= 0.0:",
            f"        y = {r}",
            f"    elif y + {r} >= {h}:",
            f"        y = {top}",
        ]
        lines += ["    " + line for line in on_hit]
        lines.append("else:")
        lines += ["    " + line for line in on_free] or ["    pass"]
        return lines

    def sensor_code(
        self, radius: float, sensors: frozenset[str], *, arrays: bool = False
    ) -> list[str]:
        """Source lines that update range sensors after contact: ``wall_distance``."""
        if "wall_distance" not in sensors:
            return []
        if arrays:
            return [
                f"ci = {self._cell_index(SENSE_CELL)}",
                "sa = W_SS[ci]",
                "sb = W_SS[ci + 1]",
                "wall_distance = W_wall(x, y, theta, W_R, W_P, W_SI, sa, sb, W_RANGE) if sa < sb"
                " else fn_inf",
            ]
        return [
            f"cand = W_SENSE[{self._cell_index(SENSE_CELL)}]",
            "wall_distance = W_wall(x, y, theta, cand) if cand else fn_inf",
        ]

    def _grids(self, radius: float, step: float | None) -> tuple[geo.Grid, geo.Grid]:
        """The broad phase: cells -> primitives the robot could touch (contact: within
        the radius plus one move, which bounds any push-out) or see (the wall sensor)."""
        key = ("grids", radius, step)
        if key not in self._cache:
            prims = self.primitives()
            move = step if step is not None and step <= radius / 2 else radius / 2
            contact = geo.Grid.build(prims, self.bounds, GRID_CELL, radius + move)
            sense = geo.Grid.build(prims, self.bounds, SENSE_CELL, radius + WALL_SENSOR_RANGE)
            self._cache[key] = (contact, sense)
        return self._cache[key]

    def _cell_index(self, cell: float) -> str:
        """The grid cell of (x, y) as an inline expression, grid constants as literals."""
        x0, y0, inv, _, ny = geo.Grid.layout(self.bounds, geo.Grid.cell_size(self.bounds, cell))
        return f"int((x - {x0!r}) * {inv!r}) * {ny!r} + int((y - {y0!r}) * {inv!r})"

    def bindings(self, radius: float, step: float | None = None) -> dict[str, object]:
        """Globals the contact and sensor code need (cached per radius and step)."""
        key = (radius, step)
        if key not in self._cache:
            self._cache[key] = self._build_bindings(radius, step)
        return self._cache[key]

    def _build_bindings(self, radius: float, step: float | None) -> dict[str, object]:
        prims = self.primitives()
        contact, sense = self._grids(radius, step)
        max_step = radius / 2
        rng = WALL_SENSOR_RANGE

        def wall(x: float, y: float, theta: float, cand) -> float:
            # The sensor looks straight out of the robot's right side.
            dx, dy = math.sin(theta), -math.cos(theta)
            return geo.ray_distance(x + radius * dx, y + radius * dy, dx, dy, cand, rng)

        return {
            "W_resolve": geo.resolve,
            "W_wall": wall,
            "W_R": radius,
            "W_STEP": max_step,
            "W_PRIMS": tuple(prims),
            "W_GRID": contact.cells,
            "W_SENSE": sense.cells,
        }

    def array_bindings(
        self, radius: float, step: float | None, sensors: frozenset[str]
    ) -> dict[str, object]:
        """What ``contact_code(arrays=True)`` and ``sensor_code(arrays=True)`` read: the
        primitives as rows of one float array ``W_P`` (kind, then the tuple's fields) and
        each grid in compressed form (cell c lists ``W_GI[W_GS[c]:W_GS[c + 1]]``, rows of
        ``W_P`` in the tuple grid's order). Cached per radius and step; the grids are only
        built when the code reads them (else they are empty)."""
        import numpy as np

        if not self._generic(sensors):
            empty = np.zeros(1, dtype=np.int64)
            return {
                "W_P": np.zeros((1, 7)),
                **dict.fromkeys(("W_ALL", "W_GS", "W_GI", "W_SS", "W_SI"), empty),
                "W_NP": 0,
                "W_R": radius,
                "W_STEP": radius / 2,
                "W_RANGE": WALL_SENSOR_RANGE,
            }
        key = ("arrays", radius, step)
        if key not in self._cache:
            prims = self.primitives()
            table = np.zeros((max(1, len(prims)), 7))
            row: dict[tuple, int] = {}
            for i, p in enumerate(prims):
                table[i, : len(p)] = p
                row.setdefault(p, i)
            contact, sense = self._grids(radius, step)

            def compressed(cells) -> tuple[np.ndarray, np.ndarray]:
                sizes = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
                starts = np.zeros(len(cells) + 1, dtype=np.int64)
                np.cumsum(sizes, out=starts[1:])
                members = [row[p] for c in cells for p in c]
                return starts, np.array(members, dtype=np.int64)

            gs, gi = compressed(contact.cells)
            ss, si = compressed(sense.cells)
            self._cache[key] = {
                "W_P": table,
                "W_ALL": np.arange(len(prims), dtype=np.int64),
                "W_GS": gs,
                "W_GI": gi,
                "W_SS": ss,
                "W_SI": si,
                "W_NP": len(prims),
                "W_R": radius,
                "W_STEP": radius / 2,
                "W_RANGE": WALL_SENSOR_RANGE,
            }
        return self._cache[key]

    # -- direct queries (tests, plots, validation) -----------------------------------------
    def clearance(self, x: float, y: float) -> tuple[float, str]:
        """Distance from a point to the nearest wall or obstacle, and what it is."""
        if not geo.point_in_polygon(self.outline, x, y):
            return (-1.0, "the walls")
        best, what = geo.distance_to_boundary(self.outline, x, y), "the walls"
        for i, shape in enumerate(self.obstacles):
            d = geo.shape_distance(shape, x, y)
            if d < best:
                best, what = d, f"obstacle {shape.name or i!r}"
        return best, what

    def sense(self, x: float, y: float, theta: float, radius: float = 0.17) -> float:
        """The wall sensor's reading at a pose (what the loop computes)."""
        dx, dy = math.sin(theta), -math.cos(theta)
        return geo.ray_distance(
            x + radius * dx, y + radius * dy, dx, dy, self.primitives(), WALL_SENSOR_RANGE
        )

    def collide(
        self, x: float, y: float, theta: float = 0.0, radius: float = 0.17, start=None
    ) -> tuple[float, float, int]:
        """Push a disc at (x, y) out of everything (what the loop does after a move)."""
        px, py = start if start is not None else (x, y)
        return geo.resolve(x, y, theta, px, py, radius, self.primitives(), radius / 2)


LAB = World(start_poses={"default": LAB_START})


# -- resolution: --world NAME|FILE, or the behavior file's world: key ---------------------


def shipped_worlds() -> list[str]:
    return sorted(p.stem for p in WORLDS_DIR.glob("*.yaml")) if WORLDS_DIR.is_dir() else ["lab"]


def load_world(
    ref: Any = None,
    base_dir: str | Path | None = None,
    *,
    radius: float = 0.17,
    source=None,
    from_option: bool = False,
) -> World:
    """Resolve a world reference: None or a shipped name, a file path (relative to
    ``base_dir``), or an inline mapping (located in ``source``, the behavior's SourceMap,
    under ``world``). Raises BehaviorFileError (located) or, for a world given from outside
    the file (``--world``, ``world=``, a spec's ``world:``, a trace's) that names nothing,
    engine.inputs.InputError, for its caller to name."""
    from roombactl.engine.errors import BehaviorFileError
    from roombactl.engine.expressions import suggest

    from .world_file import build_world

    if ref is None or (ref == "lab" and not (WORLDS_DIR / "lab.yaml").is_file()):
        return LAB
    if isinstance(ref, dict):
        if source is None:
            from roombactl.engine.loader import SourceMap

            source = SourceMap("<world>")
        return build_world(ref, source, prefix=("world",) if source.file != "<world>" else ())
    ref = str(ref)
    shipped = WORLDS_DIR / f"{ref}.yaml"
    if "/" not in ref and "\\" not in ref and not ref.endswith((".yaml", ".yml")):
        if shipped.is_file():
            return _cached_file(shipped)
        problem = f"unknown world {ref!r}{suggest(ref, shipped_worlds())}; shipped worlds: " + (
            ", ".join(shipped_worlds())
        )
    else:
        path = Path(ref)
        if not path.is_absolute() and base_dir is not None and not from_option:
            path = Path(base_dir) / path  # the behavior's world: key; --world is from here
        if path.is_file():
            return _cached_file(path)
        problem = f"world file {ref!r} not found" + (
            f" (looked in {path.parent})" if base_dir is not None else ""
        )
    if from_option or source is None:
        raise inputs.problem("world", problem, value=ref)
    raise BehaviorFileError([source.diagnostic(("world",), problem)])


def is_world_file(path: str | Path) -> bool:
    """Whether a file declares ``kind: world`` (cheap: a text scan, no YAML parse). Only
    regular files are peeked at: reading a pipe here would leave nothing to validate."""
    if not Path(path).is_file():
        return False
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            head = f.read(65536)
    except OSError:
        return False
    return any(line.split("#")[0].strip() == "kind: world" for line in head.splitlines())


def world_file_diagnostics(path: str | Path) -> list:
    """Every problem of a world file (empty: it is valid)."""
    from roombactl.engine.errors import BehaviorFileError

    from .world_file import load_world_file

    try:
        load_world_file(path)
    except BehaviorFileError as exc:
        return list(exc.diagnostics)
    return []


_FILES: dict[tuple[str, float], World] = {}


def _cached_file(path: Path) -> World:
    """Shipped and user world files are parsed once per process per modification."""
    from .world_file import load_world_file

    key = (str(path.resolve()), path.stat().st_mtime)
    if key not in _FILES:
        _FILES[key] = load_world_file(path)
    return _FILES[key]


def check_start(world: World, robot, source) -> None:
    """Reject a behavior whose start pose (or start name) does not fit this world."""
    from roombactl.engine.errors import BehaviorFileError
    from roombactl.engine.expressions import suggest

    path = ("robot", "start")
    if isinstance(robot.start, str):
        if robot.start not in world.start_poses:
            known = ", ".join(world.start_poses) or "none"
            raise BehaviorFileError(
                [
                    source.diagnostic(
                        path,
                        f"world {world.name!r} has no start pose {robot.start!r}"
                        f"{suggest(robot.start, world.start_poses)} (start poses: {known})",
                    )
                ]
            )
        # The world checked its poses for the lab's robot: this one may be bigger.
        x, y, _ = world.start_poses[robot.start]
        problem = start_problem(world, x, y, robot.radius)
        if problem:
            where = ("robot", "radius") if ("robot", "radius") in source.values else path
            raise BehaviorFileError(
                [
                    source.diagnostic(
                        where, f"in world {world.name!r}, start {robot.start!r}: {problem}"
                    )
                ]
            )
        return
    problem = start_problem(world, robot.start[0], robot.start[1], robot.radius)
    if problem and path not in source.values:
        problem += " (the default start: set robot.start, or give the world a 'default' start)"
    if problem:
        raise BehaviorFileError([source.diagnostic(path, f"in world {world.name!r}: {problem}")])


def start_problem(world: World, x: float, y: float, radius: float) -> str:
    """Why a robot of ``radius`` cannot start at (x, y), or '' if it can."""
    clearance, what = world.clearance(x, y)
    if clearance < 0:
        return f"the start ({x:g}, {y:g}) is outside the room"
    if clearance < radius - 1e-9:
        return (
            f"the robot (radius {radius:g} m) at ({x:g}, {y:g}) would overlap {what} "
            f"(clearance {clearance:.3f} m)"
        )
    return ""
