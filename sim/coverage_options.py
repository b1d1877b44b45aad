"""Coverage options, checked before a run starts: pure Python, so that parsing them never
imports numpy (the grid itself may live in another process, see coverage_worker.py)."""

from __future__ import annotations

import math
import numbers

from roombactl.engine.limits import CHECKPOINT

DEFAULT_CELL = 0.01
MAX_CELLS = 50_000_000  # with its margin; about 150 MB of masks
# Round cell sizes (1, 2 and 5 times a power of ten), finest first: a room too large for
# the cell asked for gets the finest coarser one that fits, so that the summary's cell reads
# plainly. 5 m fits the largest room the world ranges allow (polygon points are +-10000 m).
ROUND_CELLS = (0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0)


def grid_shape(width: float, height: float, radius: float, cell: float) -> tuple[int, int, int]:
    """A coverage grid's columns and rows (cells counted by centre: one whose centre lies
    beyond the far wall is not part of it), and its size with the margin it keeps."""
    nx = max(1, math.ceil(width / cell - 0.5 - 1e-9))
    ny = max(1, math.ceil(height / cell - 0.5 - 1e-9))
    m = math.ceil(2 * radius / cell) + 3
    return nx, ny, (nx + 2 * m) * (ny + 2 * m)


def fitted_cell(width: float, height: float, radius: float, cell: float = DEFAULT_CELL) -> float:
    """The cell a room's coverage grid has: ``cell``, unless its grid is more than
    MAX_CELLS, then the finest of ROUND_CELLS above it that fits. So every room the world
    ranges allow runs with coverage, and every room that fits 1 cm cells keeps them."""
    for size in (cell, *(c for c in ROUND_CELLS if c > cell)):
        if grid_shape(width, height, radius, size)[2] <= MAX_CELLS:
            return size
    raise ValueError(f"a {width:g} m x {height:g} m room is too large for a coverage grid")


def check_size(width: float, height: float, radius: float, cell: float) -> None:
    """Raise ValueError (saying what to do) if a cell the user chose (``--cell``) is too
    fine for the room's grid to keep: left out, the cell is fitted (fitted_cell)."""
    nx, ny, total = grid_shape(width, height, radius, cell)
    if total > MAX_CELLS:
        fits = fitted_cell(width, height, radius, cell)
        raise ValueError(
            f"a {width:g} m x {height:g} m room in {cell:g} m cells is {nx} x {ny} cells, "
            f"too many to keep: the finest that fits is {fits:g} m, which a run gets with "
            "the cell left out"
        )


def checkpoint_problem(seconds: numbers.Real) -> str:
    """Why a coverage checkpoint (``--coverage-at``, the API's ``checkpoints=``) is
    refused, or '': outside engine.limits.CHECKPOINT (0 to 1e6 s, as a run's length).
    Without a bound, 1e308 s overflowed the step count it falls on: a traceback."""
    try:
        value = float(seconds)
    except OverflowError:  # (an int beyond any float: out of range too)
        value = math.inf
    return CHECKPOINT.problem(value)


def parse_checkpoints(text: str | None) -> list[float]:
    """``"60,300,600"`` -> [60.0, 300.0, 600.0]; raises ValueError on anything else."""
    if not text:
        return []
    out: list[float] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        try:
            value = float(part)
        except ValueError:
            raise ValueError(f"checkpoint {part!r} is not a number of seconds") from None
        problem = checkpoint_problem(value)
        if problem:
            raise ValueError(f"checkpoint {part!r} {problem}")
        out.append(value)
    return sorted(set(out))
