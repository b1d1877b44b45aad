"""Compare behaviors over many seeds: every behavior on every seed, in parallel processes,
summarised in one table (coverage at checkpoints, bumps, distance, time share per state
or leaf, run diagnostics).

Each run is deterministic and results are gathered in (behavior, seed) order, so the output
is the same whatever the number of processes. Nothing here depends on wall time.
"""

from __future__ import annotations

import math
import os
import signal
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

from .coverage_options import DEFAULT_CELL


def parse_seeds(text: str) -> list[int]:
    """``"0-9"``, ``"0,3,7"``, ``"0-4,10"`` -> sorted unique seeds. Raises ValueError."""
    seeds: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        lo, sep, hi = part.partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ValueError(f"bad seed range {part!r}: use e.g. 0-9 or 0,3,7") from None
        if a < 0 or b < a:
            raise ValueError(f"bad seed range {part!r}: need 0 <= first <= last")
        if b - a > 100_000:
            raise ValueError(f"seed range {part!r} is too long")
        seeds.update(range(a, b + 1))
    if not seeds:
        raise ValueError("no seeds given")
    return sorted(seeds)


@dataclass(frozen=True)
class Settings:
    """What every run of a comparison shares (picklable: sent to worker processes)."""

    duration: float = 600.0
    overrides: tuple[tuple[str, str], ...] = ()
    world: str | None = None
    cell: float = DEFAULT_CELL
    checkpoints: tuple[float, ...] = (60.0, 300.0, 600.0)
    engine: str = "python"  # python | fast | auto (sim.fastpath)


def default_checkpoints(duration: float, given: Sequence[float] = ()) -> tuple[float, ...]:
    """The checkpoints a comparison reports: the given ones (else 60, 300) up to the
    duration, and always the end of the run."""
    base = given or (60.0, 300.0)
    return tuple(sorted({c for c in base if c <= duration} | {duration}))


_prepared: dict[tuple, object] = {}


def _prepare(path: str, settings: Settings):
    from .api import prepare

    key = (path, settings.overrides, settings.world)
    if key not in _prepared:
        _prepared[key] = prepare(path, overrides=dict(settings.overrides), world=settings.world)
    return _prepared[key]


def run_one(path: str, seed: int, settings: Settings) -> dict:
    """One run, reduced to the figures a comparison needs (plain data)."""
    from .api import run

    result = run(
        _prepare(path, settings),
        duration=settings.duration,
        seed=seed,
        diagnostics=True,
        coverage=settings.cell,
        checkpoints=settings.checkpoints,
    )
    return reduce_run(path, seed, result)


def run_seeds(path: str, seeds: Sequence[int], settings: Settings) -> list[dict]:
    """Several seeds of one file, reduced like run_one. On the fast engine the behavior is
    compiled (or loaded from the cache) once for the whole chunk."""
    from . import fastpath

    prepared = _prepare(path, settings)
    total = prepared.steps(settings.duration) * len(seeds)
    if fastpath.choose(settings.engine, total) == "fast":
        from .fastpath import engine as fast

        if not fast.unsupported_prepared(prepared):
            results = fast.run_chunk(
                prepared,
                seeds,
                duration=settings.duration,
                cell=settings.cell,
                checkpoints=settings.checkpoints,
                diagnostics=True,
            )
            return [reduce_run(path, s, r) for s, r in zip(seeds, results, strict=True)]
    return [run_one(path, s, settings) for s in seeds]


def reduce_run(path: str, seed: int, result) -> dict:
    """A RunResult reduced to the figures a comparison needs (plain data)."""
    from .observe.palette import short_name

    coverage = result.extras["coverage"]
    total = max(result.steps, 1)
    shares = {
        short_name(name): round(result.occupancy[i] / total, 6)
        for i, name in enumerate(result.names)
        if result.is_leaf[i]
    }
    return {
        "file": path,
        "behavior": result.behavior,
        "seed": seed,
        "steps": result.steps,
        "coverage": coverage["percent"],
        "checkpoints": coverage["checkpoints"],
        "over_time": coverage["over_time"],
        "bumps": result.bumps,
        "distance": round(result.distance, 6),
        "transitions": result.transitions,
        "time_share": shares,
        "diagnostics": [d["check"] for d in result.extras.get("diagnostics", [])],
    }


def _run_task(task: tuple[str, int, Settings]) -> dict:
    return run_one(*task)


def _run_chunk_task(task: tuple[str, list[int], Settings]) -> list[dict]:
    return run_seeds(*task)


