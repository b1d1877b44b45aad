"""Compare behaviors over many seeds: every variant on every seed, in chunks of seeds on an
executor (this process, local processes or a Dask cluster), summarised in one table
(coverage at checkpoints, bumps, distance, time share per state or leaf, run faults).

A variant is a behavior file with constant overrides: ``compare`` has one per file,
``sweep`` one per grid point of a single file. Results are taken back in (variant, seed)
order whatever order chunks finish in, and fold into running aggregates: nothing keeps
every run, so memory is flat in the number of seeds, and the output is the same byte for
byte whatever the executor, the number of workers and the chunk size. Nothing here depends
on wall time.

The one function a worker runs is ``run_chunk(prepared, seeds, settings) -> rows``: a
batched engine can replace its body without touching anything around it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from roombactl.engine.errors import ExecutorLost, SimulationError, UsageError
from roombactl.engine.inputs import Naming
from roombactl.engine.limits import BEHAVIOR, seed_problem

from .coverage_options import DEFAULT_CELL, fitted_cell
from .interrupts import whole
from .observe.caps import busiest, names_line

if TYPE_CHECKING:
    from .api import Parses, Prepared
    from .executors import Executor
    from .packed import Packed

MAX_CHUNK = 50  # seeds per chunk at most: progress and Ctrl-C stay responsive
# Runs of one comparison or sweep at most (variants × seeds), each limit being sensible
# alone: 10,000 points × 1,000,001 seeds of 600 s is centuries of CPU, surely a slip.
MAX_RUNS = 100_000_000


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,7"``, ``"0-4,10"`` -> sorted unique seeds. Raises ValueError."""
    seeds: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        if not part:  # "0,,1" or "0-9,": a slip, refused as --vary refuses "1,,2"
            raise ValueError(f"empty item in {text.strip()!r}: use e.g. 0-9 or 0,3,7")
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ValueError(f"bad seed range {part!r}: use e.g. 0-9 or 0,3,7") from None
        if a < 0 or b < a:
            raise ValueError(f"bad seed range {part!r}: need 0 <= first <= last")
        if seed_problem(b):
            raise ValueError(f"bad seed {b}: must be {BEHAVIOR['sim.seed'].text()}")
        if b - a > 1_000_000:
            raise ValueError(f"seed range {part!r} is too long (at most 1,000,001 seeds)")
        seeds.update(range(a, b + 1))
    if not seeds:
        raise ValueError("no seeds given")
    return sorted(seeds)


def seeds_text(seeds: Sequence[int]) -> str:
    """Sorted seeds back to the shortest range text: [0, 1, 2, 5] -> ``"0-2,5"``."""
    parts: list[str] = []
    i = 0
    while i < len(seeds):
        j = i
        while j + 1 < len(seeds) and seeds[j + 1] == seeds[j] + 1:
            j += 1
        parts.append(str(seeds[i]) if i == j else f"{seeds[i]}-{seeds[j]}")
        i = j + 1
    return ",".join(parts)


@dataclass(frozen=True)
class Settings:
    """What every run of a comparison shares (picklable: sent to workers once).
    ``cell`` None: no coverage."""

    duration: float = 600.0
    world: str | None = None
    cell: float | None = DEFAULT_CELL
    checkpoints: tuple[float, ...] = (60.0, 300.0, 600.0)
    engine: str = "python"  # python | fast: resolved from --engine before runs start


@dataclass(frozen=True)
class Variant:
    """One row of a comparison: a file and the constants it runs with."""

    file: str
    overrides: tuple[tuple[str, str], ...] = ()


def default_checkpoints(duration: float, given: Sequence[float] = ()) -> tuple[float, ...]:
    """The checkpoints a comparison reports: the given ones (else 60, 300) up to the
    duration, and always the end of the run."""
    base = given or (60.0, 300.0)
    return tuple(sorted({c for c in base if c <= duration} | {duration}))


def prepare_variant(variant: Variant, settings: Settings, parses: Parses | None = None) -> Prepared:
    """Raises BehaviorFileError (every problem) or UsageError (a bad override or world).
    ``parses``: the files parsed so far (sim.api.prepare_parsed), for variants of one file
    (a sweep's points) to parse it once."""
    from .api import prepare_parsed

    overrides = dict(variant.overrides)
    return prepare_parsed(variant.file, {} if parses is None else parses, overrides, settings.world)


