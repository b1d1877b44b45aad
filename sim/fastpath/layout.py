"""The host side of the compiled loop's arrays, in plain numpy (no numba): the run's
generator state, the coverage grid's words, its parameters and scratch rows, and the
constants the loop's coverage marking shares with them.

The engine sets runs up from here, so that a loop compiled ahead of time (an extension
module, sim.fastpath.aot) runs without importing numba; lib.py compiles the loop's side.
"""

from __future__ import annotations

import math

import numpy as np

WORD = 64  # cells per word of the grid: a bit each
BLOCK = 4  # cells per side of the squares whose "everything near is done" verdict is kept
POSES = 128  # the pose buffer: poses marked together (at most a flush's worth, or this)
LAST = 18  # the row of the segments' scratch (CV_H) that holds the last pose marked
START = (math.nan, math.nan, 1, 0, -1, False, 0)
# Bands as fractions of the disc's radius, widest first; EPS: far above rounding, far below
# a cell (in cells).
BANDS = (0.999, 0.99, 0.97, 0.94, 0.9, 0.85, 0.75, 0.6)
P_BAND = 5  # where the band table starts in CV_PAR: B, H, B / H per band
EPS = 1e-6


def rng_state(rng) -> tuple[np.ndarray, np.ndarray]:
    """The arrays the compiled draws use, from a random.Random (which is left as is)."""
    _, words, gauss_next = rng.getstate()
    mt = np.array(words, dtype=np.int64)
    gs = np.array([0.0, 0.0] if gauss_next is None else [1.0, gauss_next])
    return mt, gs


def done_words(floor: np.ndarray) -> np.ndarray:
    """The grid of done cells as the loop keeps it: row j, word w holds cells 64w..64w+63,
    a bit each (1: done or not floor); cells past the room's last column are done. A row's
    chord is a word or two: a fill is a mask, a popcount and a store per word."""
    ny, nx = floor.shape
    words = -(-nx // WORD)
    cells = np.ones((ny, words * WORD), dtype=bool)
    cells[:, :nx] = ~floor
    packed = np.packbits(cells, axis=1, bitorder="little")  # byte k: cells 8k..8k+7
    return np.ascontiguousarray(packed).view("<i8").astype(np.int64)


def done_cells(words: np.ndarray, nx: int) -> np.ndarray:
    """done_words back to bool (ny, nx)."""
    cells = np.unpackbits(words.astype("<i8").view(np.uint8), axis=1, bitorder="little")
    return cells[:, :nx].astype(bool)


def params(cell: float, radius: float) -> np.ndarray:
    """A grid's CV_PAR: the scalars the marking needs, then the band table (in cells)."""
    r = radius / cell
    band: list[float] = []
    for f in BANDS:
        # B a little less and H a little less than exact: the bound B / H only grows.
        half = r * f - EPS
        chord = math.sqrt(max(r * r - (r * f) ** 2, 0.0)) - EPS
        band += [half, chord, (half + EPS) / chord if chord > 0.0 else math.inf]
    # Slack of the "everything near is done" test: far above rounding, far below a cell.
    return np.array([cell, radius, radius * radius, 1.0 / cell, 1e-6 * cell, *band])


def row_centres(ny: int, cell: float) -> np.ndarray:
    """CV_Y: the y of row j's cell centres, (j + 0.5) * cell exactly as the cell test has it
    (a table: a vectorized loop converts no integers)."""
    return (np.arange(ny, dtype=np.float64) + 0.5) * cell


def scratch(radius: float, cell: float) -> np.ndarray:
    """A run's row flags (float64, one per row a disc can span)."""
    return np.zeros(math.ceil(2.0 * radius / cell) + 8)


def poses() -> tuple[np.ndarray, np.ndarray]:
    """A run's pose buffer (CV_PX, CV_PY): the poses since the last marking."""
    return np.empty(POSES), np.empty(POSES)


def segment_scratch(ny: int) -> tuple[np.ndarray, np.ndarray]:
    """A run's scratch for marking segments of poses: CV_H (a segment's rows: its hull and
    intervals, 18 floats per row; then row LAST, whose first two hold the last pose marked:
    NaN, none yet) and CV_R (the rows still open)."""
    H = np.empty((LAST + 1, max(ny, 2)))
    H[LAST, :2] = math.nan  # (NaN equals no pose: a zero would be a pose at the origin)
    return H, np.empty(ny, dtype=np.int64)


def unions(ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A run's empty row unions (UL, UH), and the empty record of their written parts
    (W: lows, then highs)."""
    written = np.empty((2, ny))
    written[0], written[1] = math.inf, -math.inf
    return np.full(ny, math.inf), np.full(ny, -math.inf), written