def _fast_chunks(
    files: Sequence[str], seeds: Sequence[int], settings: Settings, jobs: int
) -> list[tuple[str, list[int], Settings]] | None:
    """Chunks of seeds per file when the comparison runs on the fast engine, else None.
    A few chunks per process: each compiles (or loads) the behavior once."""
    from . import fastpath

    steps = round(settings.duration * 60) * len(files) * len(seeds)  # dt-free estimate
    if settings.engine == "python" or fastpath.choose(settings.engine, steps) != "fast":
        return None
    size = max(1, -(-len(seeds) // (jobs * 4)))
    return [
        (f, list(seeds[i : i + size]), settings) for f in files for i in range(0, len(seeds), size)
    ]


def _ignore_sigint() -> None:
    # Ctrl-C is the parent's to handle: a worker that caught it would return a run cut
    # short as if it were complete.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run_all(
    files: Sequence[str],
    seeds: Sequence[int],
    settings: Settings,
    *,
    jobs: int | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> list[dict]:
    """Every file on every seed; results in (file, seed) order whatever ``jobs`` is.
    ``progress(done, total)`` is called as runs complete."""
    jobs = max(1, jobs or os.cpu_count() or 1)
    chunks = _fast_chunks(files, seeds, settings, jobs)
    if chunks is not None:
        return _run_chunks(chunks, jobs, progress)
    tasks = [(f, s, settings) for f in files for s in seeds]
    results: list[dict | None] = [None] * len(tasks)
    if jobs == 1 or len(tasks) == 1:
        for i, task in enumerate(tasks):
            results[i] = _run_task(task)
            if progress:
                progress(i + 1, len(tasks))
        return results  # type: ignore[return-value]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else None)
    pool = ProcessPoolExecutor(
        max_workers=min(jobs, len(tasks)), mp_context=context, initializer=_ignore_sigint
    )
    try:
        futures = {pool.submit(_run_task, task): i for i, task in enumerate(tasks)}
        for done, future in enumerate(as_completed(futures), start=1):
            results[futures[future]] = future.result()
            if progress:
                progress(done, len(tasks))
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()
    return results  # type: ignore[return-value]


def _run_chunks(chunks, jobs: int, progress) -> list[dict]:
    """Chunks in processes; results in (file, seed) order, as run_all promises."""
    total = sum(len(c[1]) for c in chunks)
    for path in dict.fromkeys(c[0] for c in chunks):
        # Compile (or load) each loop here, once: forked workers inherit it.
        run_seeds(path, [0], replace(chunks[0][2], duration=1e-9, engine="fast"))
    out: list[list[dict] | None] = [None] * len(chunks)
    if jobs == 1 or len(chunks) == 1:
        done = 0
        for i, chunk in enumerate(chunks):
            out[i] = _run_chunk_task(chunk)
            done += len(chunk[1])
            if progress:
                progress(done, total)
    else:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        pool = ProcessPoolExecutor(
            max_workers=min(jobs, len(chunks)), mp_context=context, initializer=_ignore_sigint
        )
        try:
            futures = {pool.submit(_run_chunk_task, c): i for i, c in enumerate(chunks)}
            done = 0
            for future in as_completed(futures):
                i = futures[future]
                out[i] = future.result()
                done += len(chunks[i][1])
                if progress:
                    progress(done, total)
        except BaseException:
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        pool.shutdown()
    return [r for part in out for r in part]  # type: ignore[union-attr]


@dataclass
class Row:
    """One behavior's aggregate over its seeds."""

    file: str
    behavior: str
    runs: list[dict]
    checkpoints: dict[str, dict] = field(default_factory=dict)
    bumps: dict = field(default_factory=dict)
    distance: dict = field(default_factory=dict)
    time_share: dict[str, float] = field(default_factory=dict)
    diagnostics: dict[str, int] = field(default_factory=dict)

    def to_json(self) -> dict:
        return {
            "file": self.file,
            "behavior": self.behavior,
            "seeds": [r["seed"] for r in self.runs],
            "coverage": self.checkpoints,
            "bumps": self.bumps,
            "distance": self.distance,
            "time_share": self.time_share,
            "diagnostics": self.diagnostics,
            "runs": self.runs,
        }


def _stats(values: Sequence[float]) -> dict:
    vals = [v for v in values if v is not None]
    if not vals:
        return {"mean": None, "min": None, "max": None}
    return {
        "mean": round(math.fsum(vals) / len(vals), 4),
        "min": round(min(vals), 4),
        "max": round(max(vals), 4),
    }


def aggregate(files: Sequence[str], results: Sequence[dict]) -> list[Row]:
    rows: list[Row] = []
    for path in files:
        runs = [r for r in results if r["file"] == path]
        row = Row(path, runs[0]["behavior"] if runs else path, runs)
        keys = list(runs[0]["checkpoints"]) if runs else []
        row.checkpoints = {k: _stats([r["checkpoints"].get(k) for r in runs]) for k in keys}
        row.bumps = _stats([r["bumps"] for r in runs])
        row.distance = _stats([r["distance"] for r in runs])
        names: list[str] = []
        for r in runs:
            names += [n for n in r["time_share"] if n not in names]
        row.time_share = {
            n: round(math.fsum(r["time_share"].get(n, 0.0) for r in runs) / len(runs), 6)
            for n in names
        }
        counts: dict[str, int] = {}
        for r in runs:
            for check in dict.fromkeys(r["diagnostics"]):  # once per run
                counts[check] = counts.get(check, 0) + 1
        row.diagnostics = counts
        rows.append(row)
    return rows


def render_table(rows: Sequence[Row], title: str = ""):
    """One rich table, a row per behavior: each figure as its mean over the seeds, with
    the min–max range under it."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    from .observe.palette import state_colors

    table = Table(
        title=title or None,
        box=box.SIMPLE_HEAD,
        header_style="bold",
        show_lines=True,
        padding=(0, 1),
        collapse_padding=True,
        pad_edge=False,
        caption="mean, and min–max over the seeds",
        caption_style="dim",
    )
    table.add_column("behavior", overflow="fold", max_width=24)
    keys = list(rows[0].checkpoints) if rows else []
    for key in keys:
        table.add_column(f"cov %\n@{key}s", justify="right", no_wrap=True)
    table.add_column("bumps", justify="right", no_wrap=True)
    table.add_column("dist\n(m)", justify="right", no_wrap=True)
    table.add_column("time share\n(%)", no_wrap=True)
    table.add_column("faults", overflow="fold")
    names = [r.behavior for r in rows]
    for row in rows:
        n = len(row.runs)
        label = Text(row.behavior, style="bold")
        if names.count(row.behavior) > 1:
            label.append(f"\n{row.file}", style="dim")
        cells = [label]
        for key in keys:
            s = row.checkpoints[key]
            if s["mean"] is None:
                cells.append(Text("—", style="dim"))
            else:
                cells.append(
                    Text.assemble(
                        (f"{s['mean']:.1f}", "bold"),
                        "\n",
                        (f"{s['min']:.0f}–{s['max']:.0f}", "dim"),
                    )
                )
        b, d = row.bumps, row.distance
        cells.append(Text.assemble(f"{b['mean']:.1f}", "\n", (f"{b['min']:g}–{b['max']:g}", "dim")))
        cells.append(
            Text.assemble(f"{d['mean']:.1f}", "\n", (f"{d['min']:.0f}–{d['max']:.0f}", "dim"))
        )
        colors = state_colors(list(row.time_share))
        share = Text()
        for i, (name, value) in enumerate(row.time_share.items()):
            if i:
                share.append("\n")
            share.append(name, style=colors.get(name, ""))
            share.append(f" {100 * value:.1f}")
        cells.append(share)
        diag = Text()
        for i, (check, count) in enumerate(row.diagnostics.items()):
            if i:
                diag.append("\n")
            diag.append(f"{check} {count}/{n}", style="yellow")
        cells.append(diag if row.diagnostics else Text("none", style="green"))
        table.add_row(*cells)
    return table


CSV_FIXED = ("file", "behavior", "seed", "steps", "coverage", "bumps", "distance", "transitions")


def write_csv(stream, rows: Sequence[Row]) -> None:
    """One line per run."""
    import csv

    keys = list(rows[0].checkpoints) if rows else []
    names: list[str] = []
    for row in rows:
        names += [n for n in row.time_share if n not in names]
    writer = csv.writer(stream, lineterminator="\n")
    writer.writerow(
        [
            *CSV_FIXED,
            *(f"coverage_at_{k}" for k in keys),
            *(f"share_{n}" for n in names),
            "diagnostics",
        ]
    )
    for row in rows:
        for r in row.runs:
            writer.writerow(
                [r[c] for c in CSV_FIXED]
                + [r["checkpoints"].get(k) for k in keys]
                + [r["time_share"].get(n, 0.0) for n in names]
                + [";".join(r["diagnostics"])]
            )


def curves(rows: Sequence[Row]) -> dict[str, list[list[float]]]:
    """Coverage over time per behavior (runs x seconds), trimmed to the shortest run."""
    out: dict[str, list[list[float]]] = {}
    for row in rows:
        series = [r["over_time"] for r in row.runs if r["over_time"]]
        if not series:
            continue
        n = min(len(s) for s in series)
        label = row.behavior if row.behavior not in out else f"{row.behavior} ({row.file})"
        out[label] = [s[:n] for s in series]
    return out
