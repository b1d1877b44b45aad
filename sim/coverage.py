"""Floor coverage: which cells of the room's free floor the robot has swept.

The floor is a grid of square cells (1 cm by default) over the room's extent
``[0, width] x [0, height]``. A cell is cleaned once its centre lies within the robot
radius of the robot's centre at the start of some step; the initial pose counts. Exactly:
cell (i, j) is cleaned by pose (x, y) iff ``((i + 0.5) * cell - x) ** 2 + ((j + 0.5) *
cell - y) ** 2 <= radius * radius`` in floating point, the compiled loop's test too. Cells
whose centre is outside the room or inside an obstacle are not floor: a world that has
obstacles or a non-rectangular room says so through ``world.floor_mask(xs, ys)``.

Cost: poses are buffered and marked once per simulated second (and at checkpoints), a
whole batch at a time. Each pose's disc is a set of row intervals; all intervals of a batch
go into one difference array over the batch's bounding window, and one cumulative sum
turns it into the swept cells. A row's interval ends come from a square root, except
where an end lies within rounding of a cell centre (a centre at exactly the radius, say):
there the cell test itself decides. That is a few dozen numpy calls per second of simulated
time instead of one window per step, and fewer for a batch whose reach is all swept already
(most of them late in a run), which stops after one look at its bounding window.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable, Sequence

import numpy as np

from .coverage_options import DEFAULT_CELL, fitted_cell, grid_shape

# floor_mask(xs, ys) -> bool array, True where the point is free floor. xs and ys are
# broadcastable arrays of cell centres (xs of shape (1, nx), ys of shape (ny, 1)).
FloorMask = Callable[[np.ndarray, np.ndarray], np.ndarray]


class CoverageGrid:
    """The floor grid and the set of cleaned cells.

    ``floor_mask`` is either a bool array of shape ``(ny, nx)`` (row ``j``, column ``i``:
    the cell whose centre is ``((i + 0.5) * cell, (j + 0.5) * cell)``) or a callable
    ``floor_mask(xs, ys)`` as a world provides it. Without it the floor is the whole room.
    """

    def __init__(
        self,
        width: float,
        height: float,
        radius: float,
        cell: float = DEFAULT_CELL,
        floor_mask: np.ndarray | FloorMask | None = None,
        *,
        track_first: bool = False,
    ) -> None:
        if not (cell > 0 and math.isfinite(cell)):
            raise ValueError("cell size must be a positive number of metres")
        if not (width > 0 and height > 0 and math.isfinite(width * height)):
            raise ValueError("room must have a positive width and height")
        if not (radius >= 0 and math.isfinite(radius)):
            raise ValueError("robot radius must be a non-negative number of metres")
        # A room too large for this cell (a 100 m hall in 1 cm cells) gets coarser ones:
        # the summary's cell says which. (The CLI refuses a --cell the user chose too fine.)
        cell = fitted_cell(width, height, radius, cell)
        self.width, self.height, self.radius, self.cell = width, height, radius, cell
        self.nx, self.ny, _ = grid_shape(width, height, radius, cell)
        r = radius / cell  # disc radius in cells: cell (i, j) has its centre at (i, j)
        # A margin of non-floor cells around the grid spares bounds checks per interval.
        m = math.ceil(2 * r) + 3
        xs, ys = self.centres()
        floor = (xs <= width) & (ys <= height)
        if floor_mask is not None:
            given = floor_mask(xs, ys) if callable(floor_mask) else floor_mask
            given = np.broadcast_to(np.asarray(given, dtype=bool), (self.ny, self.nx))
            floor = floor & given
        self.floor = np.ascontiguousarray(floor)
        self.floor_cells = int(np.count_nonzero(self.floor))
        # Non-floor cells start "cleaned", so that a swept cell is new iff it is unset.
        self._done = np.ones((self.ny + 2 * m, self.nx + 2 * m), dtype=bool)
        self._done[m : m + self.ny, m : m + self.nx] = ~self.floor
        self.count = 0
        # For the test that skips a batch only: floor cells that no robot centre inside
        # [r, W - r] x [r, H - r] can reach (the room's corners) count as done, so that
        # re-sweeping along a wall is recognised as sweeping nothing new.
        self._idle = self._done.copy()
        self._box = (math.inf, -math.inf, math.inf, -math.inf)  # padded units; empty: off
        if width > 2 * radius and height > 2 * radius:
            gx = np.maximum(np.maximum(radius - xs, xs - (width - radius)), 0.0)
            gy = np.maximum(np.maximum(radius - ys, ys - (height - radius)), 0.0)
            far = gx * gx + gy * gy > (radius * (1 + 1e-9) + 1e-12) ** 2
            self._idle[m : m + self.ny, m : m + self.nx] |= far
            lo, hi, tol = r + m - 0.5, m - 0.5, 1e-9
            self._box = (
                lo - tol,
                (width - radius) / cell + hi + tol,
                lo - tol,
                (height - radius) / cell + hi + tol,
            )
        # Second index at which each cell was first cleaned (-1: never), for heat maps.
        self._first = np.full(self._done.shape, -1, dtype=np.int32) if track_first else None
        self._m, self._r, self._r2 = m, r, r * r
        self._rows = np.arange(math.floor(2 * r) + 1, dtype=np.float64)[:, None]
        self._top = r - (len(self._rows) - 1)  # d0 above this: the last row offset is void
        self._inv = 1.0 / cell
        # Poses farther than r + 1 cells outside the grid sweep nothing; clamping them
        # there keeps every disc inside the margin without changing what they sweep.
        self._ulim = (m - 0.5 - r - 1 - 0.5, m + self.nx - 0.5 + r + 1)
        self._vlim = (m - 0.5 - r - 1 - 0.5, m + self.ny - 0.5 + r + 1)

    @classmethod
    def for_world(
        cls, world, radius: float, cell: float = DEFAULT_CELL, *, track_first: bool = False
    ) -> CoverageGrid:
        """The grid of a world: its floor mask if it has one, else its rectangle."""
        mask = getattr(world, "floor_mask", None)
        return cls(
            world.width,
            world.height,
            radius,
            cell,
            mask if callable(mask) else None,
            track_first=track_first,
        )

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """Cell centres as broadcastable arrays: xs of shape (1, nx), ys of shape (ny, 1)."""
        xs = (np.arange(self.nx, dtype=np.float64) + 0.5) * self.cell
        ys = (np.arange(self.ny, dtype=np.float64) + 0.5) * self.cell
        return xs[None, :], ys[:, None]

    @property
    def percent(self) -> float:
        return 100.0 * self.count / self.floor_cells if self.floor_cells else 0.0

    @property
    def cleaned(self) -> np.ndarray:
        """Bool array (ny, nx): floor cells cleaned so far."""
        m = self._m
        return self._done[m : m + self.ny, m : m + self.nx] & self.floor

    @property
    def first(self) -> np.ndarray | None:
        """Int array (ny, nx): the stamp (second) at which each cell was first cleaned, -1
        if never; None unless the grid was made with ``track_first``."""
        if self._first is None:
            return None
        m = self._m
        return self._first[m : m + self.ny, m : m + self.nx]

    def mark(self, xs, ys, stamp: int = 0) -> int:
        """Clean every cell within the radius of any of the given centres; return how many
        floor cells were newly cleaned. ``stamp`` is recorded as their first-clean time."""
        n = len(xs)
        if n == 0:
            return 0
        # Poses in padded cell units: cell (i, j) of the padded grid has its centre at (i, j).
        uv = np.empty((2, n))
        uv[0] = xs
        uv[1] = ys
        uv *= self._inv
        uv += self._m - 0.5
        umin, vmin = uv.min(axis=1).tolist()
        umax, vmax = uv.max(axis=1).tolist()
        (ua, ub), (va, vb) = self._ulim, self._vlim
        if umin < ua or umax > ub:
            np.clip(uv[0], ua, ub, out=uv[0])
            umin, umax = min(max(umin, ua), ub), min(max(umax, ua), ub)
        if vmin < va or vmax > vb:
            np.clip(uv[1], va, vb, out=uv[1])
            vmin, vmax = min(max(vmin, va), vb), min(max(vmax, va), vb)
        r, rows = self._r, self._rows  # rows: column vector of row offsets 0..K-1
        j0 = math.ceil(vmin - r)
        height = math.ceil(vmax - r) + len(rows) - j0
        i0 = math.floor(umin - r) - 1  # a spare column each side keeps indices in range
        width = math.floor(umax + r) + 3 - i0
        window = self._done[j0 : j0 + height, i0 : i0 + width]
        bu0, bu1, bv0, bv1 = self._box
        inside = bu0 <= umin and umax <= bu1 and bv0 <= vmin and vmax <= bv1
        idle = self._idle[j0 : j0 + height, i0 : i0 + width] if inside else window
        if idle[:, 1:-1].all():
            return 0  # re-sweeping: everything the batch can reach is done already
        if umin == umax and vmin == vmax:
            uv = uv[:, :1]  # turning on the spot: one disc is all the batch sweeps
        u, v = uv[0], uv[1]
        # Each disc is a stack of K row intervals [lo, hi] from its lowest row jb up (arrays
        # are row offset x pose). Only the last offset can lie past the disc's top: "void".
        jb = v - r
        np.ceil(jb, out=jb)
        d0 = jb - v  # in [-r, 1 - r)
        rem = rows + d0
        rem *= rem
        np.subtract(self._r2, rem, out=rem)
        half = np.sqrt(np.maximum(rem, 0.0))
        # Difference array over the batch's bounding window: +1 at lo, -1 just past hi.
        # Every interval starts and ends in its own row of the window, so each row sums
        # to zero and a flat cumulative sum is the per-row one.
        size = height * width
        col = jb * width
        col += u
        col -= j0 * width + i0
        base = rows * width + col
        lo_f = base - half
        base += half  # the high ends, unrounded
        lo_c = np.ceil(lo_f)
        hi_c = np.floor(base)
        lo = lo_c.astype(np.intp)
        hi = hi_c.astype(np.intp)
        np.copyto(hi[-1], lo[-1] - 1, where=d0 > self._top)  # void: an empty interval
        # Where an end lies within rounding of a cell centre (or the row barely touches
        # the disc), sqrt cannot tell: those intervals come from the cell test itself.
        lo_c -= lo_f  # in [0, 1): within 1e-6 of 0 or 1 is within rounding of a centre
        base -= hi_c
        lo_c -= 0.5
        base -= 0.5
        amb = np.abs(lo_c) > 0.5 - 1e-6
        amb |= np.abs(base) > 0.5 - 1e-6
        amb |= (half < 1e-2) & (rem > -1e-6)
        if amb.any():
            self._settle(lo, hi, amb, jb, j0, i0, width, xs, ys)
        diff = np.bincount(lo.ravel(), minlength=size)
        diff[1:] -= np.bincount(hi.ravel(), minlength=size)[:-1]
        swept = (diff.cumsum() > 0).reshape(height, width)
        new = swept > window
        count = int(np.count_nonzero(new))
        if count:
            window |= new
            self._idle[j0 : j0 + height, i0 : i0 + width] |= new
            self.count += count
            if self._first is not None:
                self._first[j0 : j0 + height, i0 : i0 + width][new] = stamp
        return count

    def _settle(self, lo, hi, amb, jb, j0, i0, width, xs, ys) -> None:
        """Set the flagged intervals (row offset k, pose p) of a batch to the exact cell
        test's: cell (i, j) is cleaned iff ((i + 0.5) * cell - x) ** 2 + ((j + 0.5) * cell
        - y) ** 2 <= radius * radius, in metres, as the definition (and the compiled loop)
        has it. Rare: ties are cell centres at exactly the radius."""
        cell, r2, m = self.cell, self.radius * self.radius, self._m
        single = lo.shape[1] == 1  # turning on the spot: the batch's first pose
        for k, q in zip(*np.nonzero(amb), strict=True):
            x, y = float(xs[0 if single else q]), float(ys[0 if single else q])
            row = int(jb[q]) + int(k) - j0  # the window's row
            b = (row + j0 - m + 0.5) * cell - y  # this row's centres, less the pose's y
            shift = row * width + m - i0  # flat window index = grid column + shift
            a0, a1 = int(lo[k, q]) - shift, int(hi[k, q]) - shift
            if a0 > a1:  # empty by sqrt: the exact test may still hold at the centre column
                a0 = a1 = round(x / cell - 0.5)
            a0, a1 = _settled(a0, a1, b, x, cell, r2)
            lo[k, q], hi[k, q] = (a0 + shift, a1 + shift) if a0 <= a1 else (1, 0)


def _covers(i: int, b: float, x: float, cell: float, r2: float) -> bool:
    """The definition for cell column i of a row whose centres lie ``b`` from the pose."""
    a = (i + 0.5) * cell - x
    return a * a + b * b <= r2


def _settled(lo: int, hi: int, b: float, x: float, cell: float, r2: float) -> tuple[int, int]:
    """The row's exact interval of cells near the estimate [lo, hi] (empty: lo > hi). The
    cells the definition covers in a row are one interval, so walking its ends finds it."""
    while _covers(lo - 1, b, x, cell, r2):
        lo -= 1
    while lo <= hi and not _covers(lo, b, x, cell, r2):
        lo += 1
    while _covers(hi + 1, b, x, cell, r2):
        hi += 1
    while hi >= lo and not _covers(hi, b, x, cell, r2):
        hi -= 1
    return lo, hi


def _key(seconds: float) -> str:
    return f"{seconds:g}"


# Past any run (at most engine.limits.MAX_STEPS steps), and still an int64 (the compiled
# loop's sample points): the step count of a checkpoint past the float range.
NEVER = 2**62


def boundary(seconds: float, dt: float) -> int:
    """The step count at which the coverage at ``seconds`` is sampled (at least 1: the
    initial pose counts), the one rule of both engines. A time whose steps overflow a
    float (1e308 s) is past any run's end, NEVER, where rounding raised OverflowError."""
    steps = seconds / dt
    return max(1, round(steps)) if steps < NEVER else NEVER