def prepare_all(
    variants: Sequence[Variant],
    settings: Settings,
    points: Sequence[str] = (),
    *,
    usage: Callable[[UsageError, str], Exception] | None = None,
    keep: Callable[[Prepared], Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list:
    """Every variant prepared; every problem of every file raised at once (one
    BehaviorFileError) before any run. With ``points`` (a sweep's label of each variant),
    a problem says at which point it arose (the file itself was checked before, so each is
    a grid point's own): the first, and how many more. A bad override or world is a
    UsageError, raised as ``usage(error, file)`` makes it if given (the CLI: ``FILE: ``).
    ``keep``: what is kept of each prepared variant, made at once (a sweep keeps its
    points packed, sim.packed: a few KB each, not ~80), else the Prepared itself.
    ``progress(done, total)`` after each variant. Ctrl-C raises KeyboardInterrupt, even
    one whose exception Python lost (sim.interrupts.requested)."""
    import dataclasses

    from roombactl.engine.errors import BehaviorFileError, UsageError

    from .interrupts import requested

    found: dict[str, tuple] = {}  # rendered -> (diagnostic, labels of the points with it)
    prepared = []
    parses: Parses = {}  # each file read and parsed once (a sweep's points: one file)
    for i, v in enumerate(variants):
        if requested():
            raise KeyboardInterrupt
        if progress is not None:
            progress(i, len(variants))
        try:
            made = prepare_variant(v, settings, parses)
            prepared.append(keep(made) if keep is not None else made)
        except BehaviorFileError as exc:
            for d in exc.diagnostics:
                found.setdefault(d.render(), (d, []))[1].append(points[i] if points else "")
        except UsageError as exc:  # --set applies to every file; --world to every run
            if usage is None:
                raise
            raise usage(exc, v.file) from None
    if progress is not None:
        progress(len(variants), len(variants))
    problems = []
    for d, labels in found.values():
        if points:
            more = f", and {len(labels) - 1:,} more" if len(labels) > 1 else ""
            d = dataclasses.replace(d, message=f"{d.message} (point {labels[0]}{more})")
        problems.append(d)
    if problems:
        raise BehaviorFileError(problems)
    return prepared


# -- the worker side ---------------------------------------------------------------------


def run_one(prepared: Prepared, seed: int, settings: Settings) -> dict:
    """One run, reduced to the figures a comparison needs (plain data). Raises
    KeyboardInterrupt if the run was cut short, so that it is never taken for whole."""
    from .api import run_fitted

    cell = settings.cell
    covered = cell is not None
    result = run_fitted(
        prepared,
        duration=settings.duration,
        seed=seed,
        diagnostics=True,
        coverage=cell if cell is not None else False,
        checkpoints=settings.checkpoints if covered else (),
    )
    if result.interrupted:
        raise KeyboardInterrupt
    return reduce_run(prepared.behavior.file, seed, result)


def reduce_run(path: str, seed: int, result) -> dict:
    """A RunResult reduced to the figures a comparison needs (plain data)."""
    from .observe.palette import unique_names

    coverage = result.extras.get("coverage") or {}
    total = max(result.steps, 1)
    # Each state or leaf by its shortest unambiguous name: a composed behavior's two
    # instances of one part (escape/GoBack, escape_home/GoBack) are two shares, not one.
    label = unique_names(n for i, n in enumerate(result.names) if result.is_leaf[i])
    shares = {
        label[name]: round(result.occupancy[i] / total, 6)
        for i, name in enumerate(result.names)
        if result.is_leaf[i]
    }
    found = result.extras.get("diagnostics", [])
    return {
        "file": path,
        "behavior": result.behavior,
        "world": result.world,
        "seed": seed,
        "steps": result.steps,
        "coverage": coverage.get("percent"),
        "checkpoints": coverage.get("checkpoints", {}),
        "over_time": coverage.get("over_time", []),
        "bumps": result.bumps,
        "distance": round(result.distance, 6),
        "transitions": result.transitions,
        "time_share": shares,
        "diagnostics": [d["check"] for d in found],
        "never_entered": [
            label[name]
            for i, name in enumerate(result.names)
            if result.is_leaf[i] and result.entries[i] == 0
        ],
    }


class RunFailed(SimulationError):
    """A failing run of a comparison: its SimulationError, with the seed it ran and the
    index of its variant (None until known), so that the one line naming the failure can
    say which run it was. Pickles as a SimulationError does (its attributes with it)."""

    seed: int | None = None
    which: int | None = None

    @classmethod
    def of(cls, error: SimulationError, seed: int) -> RunFailed:
        failed = cls(error.diagnostic, time=error.time, active=error.active)
        failed.seed = seed
        return failed

    def line(self, points: Sequence[str] = ()) -> str:
        """The diagnostic, then which run: ``(point K=1, seed 0)`` (``points``: each
        variant's label; none for compare, where the file already says which)."""
        where = [f"point {points[self.which]}"] if points and self.which is not None else []
        where += [f"seed {self.seed}"] if self.seed is not None else []
        return f"{self} ({', '.join(where)})" if where else str(self)


def run_chunk(prepared: Prepared, seeds: Sequence[int], settings: Settings) -> list[dict]:
    """Every seed of a chunk, in order: the unit of work an executor ships. On the fast
    engine the chunk shares one compiled loop (compiled, or loaded from the disk cache,
    once); its results are bit for bit the CPython engine's. A failing run raises
    RunFailed (with its seed)."""
    if settings.engine == "fast":
        from .fastpath import engine as fast

        if not fast.unsupported_prepared(prepared):
            results = _fast_results(prepared, seeds, settings)
            return [
                reduce_run(prepared.behavior.file, s, r)
                for s, r in zip(seeds, results, strict=True)
            ]
    rows = []
    for seed in seeds:
        try:
            rows.append(run_one(prepared, seed, settings))
        except SimulationError as exc:
            raise RunFailed.of(exc, seed) from None
    return rows


def _fast_results(prepared: Prepared, seeds: Sequence[int], settings: Settings) -> list:
    from .fastpath import engine as fast

    covered = settings.cell is not None
    try:
        return fast.run_chunk(
            prepared,
            seeds,
            duration=settings.duration,
            cell=settings.cell,
            checkpoints=settings.checkpoints if covered else (),
            diagnostics=True,
        )
    except SimulationError as exc:
        if len(seeds) == 1:
            raise RunFailed.of(exc, seeds[0]) from None
        # The compiled chunk does not say which seed failed: each alone, in order, until
        # one fails (only on the way out: the comparison stops there).
        return [r for s in seeds for r in _fast_results(prepared, [s], settings)]


def _variant_chunk(item, seeds: Sequence[int], settings: Settings, carried=None):
    """run_chunk for the variant ``item = (index, prepared)``, or for a packed one (a
    sweep's point: ``item`` its world, ``carried = (index, packed)``, sent with the chunk):
    a failing run says which."""
    if carried is None:
        which, prepared = item
    else:
        from .packed import unpacked

        which, packed = carried
        prepared = unpacked(packed, item)
    try:
        return run_chunk(prepared, seeds, settings)
    except RunFailed as exc:
        exc.which = which
        raise


def warm_up(prepared: Sequence[Prepared | Packed], settings: Settings) -> None:
    """On the fast engine, load every compiled loop here, once, before worker processes
    fork from this one: they inherit the machine code instead of each loading it. It is
    built here too when it is not in the disk cache yet, so that workers on this machine
    that do not inherit it (a LocalCluster's) load it from there instead of each building
    it at once."""
    if settings.engine != "fast":
        return
    from .fastpath import engine as fast
    from .fastpath import spread
    from .packed import Packed

    # Variants differing in their constants' values only (a sweep's points) share their
    # loop's template (fastpath.codegen.parametrize): loading those of TEMPLATE_SAMPLE
    # of them spread over all (as auto looks at them, fastpath.template_work) loads every
    # point's, where the others would only generate their sources here for nothing (10-20
    # ms a point). A variant with a template of its own past them loads (or builds) it in
    # its worker.
    for p in (prepared[i] for i in spread(len(prepared))):
        p = p.unpack() if isinstance(p, Packed) else p  # (a point: its loop, then dropped)
        if not fast.unsupported_prepared(p):
            fast.warm(p, settings.cell)


# -- running aggregates ------------------------------------------------------------------


class _Sum:
    """An exact running sum (Shewchuk's partials, as math.fsum keeps them), so that a mean
    is the correctly rounded one however many values went in."""

    __slots__ = ("partials",)

    def __init__(self) -> None:
        self.partials: list[float] = []

    def add(self, x: float) -> None:
        partials, i = self.partials, 0
        for y in partials:
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo:
                partials[i] = lo
                i += 1
            x = hi
        partials[i:] = [x]

    def value(self) -> float:
        return math.fsum(self.partials)

    def __repr__(self) -> str:
        return f"_Sum(total={self.value()!r})"


class Stat:
    """Mean, min and max of a stream of numbers (None values are skipped)."""

    __slots__ = ("max", "min", "n", "total")

    def __init__(self) -> None:
        self.total, self.n = _Sum(), 0
        self.min = self.max = math.nan

    def add(self, x: float | None) -> None:
        if x is None:
            return
        self.total.add(x)
        self.min = x if self.n == 0 else min(self.min, x)
        self.max = x if self.n == 0 else max(self.max, x)
        self.n += 1

    def to_json(self) -> dict:
        if not self.n:
            return {"mean": None, "min": None, "max": None}
        return {
            "mean": round(self.total.value() / self.n, 4),
            "min": round(self.min, 4),
            "max": round(self.max, 4),
        }

    def __repr__(self) -> str:  # the figures to_json gives, and over how many values
        if not self.n:
            return "Stat(n=0)"
        figures = ", ".join(f"{k}={v!r}" for k, v in self.to_json().items())
        return f"Stat({figures}, n={self.n})"


class Curve:
    """Mean, min and max coverage over time, second by second, trimmed to the shortest
    run (an interrupted or shorter run ends its curve early). Kept as arrays: a run's 600
    seconds fold in with three array operations, each element the same IEEE operation in
    the same (seed) order as a loop would do it."""

    def __init__(self) -> None:
        import numpy as np

        self.n = 0
        self.total = self.lo = self.hi = np.zeros(0)

    def add(self, series: Sequence[float]) -> None:
        import numpy as np

        if not series:
            return
        values = np.array(series, dtype=np.float64)
        if self.n == 0:
            self.total, self.lo, self.hi = values, values.copy(), values.copy()
        else:
            m = min(len(self.total), len(values))
            self.total, self.lo, self.hi = self.total[:m], self.lo[:m], self.hi[:m]
            values = values[:m]
            self.total += values
            np.minimum(self.lo, values, out=self.lo)
            np.maximum(self.hi, values, out=self.hi)
        self.n += 1

    def to_json(self) -> dict:
        return {
            "runs": self.n,
            "mean": [round(t / self.n, 4) for t in self.total.tolist()] if self.n else [],
            "min": self.lo.tolist(),
            "max": self.hi.tolist(),
        }

    def __repr__(self) -> str:  # (the arrays themselves: to_json)
        return f"Curve(runs={self.n}, seconds={len(self.total)})"


@dataclass
class Aggregate:
    """One variant's figures over its seeds, folded in as runs arrive (in seed order)."""

    variant: Variant
    behavior: str = ""
    world: str = ""
    runs: int = 0
    checkpoints: dict[str, Stat] = field(default_factory=dict)
    bumps: Stat = field(default_factory=Stat)
    distance: Stat = field(default_factory=Stat)
    shares: dict[str, _Sum] = field(default_factory=dict)
    diagnostics: dict[str, int] = field(default_factory=dict)
    never_entered: dict[str, int] = field(default_factory=dict)
    curve: Curve = field(default_factory=Curve)
    cell: float | None = None  # the grid's: settings.cell fitted to this room (None: off)

    @classmethod
    def start(cls, variant: Variant, prepared: Prepared | Packed, settings: Settings) -> Aggregate:
        """An empty aggregate that already knows its behavior, world and coverage columns,
        so that a comparison cut short before its first run still says what it ran."""
        from .packed import Packed

        keys = () if settings.cell is None else settings.checkpoints
        name = prepared.name if isinstance(prepared, Packed) else prepared.behavior.name
        world = prepared.world
        cell = settings.cell
        if cell is not None and world is not None:  # (a large room's grid is coarser)
            radius = (
                prepared.radius if isinstance(prepared, Packed) else prepared.behavior.robot.radius
            )
            cell = fitted_cell(world.width, world.height, radius, cell)
        return cls(
            variant,
            behavior=name,
            world=world.name if world is not None else "",
            checkpoints={_key(c): Stat() for c in keys},
            cell=cell,
        )

    @property
    def file(self) -> str:
        return self.variant.file

    def add(self, run: dict) -> None:
        if not self.runs:
            self.behavior, self.world = run["behavior"], run["world"]
        self.runs += 1
        for key, value in run["checkpoints"].items():
            self.checkpoints.setdefault(key, Stat()).add(value)
        self.bumps.add(run["bumps"])
        self.distance.add(run["distance"])
        for name, share in run["time_share"].items():
            self.shares.setdefault(name, _Sum()).add(share)
        for check in dict.fromkeys(run["diagnostics"]):  # once per run
            self.diagnostics[check] = self.diagnostics.get(check, 0) + 1
        for name in run["never_entered"]:
            self.never_entered[name] = self.never_entered.get(name, 0) + 1
        self.curve.add(run["over_time"])

    @property
    def time_share(self) -> dict[str, float]:
        n = max(self.runs, 1)
        return {name: round(s.value() / n, 6) for name, s in self.shares.items()}

    def coverage(self) -> dict[str, dict]:
        return {key: stat.to_json() for key, stat in self.checkpoints.items()}

    def to_json(self) -> dict:
        return {
            "file": self.file,
            "behavior": self.behavior,
            "world": self.world,
            "set": dict(self.variant.overrides),
            "runs": self.runs,
            "coverage": self.coverage(),
            "bumps": self.bumps.to_json(),
            "distance": self.distance.to_json(),
            "time_share": self.time_share,
            "diagnostics": self.diagnostics,
            "never_entered": self.never_entered,
            "over_time": self.curve.to_json(),
        }


# -- the driver --------------------------------------------------------------------------


RunSink = Callable[[int, dict], None]  # (variant index, run row), in (variant, seed) order


@dataclass
class Outcome:
    aggregates: list[Aggregate]
    total: int  # runs asked for
    done: int = 0  # runs folded in
    interrupted: bool = False  # by Ctrl-C
    lost: str | None = None  # the executor went away (ExecutorLost's message)

    @property
    def complete(self) -> bool:
        return self.done == self.total and not self.interrupted and self.lost is None

    def caption(self, figures: str = "figures so far") -> str:
        """The table's caption when the figures do not cover every run ('' when they do)."""
        if self.complete:
            return ""
        why = "interrupted" if self.lost is None else "executor lost"
        return f"{why}: {self.done} of {self.total} runs; {figures}"

    def status(self) -> dict:
        """The fields that say whether the figures cover every run (for --json)."""
        return {"complete": self.complete, "runs_done": self.done, "runs_total": self.total}


def grid_cell(aggregates: Sequence[Aggregate], settings: Settings) -> float | None:
    """The cell of a comparison's coverage grids (its JSON's ``cell``): the one asked for,
    or the coarser one its rooms fitted it to (coverage_options.fitted_cell); None when
    rooms of different sizes were fitted differently, or coverage is off."""
    if not aggregates:
        return settings.cell
    cells = {agg.cell for agg in aggregates}
    return cells.pop() if len(cells) == 1 else None


def json_payload(outcome: Outcome, seeds: Sequence[int], settings: Settings) -> dict:
    """What ``roombactl compare --json`` prints, and the API's Comparison.to_json: the
    world is the one given, else the files' own when they share it."""
    rows = outcome.aggregates
    worlds = list(dict.fromkeys(r.world for r in rows if r.world))
    coverage = settings.cell is not None
    return {
        **outcome.status(),
        "seeds": seeds_text(seeds),
        "seed_count": len(seeds),
        "duration": settings.duration,
        "world": settings.world
        if settings.world is not None
        else (worlds[0] if len(worlds) == 1 else None),
        "coverage": coverage,
        "cell": grid_cell(rows, settings),
        "checkpoints": [f"{c:g}" for c in settings.checkpoints] if coverage else [],
        "behaviors": [row.to_json() for row in rows],
    }


def runs_problem(variants: int, seeds: int, noun: str) -> str:
    """Why ``variants`` (``noun``: files, grid points) times ``seeds`` runs are too many
    (more than MAX_RUNS), without naming the inputs (each caller names both its way);
    '' if they are not."""
    runs = variants * seeds
    if runs <= MAX_RUNS:
        return ""
    return (
        f"{counted(variants, noun)} × {counted(seeds, 'seed')} is {runs} runs, more than "
        f"{MAX_RUNS}: give fewer"
    )


def counted(n: int, noun: str) -> str:
    """``1 seed``, ``2 seeds``."""
    return f"{n} {noun}{'' if n == 1 else 's'}"


def chunk_size(seeds: int, slots: int, given: int | None = None, variants: int = 1) -> int:
    """Seeds per chunk: the given size, else about four chunks per slot, at most
    MAX_CHUNK. The results do not depend on it. Many variants (a sweep's points) are work
    enough for every slot with bigger chunks, up to a variant's seeds in one: a point of
    two seeds went out as two chunks of one, each paying the chunk's own costs (sending,
    a worker unpacking the point: sim.packed) for one short run."""
    if given:
        return given
    per_variant = math.ceil(seeds / max(1, 2 * slots))
    over_all = min(seeds, math.ceil(variants * seeds / max(1, 8 * slots)))
    return max(1, min(MAX_CHUNK, max(per_variant, over_all)))


def _chunks(variants: int, seeds: Sequence[int], size: int) -> Iterator[tuple[int, list[int]]]:
    for v in range(variants):
        for i in range(0, len(seeds), size):
            yield v, list(seeds[i : i + size])


class _FirstFailure:
    """The failing run a comparison reports: that of the first chunk (in submission order:
    variant, then seed) that fails, whichever finishes first, so that the one line names
    the same run whatever -j, the executor or --chunk. Once one fails no chunk is
    submitted; the chunks before it, all submitted already, still finish (and are folded
    in), and one of them may fail first."""

    def __init__(self, seeds: Sequence[int], size: int) -> None:
        self._position = {seed: i for i, seed in enumerate(seeds)}
        self._per_variant = math.ceil(len(seeds) / size)
        self._size = size
        self.error: RunFailed | None = None
        self.chunk = 0

    def __bool__(self) -> bool:
        return self.error is not None

    def add(self, error: RunFailed) -> None:
        position = self._position.get(error.seed, 0) if error.seed is not None else 0
        chunk = (error.which or 0) * self._per_variant + position // self._size
        if self.error is None or chunk < self.chunk:
            self.error, self.chunk = error, chunk

    def upto(self, submitted: int) -> int:
        """The chunks to fold in before stopping: all submitted, or those before the failure."""
        return self.chunk if self.error is not None else submitted

    def raise_it(self) -> None:
        if self.error is not None:
            raise self.error


def _shared(prepared: Sequence) -> tuple[list, list[int] | None]:
    """What an executor sends to every worker once, and for packed variants (sim.packed)
    the index there of each one's world: the prepared variants themselves, or the worlds
    of the packed ones (each point's bytes go with its chunks)."""
    from .packed import Packed

    if not prepared or not isinstance(prepared[0], Packed):
        return list(enumerate(prepared)), None
    worlds: dict[int, tuple[int, object]] = {}  # id -> (index, world)
    for p in prepared:
        worlds.setdefault(id(p.world), (len(worlds), p.world))
    return [w for _, w in worlds.values()], [worlds[id(p.world)][0] for p in prepared]


def run_variants(
    variants: Sequence[Variant],
    prepared: Sequence[Prepared | Packed],
    seeds: Sequence[int],
    settings: Settings,
    executor: Executor,
    *,
    chunk: int | None = None,
    sinks: Sequence[RunSink] = (),
    progress: Callable[[int, int], None] | None = None,
) -> Outcome:
    """Every variant on every seed. Chunks go out at most ``executor.slots`` ahead of the
    first unfinished one; finished chunks are put back in order and each run is passed
    to ``sinks`` then folded into its variant's aggregate. Ctrl-C stops the executor and
    returns what was folded in so far (``interrupted``), and so does losing the executor
    (ExecutorLost: ``lost`` says how); a failing run (SimulationError) stops everything and
    raises RunFailed (which says the variant and the seed). Packed variants (a sweep's
    points, sim.packed) go out with their chunks, each its world's index in what is
    shared."""
    aggregates = [Aggregate.start(v, p, settings) for v, p in zip(variants, prepared, strict=True)]
    outcome = Outcome(aggregates, len(variants) * len(seeds))
    abort = True
    try:
        if executor.inherits or executor.same_machine:
            warm_up(prepared, settings)
        # No more workers than chunks (at most one a run; fewer with --chunk).
        executor.fit(len(variants) * (math.ceil(len(seeds) / chunk) if chunk else len(seeds)))
        shared, world_of = _shared(prepared)
        executor.start(_variant_chunk, shared, settings)
        size = chunk_size(len(seeds), executor.slots, chunk or executor.chunk, len(variants))
        todo = _chunks(len(variants), seeds, size)
        owner: dict[int, int] = {}  # chunk index -> variant, for chunks not yet folded in
        ready: dict[int, list[dict]] = {}
        submitted = folded = 0
        failure = _FirstFailure(seeds, size)
        while True:
            while submitted - folded < executor.slots and not failure:
                job = next(todo, None)
                if job is None:
                    break
                owner[submitted] = which = job[0]
                try:
                    if world_of is None:
                        executor.submit(submitted, which, job[1])
                    else:  # a packed point: its world is shared, its bytes go with the chunk
                        carried = (which, prepared[which])
                        executor.submit(submitted, world_of[which], job[1], carried=carried)
                except RunFailed as exc:  # (an executor that runs the chunk right here)
                    failure.add(exc)
                submitted += 1
            if folded >= failure.upto(submitted):  # (>=: a failure never waits on nothing)
                failure.raise_it()
                break
            try:
                index, rows = executor.next_done()
                ready[index] = rows
            except RunFailed as exc:
                failure.add(exc)
            while folded in ready and folded < failure.upto(submitted):
                with whole():  # a Ctrl-C never splits a chunk's rows, figures and count
                    which = owner.pop(folded)
                    for row in ready.pop(folded):
                        for sink in sinks:
                            sink(which, row)
                        outcome.aggregates[which].add(row)
                        outcome.done += 1
                    folded += 1
                if progress:
                    progress(outcome.done, outcome.total)
        abort = False
    except KeyboardInterrupt:
        outcome.interrupted = True
    except ExecutorLost as exc:  # the runs folded in so far are whole: keep them
        outcome.lost = str(exc)
    except Exception:
        # A library interrupted by Ctrl-C half-way may raise an error of its own instead of
        # the KeyboardInterrupt (numba, caching a loop it was compiling): still a Ctrl-C.
        from .interrupts import requested

        if not requested():
            raise
        outcome.interrupted = True
    finally:
        executor.close(abort=abort)
    return outcome


def variants_of(
    given: Sequence[str | Prepared],
    settings: Settings,
    overrides: dict[str, str] | None = None,
) -> tuple[list[Variant], list[Prepared]]:
    """The rows of a comparison and their prepared behaviors: each file prepared with
    ``overrides`` (every problem of every file raised at once, as prepare_all), each
    Prepared as it is (its own constants and world)."""
    from .api import Prepared

    fixed = tuple(sorted((overrides or {}).items()))
    variants = [
        Variant(g.behavior.file, g.overrides) if isinstance(g, Prepared) else Variant(g, fixed)
        for g in given
    ]
    files = [v for v, g in zip(variants, given, strict=True) if not isinstance(g, Prepared)]
    made = iter(prepare_all(files, settings))
    return variants, [g if isinstance(g, Prepared) else next(made) for g in given]


def resolve_engine(
    settings: Settings,
    engine: str,
    prepared: Sequence[Prepared | Packed],
    seed_count: int,
    naming: Naming = Naming.API,
) -> Settings:
    """``settings`` with an engine choice (``python``, ``fast``, ``auto``: --engine,
    ``engine=``) resolved for the runs of these prepared variants, each over
    ``seed_count`` seeds (a UsageError if fast cannot be, named as ``naming`` says).
    Variants differing in their constants' values only (a sweep's points) share one
    compiled loop, one build, and auto weighs the work of all of them
    (fastpath.template_work); a variant whose loop is its own pays its own build: then
    auto weighs the work of the smallest one, not all runs together."""
    import contextlib
    import dataclasses
    import functools

    from . import fastpath
    from .packed import Packed, Unpacking

    per_point = [p.steps(settings.duration) * seed_count for p in prepared]
    packed = bool(prepared) and isinstance(prepared[0], Packed)
    # (a sweep's points packed: each unpacked only if asked)
    several: Any = Unpacking(prepared) if packed else list(prepared)  # type: ignore[arg-type]
    work = min(per_point, default=0)
    if len(prepared) > 1 and engine == "auto" and fastpath.available():
        with contextlib.suppress(fastpath.TooBig):  # (choose says so: stays on CPython)
            work = fastpath.template_work(several, per_point)
    chosen = fastpath.choose(
        engine,
        work,
        batch=True,
        compiled=functools.partial(fastpath.compiled_all, several),
        sized=functools.partial(fastpath.check_size, several),
        naming=naming,
    )
    return dataclasses.replace(settings, engine=chosen)


def completed(outcome: Outcome) -> Outcome:
    """The outcome of an API call, which returns with every run (or after a Ctrl-C):
    losing the executor raises ExecutorLost."""
    if outcome.lost is not None:
        raise ExecutorLost(outcome.lost)
    return outcome


def run_all(
    files: Sequence[str | Prepared],
    seeds: Sequence[int],
    settings: Settings,
    *,
    overrides: dict[str, str] | None = None,
    jobs: int | None = None,
    executor: Executor | None = None,
    chunk: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> Outcome:
    """Every file (or Prepared) on every seed, on ``settings.engine``."""
    from .executors import make_executor

    variants, prepared = variants_of(files, settings, overrides)
    executor = executor or make_executor("local", jobs=jobs)
    return completed(
        run_variants(variants, prepared, seeds, settings, executor, chunk=chunk, progress=progress)
    )


# -- output ------------------------------------------------------------------------------


def faults_text(agg: Aggregate):
    """The faults cell: each check with the share of runs that showed it, and for
    never-entered, which states or leaves (and in how many runs)."""
    from rich.text import Text

    if not agg.runs:
        return Text("—", style="dim")  # no run, no finding either way
    if not agg.diagnostics:
        return Text("none", style="green")
    out = Text()
    for i, (check, count) in enumerate(agg.diagnostics.items()):
        if i:
            out.append("\n")
        out.append(f"{check} {count}/{agg.runs}", style="yellow")
        if check == "never-entered" and agg.never_entered:
            ranked = sorted(agg.never_entered.items(), key=lambda item: -item[1])
            names = names_line([f"{name} {n}" for name, n in ranked])  # caps.NAMES of them
            out.append(": " + names, style="yellow")
    return out


def title_text(seeds: Sequence[int], duration: float, aggregates: Sequence[Aggregate]) -> str:
    worlds = list(dict.fromkeys(a.world for a in aggregates if a.world))
    where = f" · world {worlds[0]}" if len(worlds) == 1 else ""
    return f"{counted(len(seeds), 'seed')} ({seeds_text(seeds)}) · {duration:g} s each{where}"


def render_table(rows: Sequence[Aggregate], title: str = "", caption: str = ""):
    """One rich table, a row per behavior: each figure as its mean over the seeds, with
    the min–max range under it."""
    from rich import box
    from rich.console import Group
    from rich.text import Text

    from .observe.oneline import FloorTable, PathLine, apart, line
    from .observe.oneline import title as one_line_title

    table = FloorTable(
        **one_line_title(title),
        box=box.SIMPLE_HEAD,
        header_style="bold",
        show_lines=True,
        padding=(0, 1),
        collapse_padding=True,
        pad_edge=False,
        caption=caption or _caption(rows),
        caption_style="dim",
    )
    # A label's lines (name, file, world) never wrap (observe.oneline), each its own
    # no_wrap cell line: the column's no_wrap would make rich shrink the figures' columns
    # before it. The column is as wide as the line allows, but never so narrow that two
    # same-named behaviors' files read alike (both "…ng.yaml").
    names = [r.behavior for r in rows]
    files = {n: [r.file for r in rows if r.behavior == n] for n in names if names.count(n) > 1}
    table.add_column("behavior", min_width=max(map(apart, files.values()), default=None))
    keys = list(rows[0].checkpoints) if rows else []
    for key in keys:
        table.add_column(f"cov %\n@{key}s", justify="right", no_wrap=True)
    table.add_column("bumps", justify="right", no_wrap=True)
    table.add_column("dist\n(m)", justify="right", no_wrap=True)
    table.add_column("time share\n(%)", no_wrap=True)
    table.add_column("faults", overflow="fold")
    worlds = {r.world for r in rows}
    for row in rows:
        label: list = [line(row.behavior, "bold")]
        if row.behavior in files:
            label.append(PathLine(row.file, "dim"))
        if len(worlds) > 1:
            label.append(line(f"in {row.world}", "dim"))
        cells: list = [Group(*label)]
        for key in keys:
            s = row.checkpoints[key].to_json()
            if s["mean"] is None:
                cells.append(Text("—", style="dim"))
            else:
                cells.append(
                    Text.assemble(
                        (f"{s['mean']:.1f}", "bold"),
                        "\n",
                        (_span(s["min"], s["max"]), "dim"),
                    )
                )
        b, d = row.bumps.to_json(), row.distance.to_json()
        if b["mean"] is None:
            cells += [Text("—", style="dim"), Text("—", style="dim")]
        else:
            cells.append(
                Text.assemble(
                    # (one seed's bumps are a count, not a mean: 8, not 8.0)
                    f"{b['mean']:g}" if row.bumps.n == 1 else f"{b['mean']:.1f}",
                    "\n",
                    (_span(b["min"], b["max"], "g"), "dim"),
                )
            )
            cells.append(
                Text.assemble(f"{d['mean']:.1f}", "\n", (_span(d["min"], d["max"]), "dim"))
            )
        cells.append(share_text(row.time_share))
        cells.append(faults_text(row))
        table.add_row(*cells)
    return table


def _caption(rows: Sequence[Aggregate]) -> str:
    """What the figures are: over one seed each, that seed's own (no range under them)."""
    one = bool(rows) and all(r.bumps.n <= 1 for r in rows)
    return "the figures of the one seed" if one else "mean, and min–max over the seeds"


def _span(low: float, high: float, form: str = ".0f") -> str:
    """``11–22``: the range over the seeds, in whole numbers (bumps: ``g``); none when its
    ends read the same (one seed's 19.6 read as a range "20–20" under it)."""
    lo, hi = format(low, form), format(high, form)
    return f"{lo}–{hi}" if lo != hi else ""


def share_text(shares: dict[str, float]):
    """The time-share cell: a line per state or leaf in order, or for more than
    caps.ROWS of them the largest ones then how many more (JSON and CSV have all)."""
    from rich.text import Text

    from .observe.palette import state_colors

    if not shares:
        return Text("—", style="dim")
    colors = state_colors(list(shares))
    items, rest = busiest(list(shares.items()), lambda item: item[1], in_order=False)
    out = Text()
    for i, (name, value) in enumerate(items):
        if i:
            out.append("\n")
        out.append(name, style=colors.get(name, ""))
        out.append(f" {100 * value:.1f}")
    if rest:
        out.append(f"\n… {len(rest):,} more", style="dim")
    return out


CSV_FIXED = (
    "file",
    "behavior",
    "world",
    "seed",
    "steps",
    "coverage",
    "bumps",
    "distance",
    "transitions",
)


class CsvRuns:
    """One CSV line per run, written as runs arrive (a stream: valid so far if cut short).
    The columns are known before the first run: checkpoints from the settings, time-share
    columns from the behaviors' states and leaves."""

    def __init__(self, stream, settings: Settings, leaf_names: Sequence[str]) -> None:
        import csv

        self.keys = [] if settings.cell is None else [_key(c) for c in settings.checkpoints]
        self.names = list(dict.fromkeys(leaf_names))
        self.writer = csv.writer(stream, lineterminator="\n")
        self.writer.writerow(
            [
                *CSV_FIXED,
                *(f"coverage_at_{k}" for k in self.keys),
                *(f"share_{n}" for n in self.names),
                "diagnostics",
                "never_entered",
            ]
        )

    def __call__(self, which: int, r: dict) -> None:
        self.writer.writerow(
            [r[c] for c in CSV_FIXED]
            + [r["checkpoints"].get(k) for k in self.keys]
            + [r["time_share"].get(n) for n in self.names]  # empty: not this behavior's
            + [";".join(dict.fromkeys(r["diagnostics"])), ";".join(r["never_entered"])]
        )


def _key(seconds: float) -> str:
    from .coverage import _key as coverage_key

    return coverage_key(seconds)


def leaf_names(prepared: Sequence[Prepared]) -> list[str]:
    """The names of every state or leaf that can be active, in order, as reduce_run names
    them (each behavior's shortest unambiguous ones)."""
    from .observe.palette import unique_names

    names: list[str] = []
    for p in prepared:
        compiled = p.compiled()
        active = [n for n, leaf in zip(compiled.names, compiled.is_leaf, strict=True) if leaf]
        names += unique_names(active).values()
    return list(dict.fromkeys(names))


class JsonlRuns:
    """``--out runs.jsonl``: one JSON object per run, in (variant, seed) order, with the
    variant's overrides as ``set``, written to ``stream`` as runs arrive. ``finish`` ends
    an interrupted comparison's file with a trailer line ``{"partial": true, ...}``."""

    def __init__(self, stream, variants: Sequence[Variant]) -> None:
        self.stream = stream
        self.sets = [dict(v.overrides) for v in variants]

    def __call__(self, which: int, row: dict) -> None:
        import json

        line = {"set": self.sets[which], **row}
        self.stream.write(json.dumps(line, separators=(",", ":")) + "\n")

    def finish(self, outcome: Outcome) -> None:
        import json

        if not outcome.complete:
            trailer = {"partial": True, **outcome.status()}
            self.stream.write(json.dumps(trailer, separators=(",", ":")) + "\n")


def curves(rows: Sequence[Aggregate]) -> dict[str, dict]:
    """Coverage over time per behavior (mean, min, max lists, and the number of runs)."""
    out: dict[str, dict] = {}
    for row in rows:
        curve = row.curve.to_json()
        if not curve["runs"]:
            continue
        label = row.behavior if row.behavior not in out else f"{row.behavior} ({row.file})"
        out[label] = curve
    return out
