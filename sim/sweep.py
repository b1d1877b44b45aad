"""Parameter sweeps: one behavior over a grid of constant values times seeds.

A sweep is a comparison (sim.compare) whose variants are the grid points: each point is
the file with ``--set`` overrides for the varied constants, run on every seed by the same
executors, folded into the same running aggregates. This module only builds the grid and
shows the result: a table with the best point marked, JSON and CSV with the same figures.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from .compare import (
    Aggregate,
    Outcome,
    Settings,
    Variant,
    faults_text,
    grid_cell,
    seeds_text,
)

if TYPE_CHECKING:
    from .api import Prepared
    from .packed import Packed

MAX_VALUES = 1_000  # values of one varied constant
MAX_POINTS = 10_000  # grid points in all


@dataclass(frozen=True)
class Vary:
    """A varied constant and its values, as texts ``--set`` accepts."""

    name: str
    values: tuple[str, ...]


def _number(text: str, what: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(f"{what} {text.strip()!r} is not a number") from None
    if not math.isfinite(value):
        raise ValueError(f"{what} {text.strip()!r} must be finite")
    return value


def _format(x: float) -> str:
    """A grid value as --set text: 12 significant digits, so that 0.1 + 0.2 steps read
    0.3, and a whole number without a fraction."""
    text = f"{x:.12g}"
    return "0" if text == "-0" else text


def parse_vary(text: str) -> Vary:
    """``NAME=a:b:n`` (n evenly spaced values from a to b, both included) or
    ``NAME=v1,v2,...``. Raises ValueError saying what is wrong."""
    name, sep, spec = text.partition("=")
    name, spec = name.strip(), spec.strip()
    if not sep or not name or not spec:
        raise ValueError(f"expects NAME=FIRST:LAST:COUNT or NAME=V1,V2,..., got {text!r}")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ValueError(f"{name}: a range is FIRST:LAST:COUNT, got {spec!r}")
        a, b = _number(parts[0], f"{name}: first value"), _number(parts[1], f"{name}: last value")
        try:
            n = int(parts[2])
        except ValueError:
            raise ValueError(f"{name}: COUNT {parts[2].strip()!r} is not a whole number") from None
        if not 1 <= n <= MAX_VALUES:
            raise ValueError(f"{name}: COUNT must be between 1 and {MAX_VALUES}, got {n}")
        if n == 1:
            values = [_format(a)]
        elif a == b:  # a grid of COUNT copies of one point: surely a slip
            raise ValueError(f"{name}: FIRST and LAST are equal ({spec!r}): COUNT must be 1")
        else:
            points = [b if i == n - 1 else a + (b - a) * i / (n - 1) for i in range(n)]
            if not all(map(math.isfinite, points)):  # LAST - FIRST past the float range
                raise ValueError(
                    f"{name}: the {n} values of {spec!r} are not all finite numbers: "
                    "LAST - FIRST is too large"
                )
            values = [_format(x) for x in points]
            if len(set(values)) < n:
                raise ValueError(
                    f"{name}: {n} values from {parts[0].strip()} to {parts[1].strip()} are "
                    "too close to tell apart at 12 significant digits"
                )
    else:
        values = [v.strip() for v in spec.split(",")]
        if not all(values):
            raise ValueError(f"{name}: empty value in {spec!r}")
        seen: dict[float, str] = {}
        for v in values:
            x = _number(v, f"{name}: value")
            if x in seen:  # one point twice, run twice over for nothing (5 and 5.0 too)
                raise ValueError(f"{name}: value {v!r} given twice in {spec!r}")
            seen[x] = v
        if len(values) > MAX_VALUES:
            raise ValueError(f"{name}: at most {MAX_VALUES} values")
    return Vary(name, tuple(values))


def check_names(varies: Sequence[Vary], prepared: Prepared, fixed: dict[str, str]) -> None:
    """Every varied name is a constant of the file (with a did-you-mean, as for --set),
    named once, and not also fixed with --set. Raises engine.inputs.InputError (named as
    its caller names ``vary``: ``--vary NAME``, ``vary['NAME']``)."""
    from roombactl.engine.expressions import constant_hint
    from roombactl.engine.inputs import problem

    constants = prepared.behavior.constants
    seen: set[str] = set()
    for vary in varies:
        if vary.name not in constants:
            known = constant_hint(vary.name, constants)
            raise problem("vary", f"unknown constant{known}", key=vary.name)
        if vary.name in seen:
            raise problem("vary", "given twice", key=vary.name)
        if vary.name in fixed:
            raise problem("vary", "also fixes it", key=vary.name, other="set")
        seen.add(vary.name)
    points = math.prod(len(v.values) for v in varies)
    if points > MAX_POINTS:
        raise problem("vary", f"{points} grid points, more than {MAX_POINTS}")


def grid(file: str, varies: Sequence[Vary], fixed: dict[str, str]) -> list[Variant]:
    """One variant per grid point; the first --vary changes slowest."""
    out: list[Variant] = []
    for point in itertools.product(*(v.values for v in varies)):
        pairs = {**fixed, **{v.name: value for v, value in zip(varies, point, strict=True)}}
        out.append(Variant(file, tuple(sorted(pairs.items()))))
    return out


def points_of(
    file: str, varies: Sequence[Vary], fixed: dict[str, str]
) -> tuple[list[Variant], list[dict[str, str]], list[str]]:
    """The grid's variants, each point's varied values as given (the table's columns) and
    its label (``NAME=V NAME=V``: which point a problem arose at)."""
    variants = grid(file, varies, fixed)
    names = [v.name for v in varies]
    labels = [{n: dict(v.overrides)[n] for n in names} for v in variants]
    return variants, labels, [" ".join(f"{n}={point[n]}" for n in names) for point in labels]


@dataclass(frozen=True)
class Point:
    """One grid point's figures over the seeds: an item of ``sweep --json``'s points."""

    values: dict[str, float]  # the varied constants, as the behavior evaluated them
    best: bool
    aggregate: Aggregate = field(repr=False)

    def to_json(self) -> dict:
        return point_json(self.aggregate, self.values, self.best)

    def __repr__(self) -> str:
        a = self.aggregate
        return (
            f"Point(values={self.values!r}, best={self.best}, runs={a.runs}, "
            f"coverage={a.checkpoints!r}, bumps={a.bumps!r}, distance={a.distance!r})"
        )


@dataclass
class Sweep:
    """What a sweep found: a Point per grid point (the first --vary changing slowest) and
    which is ``best`` (its index: the highest mean coverage at the end; None with no run)."""

    file: str
    behavior: str
    world: str
    seeds: list[int]
    settings: Settings
    fixed: dict[str, str]
    varies: tuple[Vary, ...]
    points: list[Point]
    best: int | None
    outcome: Outcome = field(repr=False)

    @classmethod
    def of(
        cls,
        file: str,
        base: Prepared,
        varies: Sequence[Vary],
        fixed: dict[str, str],
        prepared: Sequence[Packed],
        seeds: Sequence[int],
        settings: Settings,
        outcome: Outcome,
    ) -> Sweep:
        aggs = outcome.aggregates
        best = best_point(aggs, score_key(settings.duration)) if outcome.done else None
        points = [
            Point(point_values(p, varies), i == best, a)
            for i, (p, a) in enumerate(zip(prepared, aggs, strict=True))
        ]
        world = aggs[0].world if aggs and aggs[0].world else base.world.name
        return cls(
            file, base.behavior.name, world, list(seeds), settings,
            dict(fixed), tuple(varies), points, best, outcome,
        )  # fmt: skip

    def to_json(self) -> dict:
        """What ``roombactl sweep --json`` prints."""
        settings = self.settings
        return {
            **self.outcome.status(),
            "file": self.file,
            "behavior": self.behavior,
            "world": self.world,
            "seeds": seeds_text(self.seeds),
            "seed_count": len(self.seeds),
            "duration": settings.duration,
            "cell": grid_cell(self.outcome.aggregates, settings),
            "checkpoints": [f"{c:g}" for c in settings.checkpoints],
            "set": self.fixed,
            "vary": {v.name: list(v.values) for v in self.varies},
            "ranked_by": f"coverage at {score_key(settings.duration)} s, mean",
            "best": self.best,
            "points": [p.to_json() for p in self.points],
        }

    def __repr__(self) -> str:
        names = ", ".join(v.name for v in self.varies)
        return (
            f"<Sweep of {self.behavior} over {names}: {len(self.points)} points x "
            f"{len(self.seeds)} seeds, {self.settings.duration:g} s each, best {self.best}>"
        )


def point_values(point: Packed, varies: Sequence[Vary]) -> dict[str, float]:
    """The varied constants' values at a point, as the behavior evaluated them."""
    return {v.name: point.constants[v.name] for v in varies}


def score_key(duration: float) -> str:
    """The checkpoint a sweep ranks by: coverage at the end of the run."""
    return f"{duration:g}"


def best_point(aggregates: Sequence[Aggregate], key: str) -> int | None:
    """The point with the highest mean coverage at ``key`` (the first of equals)."""
    best, score = None, -math.inf
    for i, agg in enumerate(aggregates):
        stat = agg.checkpoints.get(key)
        mean = stat.to_json()["mean"] if stat is not None else None
        if mean is not None and mean > score:
            best, score = i, mean
    return best


def render_table(
    aggregates: Sequence[Aggregate],
    values: Sequence[dict[str, str]],
    key: str,
    best: int | None,
    title: str = "",
    caption: str = "",
    where: str = "",
):
    """A row per grid point: the varied values, coverage at the end (mean, min, max),
    bumps and distance (means), faults; the best point marked. The title's first line
    ends in ``where`` (` in lab`), which a narrow terminal never cuts."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    from .observe.oneline import title as one_line_title

    # The behavior's name is in the title: it never wraps either (observe.oneline).
    table = Table(
        **one_line_title(title, keep=where),
        box=box.SIMPLE_HEAD,
        header_style="bold",
        padding=(0, 1),
        collapse_padding=True,
        pad_edge=False,
        caption=caption or "over the seeds; ★ best mean coverage",
        caption_style="dim",
    )
    table.add_column("", no_wrap=True)
    names = list(values[0]) if values else []
    for name in names:
        table.add_column(name, justify="right", no_wrap=True)
    table.add_column(f"cov %\n@{key}s", justify="right", no_wrap=True)
    table.add_column("min", justify="right", no_wrap=True)
    table.add_column("max", justify="right", no_wrap=True)
    table.add_column("bumps", justify="right", no_wrap=True)
    table.add_column("dist\n(m)", justify="right", no_wrap=True)
    # No max_width: as compare's, the column is as wide as the line allows (COLUMNS, or
    # unwrapped off a terminal), folded only when it must be.
    table.add_column("faults", overflow="fold")
    dash = Text("—", style="dim")
    for i, (agg, point) in enumerate(zip(aggregates, values, strict=True)):
        cov = agg.checkpoints[key].to_json() if key in agg.checkpoints else {"mean": None}
        b, d = agg.bumps.to_json(), agg.distance.to_json()
        style = "bold green" if i == best else ""
        cells = [Text("★", style="bold green") if i == best else Text("")]
        cells += [Text(point[name], style=style) for name in names]
        if cov["mean"] is None:
            cells += [dash, dash, dash]
        else:
            cells += [
                Text(f"{cov['mean']:.1f}", style=style or "bold"),
                Text(f"{cov['min']:.1f}", style="dim"),
                Text(f"{cov['max']:.1f}", style="dim"),
            ]
        cells.append(Text(f"{b['mean']:.1f}") if b["mean"] is not None else dash)
        cells.append(Text(f"{d['mean']:.1f}") if d["mean"] is not None else dash)
        cells.append(faults_text(agg))
        table.add_row(*cells)
    return table


def point_json(agg: Aggregate, values: dict[str, float], best: bool) -> dict:
    data = agg.to_json()
    return {
        "values": values,
        "best": best,
        "runs": data["runs"],
        "coverage": data["coverage"],
        "bumps": data["bumps"],
        "distance": data["distance"],
        "time_share": data["time_share"],
        "diagnostics": data["diagnostics"],
        "never_entered": data["never_entered"],
    }


def write_csv(
    stream,
    aggregates: Sequence[Aggregate],
    values: Sequence[dict[str, float]],
    keys: Sequence[str],
    best: int | None,
    leaves: Sequence[str] = (),
) -> None:
    """One line per grid point, with the figures of the JSON output: time shares a column
    per state or leaf (``leaves``), empty for a point with no run."""
    import csv

    names = list(values[0]) if values else []
    writer = csv.writer(stream, lineterminator="\n")
    stats = ("mean", "min", "max")
    writer.writerow(
        [
            *names,
            "best",
            "runs",
            *(f"coverage_at_{k}_{s}" for k in keys for s in stats),
            *(f"bumps_{s}" for s in stats),
            *(f"distance_{s}" for s in stats),
            *(f"share_{n}" for n in leaves),
            "diagnostics",
            "never_entered",
        ]
    )
    for i, (agg, point) in enumerate(zip(aggregates, values, strict=True)):
        coverage = agg.coverage()
        b, d = agg.bumps.to_json(), agg.distance.to_json()
        shares = agg.time_share if agg.runs else {}
        writer.writerow(
            [point[n] for n in names]
            + [int(i == best), agg.runs]
            + [coverage.get(k, {}).get(s) for k in keys for s in stats]
            + [b[s] for s in stats]
            + [d[s] for s in stats]
            + [shares.get(n) for n in leaves]
            + [";".join(f"{c}:{n}" for c, n in agg.diagnostics.items())]
            + [";".join(f"{c}:{n}" for c, n in agg.never_entered.items())]
        )