class CoverageTracker:
    """A block hook that feeds every step's start pose to a CoverageGrid.

    Run with ``record_poses=True``. Coverage at time ``t`` is what the steps started before
    ``t`` swept (at least the initial pose), so a checkpoint at ``t`` equals the final
    figure of a run of ``t`` seconds. ``over_time[s]`` is the coverage at ``t = s`` seconds.
    Poses are buffered and marked once per simulated second, which is what keeps the cost
    per step low.
    """

    def __init__(self, grid: CoverageGrid, dt: float, checkpoints: Sequence[float] = ()) -> None:
        self.grid, self.dt = grid, dt
        self.checkpoints = sorted(set(checkpoints))
        self.over_time: list[float] = []
        self.at: dict[str, float] = {}
        self._xs, self._ys = array("d"), array("d")
        self._first = 0  # step index of the first buffered pose
        self._second = 0  # next whole second to sample
        self._cp = 0  # next checkpoint to sample
        self._next = self._next_boundary()  # step count at which the next sample is due
        self._finished = False

    def _boundary(self, seconds: float) -> int:
        return boundary(seconds, self.dt)

    def _next_boundary(self) -> int:
        b = self._boundary(self._second)
        if self._cp < len(self.checkpoints):
            b = min(b, self._boundary(self.checkpoints[self._cp]))
        return b

    def _flush(self, upto: int) -> None:
        """Mark the buffered poses of the steps before ``upto``."""
        n = upto - self._first
        if n > 0:
            self.grid.mark(self._xs[:n], self._ys[:n], stamp=self._second)
            del self._xs[:n], self._ys[:n]
            self._first = upto

    def _sample(self, upto: int) -> None:
        """Record every sample due once ``upto`` steps have been marked."""
        pct = round(self.grid.percent, 4)
        while self._boundary(self._second) <= upto:
            self.over_time.append(pct)
            self._second += 1
        cps = self.checkpoints
        while self._cp < len(cps) and self._boundary(cps[self._cp]) <= upto:
            self.at[_key(cps[self._cp])] = pct
            self._cp += 1

    def feed(self, xs, ys) -> None:
        """Add the start poses of the next steps, in order."""
        self._xs.extend(xs)
        self._ys.extend(ys)
        end = self._first + len(self._xs)
        while self._next <= end:
            self._flush(self._next)
            self._sample(self._next)
            self._next = self._next_boundary()

    def __call__(self, state) -> None:
        self.feed(state.px, state.py)

    def finish(self, steps: int | None = None) -> dict:
        """Mark what is left and return the summary entry. ``steps`` is the number of
        steps the run completed (poses past it are dropped)."""
        if not self._finished:
            end = self._first + len(self._xs)
            self._flush(end if steps is None else min(end, steps))
            self._xs, self._ys = array("d"), array("d")
            self._finished = True
        at = {_key(c): self.at.get(_key(c)) for c in self.checkpoints}  # None: not reached
        return {
            "percent": round(self.grid.percent, 4),
            "cell": self.grid.cell,
            "floor_cells": self.grid.floor_cells,
            "cleaned_cells": self.grid.count,
            "checkpoints": at,
            "over_time": list(self.over_time),
        }

    def attach(self, result) -> dict:
        """Finish and store the summary entry in ``result.extras["coverage"]``."""
        summary = self.finish(result.steps)
        result.extras["coverage"] = summary
        return summary


def tracker_for(
    prepared,
    *,
    cell: float = DEFAULT_CELL,
    checkpoints: Sequence[float] = (),
    track_first: bool = False,
) -> CoverageTracker:
    """The tracker for a prepared run (sim.api.Prepared): its world, robot radius and dt."""
    behavior = prepared.behavior
    grid = CoverageGrid.for_world(
        prepared.world, behavior.robot.radius, cell, track_first=track_first
    )
    return CoverageTracker(grid, behavior.dt, checkpoints)
