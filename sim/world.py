"""Worlds: the room the robot drives in, its furniture and its named start poses.

The lab's world is an empty 6.4 m x 4.8 m box, and its wall rule is pasted inline into
the simulation loop. Any other world (or a behavior reading the side bumpers or the wall
sensor) goes through the generic path: a uniform grid tells the loop, with one list
lookup, whether anything is near; only then does it call ``geometry.resolve``.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from roombactl.engine import inputs
from roombactl.engine.filecache import FileCache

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
        ``arrays``: the compiled loop's form, over ``array_bindings``; either calls the same
        ``geometry.resolve`` (compiled: ``sim.fastpath.lib``)."""
        if not self._generic(sensors):
            return self._lab_code(radius, on_hit, on_free)
        sides = []
        if "bumper_left" in sensors:
            sides.append("bumper_left = hit >= 2")
        if "bumper_right" in sensors:
            sides.append("bumper_right = hit != 2")
        clear = [f"{s.split(' = ')[0]} = False" for s in sides]
        if self._fast(radius, step):
            lines = ["x, y, hit = W_resolve(x, y, theta, px, py, W_R, W_P, W_ALL, 0, W_NP, W_STEP)"]
        else:
            lines, near, members = self._near(GRID_CELL, "G", arrays)
            lines += [
                f"if {near}:",
                f"    x, y, hit = W_resolve(x, y, theta, px, py, W_R, W_P, {members}, W_STEP)",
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
        lines, near, members = self._near(SENSE_CELL, "S", arrays)
        return [
            *lines,
            f"wall_distance = W_wall(x, y, theta, W_R, W_P, {members}, W_RANGE) if {near}"
            " else fn_inf",
        ]

    def _near(self, cell: float, grid: str, arrays: bool) -> tuple[list[str], str, str]:
        """The lines that look up (x, y)'s cell in grid ``grid`` ("G": contact, "S": the
        wall sensor), the test that it has members and the arguments that pass them, in
        the engine's form: CPython's cell is a tuple of its primitives' indices
        (``W_G[c]``), the compiled loop's a range of one int64 array
        (``W_GI[W_GS[c]:W_GS[c + 1]]``). Either way the callee reads ``members[a:b]``."""
        index = self._cell_index(cell)
        if not arrays:
            return [f"cand = W_{grid}[{index}]"], "cand", "cand, 0, len(cand)"
        a, b = f"{grid.lower()}a", f"{grid.lower()}b"  # (the loop's own names avoid these)
        return (
            [f"ci = {index}", f"{a} = W_{grid}S[ci]", f"{b} = W_{grid}S[ci + 1]"],
            f"{a} < {b}",
            f"W_{grid}I, {a}, {b}",
        )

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
        prims = tuple(self.primitives())
        row: dict[tuple, int] = {}
        for i, p in enumerate(prims):
            row.setdefault(p, i)
        contact, sense = self._grids(radius, step)
        return {
            "W_resolve": geo.resolve,
            "W_wall": geo.wall_reading,
            "W_P": prims,
            "W_ALL": tuple(range(len(prims))),
            # A cell's primitives by their index in W_P: the compiled loop reads the same
            # cells compressed (array_bindings), eight bytes a member.
            "W_G": tuple(tuple(row[p] for p in c) for c in contact.cells),
            "W_S": tuple(tuple(row[p] for p in c) for c in sense.cells),
            **self._constants(radius, len(prims)),
        }

    @staticmethod
    def _constants(radius: float, count: int) -> dict[str, object]:
        return {"W_NP": count, "W_R": radius, "W_STEP": radius / 2, "W_RANGE": WALL_SENSOR_RANGE}

    def array_bindings(
        self, radius: float, step: float | None, sensors: frozenset[str]
    ) -> dict[str, object]:
        """What ``contact_code(arrays=True)`` and ``sensor_code(arrays=True)`` read:
        ``bindings`` with the primitives as rows of one float array ``W_P`` (kind, then the
        tuple's fields) and each grid in compressed form (cell c lists
        ``W_GI[W_GS[c]:W_GS[c + 1]]``, rows of ``W_P``). Cached per radius and step; the
        grids are only built when the code reads them (else they are empty)."""
        import numpy as np

        if not self._generic(sensors):
            empty = np.zeros(1, dtype=np.int64)
            return {
                "W_P": np.zeros((1, 7)),
                **dict.fromkeys(("W_ALL", "W_GS", "W_GI", "W_SS", "W_SI"), empty),
                **self._constants(radius, 0),
            }
        key = ("arrays", radius, step)
        if key not in self._cache:
            b = self.bindings(radius, step)
            table = np.zeros((max(1, len(b["W_P"])), 7))
            for i, p in enumerate(b["W_P"]):
                table[i, : len(p)] = p

            def compressed(cells) -> tuple[np.ndarray, np.ndarray]:
                sizes = np.fromiter((len(c) for c in cells), dtype=np.int64, count=len(cells))
                starts = np.zeros(len(cells) + 1, dtype=np.int64)
                np.cumsum(sizes, out=starts[1:])
                members = np.fromiter(
                    (n for c in cells for n in c), dtype=np.int64, count=int(starts[-1])
                )
                return starts, members

            gs, gi = compressed(b["W_G"])
            ss, si = compressed(b["W_S"])
            self._cache[key] = {
                "W_P": table,
                "W_ALL": np.arange(len(b["W_P"]), dtype=np.int64),
                **{"W_GS": gs, "W_GI": gi, "W_SS": ss, "W_SI": si},
                **self._constants(radius, len(b["W_P"])),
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
                best, what = d, _obstacle(shape, i)
        return best, what

    def obstacle_around(self, x: float, y: float) -> str:
        """The obstacle a point lies strictly inside (as clearance names it), or ''."""
        for i, shape in enumerate(self.obstacles):
            if isinstance(shape, geo.Circle):
                inside = (x - shape.x) ** 2 + (y - shape.y) ** 2 < shape.radius**2
            else:  # (in the polygon, and off its edges)
                inside = geo.point_in_polygon(shape.points, x, y)
                inside = inside and geo.distance_to_boundary(shape.points, x, y) > 0
            if inside:
                return _obstacle(shape, i)
        return ""

    def sense(self, x: float, y: float, theta: float, radius: float = 0.17) -> float:
        """The wall sensor's reading at a pose (what the loop computes)."""
        prims = self.primitives()
        every = range(len(prims))
        return geo.wall_reading(x, y, theta, radius, prims, every, 0, len(prims), WALL_SENSOR_RANGE)

    def collide(
        self, x: float, y: float, theta: float = 0.0, radius: float = 0.17, start=None
    ) -> tuple[float, float, int]:
        """Push a disc at (x, y) out of everything (what the loop does after a move)."""
        px, py = start if start is not None else (x, y)
        prims = self.primitives()
        every = range(len(prims))
        return geo.resolve(x, y, theta, px, py, radius, prims, every, 0, len(prims), radius / 2)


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
    engine.inputs.InputError, for its caller to name. ``radius``: the robot's."""
    from roombactl.engine.errors import BehaviorFileError
    from roombactl.engine.expressions import suggest
    from roombactl.engine.loader import file_problem

    from .world_file import DEFAULT_RADIUS, build_world

    # No world named: the shipped lab, with its start poses (`start: corner` too), as
    # --world lab gives it; the built-in box only if the file is missing.
    ref = "lab" if ref is None else ref
    if ref == "lab" and not (WORLDS_DIR / "lab.yaml").is_file():
        return LAB
    # Every start pose must fit the lab's robot, or a smaller one that runs in the world
    # (a room made for it: no false error for a robot that is not there); a bigger robot
    # is checked at the start it uses (check_start), not at starts it never takes.
    radius = min(radius, DEFAULT_RADIUS)
    if isinstance(ref, dict):
        if source is None:
            from roombactl.engine.loader import SourceMap

            source = SourceMap("<world>")
        prefix = ("world",) if source.file != "<world>" else ()
        return _shared_inline(build_world(ref, source, prefix, radius=radius))
    ref = str(ref)
    shipped = WORLDS_DIR / f"{ref}.yaml"
    if "/" not in ref and "\\" not in ref and not ref.endswith((".yaml", ".yml")):
        if shipped.is_file():
            return _cached_file(shipped, radius)
        problem = f"unknown world {ref!r}{suggest(ref, shipped_worlds())}; shipped worlds: " + (
            ", ".join(shipped_worlds())
        )
    else:
        path = Path(ref)
        if not path.is_absolute() and base_dir is not None and not from_option:
            path = Path(base_dir) / path  # the behavior's world: key; --world is from here
        if path.is_file():
            try:
                return _cached_file(path, radius)
            except BehaviorFileError as exc:
                if from_option or source is None:  # (no world: key in the behavior to name)
                    raise
                from .world_file import invalid_world

                raise invalid_world(exc, source, ref) from None
        problem = f"world file {ref!r} " + (
            file_problem(path)
            or "not found" + (f" (looked in {path.parent})" if base_dir is not None else "")
        )
    if from_option or source is None:
        raise inputs.problem("world", problem, value=ref)
    raise BehaviorFileError([source.diagnostic(("world",), problem)])


def world_file_diagnostics(path: str | Path, name: str | None = None) -> list | None:
    """Every problem of a world file (empty: it is valid; ``name``: what diagnostics call
    it), or None when ``path`` is no world file: its parsed top-level ``kind`` is not
    ``world``, or it does not parse (no kind to tell by: its load's error is the same as
    a behavior's)."""
    from roombactl.engine.errors import BehaviorFileError
    from roombactl.engine.loader import load_file

    from .world_file import check_loaded, is_world

    try:
        loaded = load_file(path, name, salvage=True)
    except BehaviorFileError:
        return None
    if not is_world(loaded.data):
        return None
    try:
        check_loaded(loaded)
    except BehaviorFileError as exc:
        return list(exc.diagnostics)
    return []


_FILES: FileCache[World] = FileCache()
# Inline worlds by their definition, while any point still holds one (see _shared_inline).
_INLINE: weakref.WeakValueDictionary[str, World] = weakref.WeakValueDictionary()


def _shared_inline(world: World) -> World:
    """An inline ``world:`` mapping is built anew for every behavior prepared from it (a
    sweep's thousands of points), each World with its own grids: the one World equal to
    it already made, while any is alive, so that equal worlds are one object (which a
    sweep shares by identity, sim.compare._shared: held, and sent to Dask workers, once).
    Keyed by the World's repr, its whole definition (every field but the caches; floats
    exactly, -0.0 apart from 0.0), so only a world the same in every respect is merged,
    and the one kept runs as each would have."""
    return _INLINE.setdefault(repr(world), world)


def _cached_file(path: Path, radius: float) -> World:
    """Shipped and user world files are parsed once per process per version of the file
    (and radius their start poses are checked for)."""
    from .world_file import load_world_file

    return _FILES.get((str(path.resolve()), radius), lambda: load_world_file(path, radius=radius))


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


def _obstacle(shape: geo.Shape, index: int) -> str:
    """An obstacle as a message names it: by its name, else its index in the list."""
    return f"obstacle {shape.name or index!r}"


def start_problem(world: World, x: float, y: float, radius: float) -> str:
    """Why a robot of ``radius`` cannot start at (x, y), or '' if it can."""
    clearance, what = world.clearance(x, y)
    if clearance < 0:
        return f"the start ({x:g}, {y:g}) is outside the room"
    around = world.obstacle_around(x, y) if clearance == 0 else ""
    if around:  # (not 'would overlap it (clearance 0.000 m)': it is in it)
        return f"the start ({x:g}, {y:g}) lies inside {around}"
    if clearance < radius - 1e-9:
        return (
            f"the robot (radius {radius:g} m) at ({x:g}, {y:g}) would overlap {what} "
            f"(clearance {clearance:.3f} m)"
        )
    return ""
