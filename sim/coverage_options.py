"""Coverage options, checked before a run starts: pure Python, so that parsing them never
imports numpy (the grid itself may live in another process, see coverage_worker.py)."""

from __future__ import annotations

import math
import numbers

from roombactl.engine.limits import CHECKPOINT

DEFAULT_CELL = 0.01
MAX_CELLS = 50_000_000  # with its margin; about 150 MB of masks


def check_size(width: float, height: float, radius: float, cell: float) -> None:
    """Raise ValueError (saying what to do) if the grid would be too large to keep."""
    nx = math.ceil(width / cell - 0.5 - 1e-9)
    ny = math.ceil(height / cell - 0.5 - 1e-9)
    m = math.ceil(2 * radius / cell) + 3
    if (nx + 2 * m) * (ny + 2 * m) > MAX_CELLS:
        raise ValueError(
            f"a {width:g} m x {height:g} m room in {cell:g} m cells is {nx} x {ny} cells, "
            "too many to keep: choose a larger cell size"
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
