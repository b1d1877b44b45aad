"""The compiled fast path gives the CPython engine's results exactly.

Pinned for every shipped behavior in every shipped world, on several seeds: step by step
(every traced step and event) on short runs, and the whole summary (final pose, counts,
distance, coverage at checkpoints and per second, run diagnostics) on 600 s runs. The
pieces are pinned too: draws against random.Random, hypot against math.hypot, geometry
against sim.geometry, coverage marking against brute force.

Skipped when numba is not installed. Compiled loops are cached on disk (the user's cache
directory, as the CLI uses it), so only a first session pays for compiling them.
"""

from __future__ import annotations

import json
import math
import os
import random
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from own_loops import own_lab_fsm

numba = pytest.importorskip("numba")

from click.testing import CliRunner  # noqa: E402
from roombactl.cli import main  # noqa: E402
from roombactl.engine.errors import SimulationError, UsageError  # noqa: E402
from roombactl.sim import fastpath  # noqa: E402
from roombactl.sim import geometry as geo  # noqa: E402
from roombactl.sim.api import prepare, run  # noqa: E402
from roombactl.sim.coverage import CoverageGrid  # noqa: E402
from roombactl.sim.fastpath import lib  # noqa: E402
from roombactl.sim.observe.records import Sink  # noqa: E402
from roombactl.sim.world import shipped_worlds  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
BEHAVIORS = sorted(str(p.relative_to(ROOT)) for p in (ROOT / "behaviors").glob("*.yaml"))
WORLDS = shipped_worlds()
CASES = [(b, w) for b in BEHAVIORS for w in WORLDS]


class Steps(Sink):
    """Every step exactly as the loop emits it, events included."""

    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        self.rows.append((k, x, y, theta, v, w, bumper, active, tuple(events)))


def _both(path, world, **kw):
    prepared = prepare(path, world=world)
    out = []
    for engine in ("python", "fast"):
        sink = Steps()
        result = run(prepared, sinks=[sink], engine=engine, **kw)
        out.append((result, sink.rows))
    return out


def _same_result(a, b) -> None:
    fields = [
        "steps",
        "names",
        "entries",
        "occupancy",
        "transitions",
        "events",
        "bumps",
        "distance",
        "final_pose",
        "final_command",
        "interrupted",
        "extras",
    ]
    for name in fields:
        assert getattr(a, name) == getattr(b, name), name


# -- whole runs --------------------------------------------------------------------------
@pytest.mark.parametrize(("path", "world"), CASES)
def test_short_runs_are_identical_step_by_step(path, world):
    for seed in (0, 1, 2):
        (a, rows_a), (b, rows_b) = _both(path, world, seed=seed, duration=20, diagnostics=True)
        assert rows_a == rows_b and len(rows_a) == 1200
        assert all(type(r[6]) is bool for r in rows_b)  # the bumper stays a bool
        _same_result(a, b)


@pytest.mark.parametrize(("path", "world"), CASES)
def test_600_s_runs_end_identical_with_coverage_and_diagnostics(path, world):
    prepared = prepare(path, world=world)
    for seed in (0, 7):
        kw = dict(
            seed=seed, duration=600, diagnostics=True, coverage=True, checkpoints=(60, 300, 600)
        )
        a = run(prepared, engine="python", **kw)
        b = run(prepared, engine="fast", **kw)
        _same_result(a, b)
        assert list(b.extras) == list(a.extras)  # same order in --json
        # One figure a second, 0 to the end: 600 s, or the second it docked in (a run
        # that enters a top-level final state ends there).
        seconds = 600 if b.finished is None else math.floor(b.steps * prepared.behavior.dt)
        assert len(b.extras["coverage"]["over_time"]) == seconds + 1


@pytest.mark.parametrize("dt", [0.002, 0.3])
def test_coverage_is_identical_whatever_the_step(tmp_path, dt):
    """A step of 2 ms fills the compiled loop's pose buffer several times a second (it is
    then marked before the second ends); one of 0.3 s flushes every few steps. Coverage,
    at checkpoints and per second, is the CPython engine's either way."""
    text = (ROOT / "behaviors/fsm.yaml").read_text(encoding="utf-8") + f"\nsim:\n  dt: {dt}\n"
    path = tmp_path / "fsm.yaml"
    path.write_text(text, encoding="utf-8")
    prepared = prepare(str(path))
    kw = dict(seed=3, duration=40, coverage=True, checkpoints=(7, 20))
    a = run(prepared, engine="python", **kw)
    b = run(prepared, engine="fast", **kw)
    _same_result(a, b)
    assert b.extras["coverage"] == a.extras["coverage"]


def test_run_chunk_equals_one_run_per_seed():
    from roombactl.sim.fastpath.engine import run_chunk

    prepared = prepare("behaviors/roomba-bt.yaml", world="furnished-lab")
    seeds = [3, 0, 11]
    chunk = run_chunk(
        prepared, seeds, duration=90, cell=0.02, checkpoints=(30, 90), diagnostics=True
    )
    for seed, got in zip(seeds, chunk, strict=True):
        want = run(
            prepared, seed=seed, duration=90, coverage=0.02, checkpoints=(30, 90), diagnostics=True
        )
        _same_result(want, got)


def test_every_library_function_and_operator_compiles_identically(write):
    path = write(
        """
        kind: fsm
        name: lib
        initial: A
        states:
          A:
            on_enter:
              a: uniform(-1, 1) + normal(0, 0.3) + normal(1, 2)
              b: min(a, 0.2, -0.1 * t) + max(a, t, 0.5) + abs(a) + sqrt(abs(a) + 1)
              c: hypot(a, b) + sin(a) * cos(b) + tan(0.3) + asin(0.2) + acos(-0.3) + atan(a)
              d: atan2(a, b) + exp(a / 4) + log(2 + abs(a)) + log(3 + abs(b), 2) + floor(b) + ceil(a)
              g: clamp(a * 3, -1, 1) + sign(b) + wrap_angle(a * 9) + lerp(a, b, 0.25)
              f: (1.5 + abs(a)) ** 1.7 + b % 0.7 + b // 0.3 + 2 ** -a
            drive:
              linear: clamp(g / 4 + 0.2, -0.5, 0.5)
              angular: clamp(f - d, -2, 2) * sign(c + 9)
            transitions:
              - {when: t > 0.4 + abs(a), to: B}
              - {when: bumper, to: B}
          B:
            drive:
              linear: -0.1
              angular: normal(0.5, 0.2)
            transitions:
              - {when: "t > uniform(0.1, 0.6)", to: A}
        """
    )
    for world in ("lab", "apartment"):
        for seed in (0, 5):
            (a, rows_a), (b, rows_b) = _both(path, world, seed=seed, duration=60)
            assert rows_a == rows_b
            _same_result(a, b)


def test_a_failing_run_fails_the_same_way(write):
    path = write(
        "kind: fsm\nname: z\ninitial: S\nstates:\n"
        "  S: {drive: {linear: 1 / (t - 0.05), angular: sqrt(1.5 - t)}}\n"
    )
    messages = []
    for engine in ("python", "fast"):
        with pytest.raises(SimulationError) as info:
            run(path, duration=1, engine=engine)
        messages.append(str(info.value))
    assert messages[0] == messages[1] and "division by zero" in messages[0]
    nan = write("kind: fsm\nname: n\ninitial: S\nstates:\n  S: {drive: {linear: time * inf}}\n")
    with pytest.raises(SimulationError, match="linear speed command is not a number"):
        run(nan, duration=1, engine="fast")
    # The library's failures and the operators' (trial 73 #5), and a nan linear command's
    # place (#6), line for line alike.
    for expression, said in [
        ("acos(2 + t)", ": acos(2.0166666666666666): the argument must be from -1 to 1"),
        ("log(1, 1 + t * 0)", ": log(1.0, 1.0): the base must be positive and not 1"),
        ("(2 + t) ** 100000", ": (2.0166666666666666) ** 100000.0: the result is too large"),
        ("1 % (t * 0)", ": modulo by zero"),
        ("wrap_angle(inf * (t + 1))", "states.S.drive.linear: "),
    ]:
        path = write(
            "kind: fsm\nname: z\ninitial: S\nstates:\n"
            f"  S: {{drive: {{linear: '{expression}', angular: 0}}}}\n"
        )
        lines = []
        for engine in ("python", "fast"):
            with pytest.raises(SimulationError) as info:
                run(path, duration=1, engine=engine)
            lines.append(str(info.value))
        assert lines[0] == lines[1] and said in lines[0], lines


def test_auto_runs_short_work_on_cpython_and_long_work_compiled():
    assert fastpath.choose("auto", fastpath.AUTO_STEPS - 1) == "python"
    assert fastpath.choose("auto", fastpath.AUTO_STEPS) == "fast"
    assert fastpath.choose("python", 10**9) == "python"
    with pytest.raises(UsageError, match=r"^--engine jit: unknown engine; choose from python"):
        fastpath.choose("jit", 1)


def test_auto_runs_compiled_from_fewer_steps_once_the_loop_is_compiled():
    """A loop in the disk cache costs only its load: auto takes it from AUTO_BUILT_STEPS
    when built ahead of time, from AUTO_CACHED_STEPS in numba's cache, for a run or a
    comparison; a loop not compiled yet waits for AUTO_STEPS."""
    cached = fastpath.AUTO_CACHED_STEPS
    assert cached < fastpath.AUTO_BATCH_STEPS < fastpath.AUTO_STEPS
    for batch in (False, True):
        assert fastpath.choose("auto", cached, batch=batch, compiled=lambda: True) == "fast"
        assert fastpath.choose("auto", cached - 1, batch=batch, compiled=lambda: True) == "python"
        assert fastpath.choose("auto", cached, batch=batch, compiled=lambda: False) == "python"
    built = fastpath.AUTO_BUILT_STEPS
    assert built < cached

    def ext():
        return fastpath.EXTENSION

    def num():
        return fastpath.NUMBA

    for batch in (False, True):  # an extension loads in milliseconds: far sooner
        assert fastpath.choose("auto", built, batch=batch, compiled=ext) == "fast"
        assert fastpath.choose("auto", built - 1, batch=batch, compiled=ext) == "python"
        assert fastpath.choose("auto", built, batch=batch, compiled=num) == "python"
        assert fastpath.choose("auto", cached, batch=batch, compiled=num) == "fast"
    asked = []
    assert fastpath.choose("auto", built - 1, compiled=lambda: asked.append(1)) == "python"
    assert not asked  # too short: the cache is not even looked at


def test_the_cache_check_finds_a_compiled_loop_without_importing_numba(tmp_path, monkeypatch):
    # A behavior of this test's own: no earlier test has loaded its loop in this process.
    text = own_lab_fsm(105)
    mine = tmp_path / "mine.yaml"
    mine.write_text(text)
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "cache"))
    prepared = prepare(str(mine))
    assert not fastpath.compiled_already(prepared)
    run(prepared, duration=1, engine="fast")  # compiles into the empty cache
    assert fastpath.compiled_already(prepared)
    code = (
        "import sys; from roombactl.sim.api import prepare; from roombactl.sim import fastpath;"
        f" found = fastpath.compiled_already(prepare({str(mine)!r}));"
        " print(repr(found), 'numba' in sys.modules)"
    )
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(tmp_path / "cache")}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.stdout.split() == ["'extension'", "False"], out.stderr
    env["ROOMBACTL_NO_AOT"] = "1"  # numba's cache only (none here: the extension was built)
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.stdout.split() == ["''", "False"], out.stderr
    env["ROOMBACTL_CACHE_DIR"] = str(tmp_path / "other")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert out.stdout.split() == ["''", "False"], out.stderr


def test_auto_compiles_a_comparison_sooner_than_a_single_run():
    """A comparison's runs mark coverage and watch faults in process (a single run marks
    coverage on a spare core), so compiling pays from fewer steps over all its runs."""
    batch = fastpath.AUTO_BATCH_STEPS
    assert batch < fastpath.AUTO_STEPS
    assert fastpath.choose("auto", batch, batch=True) == "fast"
    assert fastpath.choose("auto", batch - 1, batch=True) == "python"
    assert fastpath.choose("auto", batch) == "python"  # one run of that length
    assert fastpath.hint(batch, batch=True) is None  # numba is installed here


def test_a_function_without_compiled_form_runs_on_cpython(monkeypatch):
    monkeypatch.setattr(fastpath, "COMPILED_FUNCTIONS", fastpath.COMPILED_FUNCTIONS - {"uniform"})
    prepared = prepare("behaviors/fsm.yaml")
    with pytest.raises(UsageError, match="no compiled form of uniform"):
        run(prepared, duration=1, engine="fast")
    a = run(prepared, duration=30, engine="python")
    b = run(prepared, duration=30 * 1000, engine="auto")  # long: would pick fast
    assert b.steps == 1_800_000 and a.steps == 1800


def test_the_compiled_library_covers_the_expression_library():
    from roombactl.engine.library import FUNCTIONS

    assert set(lib.FUNCTIONS) == fastpath.COMPILED_FUNCTIONS
    assert set(FUNCTIONS) >= fastpath.COMPILED_FUNCTIONS
    assert {n for n, f in FUNCTIONS.items() if f.draw} == set(lib.DRAWS)


def test_without_numba_fast_is_a_usage_error_and_auto_is_cpython(monkeypatch):
    monkeypatch.setattr(fastpath, "_available", False)
    monkeypatch.setattr(fastpath, "AUTO_STEPS", 300_000)
    monkeypatch.setattr(fastpath, "AUTO_BATCH_STEPS", 300_000)  # 10 seeds x 600 s is long
    assert fastpath.choose("auto", 10**9) == "python"
    assert fastpath.hint(10**9) == fastpath.INSTALL_HINT
    assert fastpath.hint(10) is None
    res = CliRunner().invoke(
        main, ["run", "behaviors/fsm.yaml", "--duration", "1", "--engine", "fast"]
    )
    assert res.exit_code == 2 and "pip install 'roombactl[fast]'" in res.output
    res = CliRunner().invoke(
        main,
        [
            "compare",
            "behaviors/fsm.yaml",
            "--seeds",
            "0-9",
            "--duration",
            "600",
            "--cell",
            "0.2",
            "-j",
            "1",
        ],
    )
    assert res.exit_code == 0
    assert res.stderr.count("roombactl[fast]") == 1


# -- the CLI -----------------------------------------------------------------------------
def _cli(*args):
    res = CliRunner().invoke(main, list(args))
    assert res.exit_code == 0, res.output
    return res.stdout


def test_cli_run_trace_and_compare_print_the_same_on_both_engines():
    def without_wall(text):
        data = json.loads(text)
        for key in ("wall_time", "real_time_factor", "steps_per_second"):
            data.pop(key, None)
        return data

    args = [
        "run",
        "behaviors/roomba-bt.yaml",
        "--world",
        "apartment",
        "--duration",
        "120",
        "--seed",
        "4",
        "--json",
        "--coverage-at",
        "30,60",
    ]
    assert without_wall(_cli(*args, "--engine", "python")) == without_wall(
        _cli(*args, "--engine", "fast")
    )
    args = ["trace", "behaviors/fsm.yaml", "--duration", "30", "--seed", "1", "--format", "jsonl"]
    assert _cli(*args, "--engine", "python") == _cli(*args, "--engine", "fast")
    args = ["trace", "behaviors/bt.yaml", "--duration", "30"]
    assert _cli(*args, "--engine", "python") == _cli(*args, "--engine", "fast")
    args = [
        "compare",
        "behaviors/fsm.yaml",
        "behaviors/bt.yaml",
        "--seeds",
        "0-5",
        "--duration",
        "60",
        "--json",
        "-j",
        "2",
    ]
    assert _cli(*args, "--engine", "python") == _cli(*args, "--engine", "fast")


def test_live_needs_the_python_engine():
    import click
    from roombactl import cli

    with pytest.raises(click.UsageError, match="--engine python"):
        cli._engine("fast", 10, live=True)
    assert cli._engine("auto", 10**9, live=True) == "python"


# -- the pieces --------------------------------------------------------------------------
def test_draws_are_cpythons():
    for seed in (0, 1, 12345, 2**40 + 3):
        rng = random.Random(seed)
        mt, gs = lib.rng_state(random.Random(seed))
        for i in range(2000):  # past one twist of the 624-word state
            if i % 3 == 0:
                assert lib.fn_normal(mt, gs, 0.5, 2.0) == rng.gauss(0.5, 2.0)
            else:
                assert lib.fn_uniform(mt, gs, -3.0, 7.5) == rng.uniform(-3.0, 7.5)


def test_hypot_is_cpythons():
    rng = np.random.default_rng(0)
    values = np.concatenate(
        [
            rng.normal(0, 1, 20000),
            rng.normal(0, 1e-3, 20000),
            10.0 ** rng.uniform(-310, 308, 20000),
            [0.0, -0.0, 5e-324, 1e308, -1e308, math.inf, -math.inf, 3.0, 4.0],
        ]
    )
    pairs = zip(values, np.roll(values, 7), strict=True)
    assert all(lib.fn_hypot(a, b) == math.hypot(a, b) for a, b in pairs)
    assert math.isnan(lib.fn_hypot(math.nan, 1.0))


@pytest.mark.parametrize("world_name", WORLDS)
def test_geometry_on_arrays_is_the_tuples_geometry(world_name):
    from roombactl.sim.world import load_world

    world = load_world(world_name)
    b = world.array_bindings(0.17, 0.5 / 60, frozenset({"wall_distance"}))
    prims = world.primitives()
    xmin, ymin, xmax, ymax = world.bounds
    rng = random.Random(1)
    for _ in range(3000):
        x, y = rng.uniform(xmin, xmax), rng.uniform(ymin, ymax)
        theta = rng.uniform(-7, 7)
        px, py = x + rng.uniform(-0.2, 0.2), y + rng.uniform(-0.2, 0.2)
        want = geo.resolve(
            x, y, theta, px, py, 0.17, prims, range(len(prims)), 0, len(prims), 0.085
        )
        got = lib.W_resolve(x, y, theta, px, py, 0.17, b["W_P"], b["W_ALL"], 0, b["W_NP"], 0.085)
        assert got == want
        ray = world.sense(x, y, theta)
        assert lib.W_wall(x, y, theta, 0.17, b["W_P"], b["W_ALL"], 0, b["W_NP"], 0.3) == ray


@pytest.mark.parametrize("trial", range(12))
def test_in_loop_marking_is_exact_cell_by_cell(trial):
    from roombactl.sim.fastpath.engine import _floor

    rng = np.random.default_rng(trial)
    cell = float(rng.choice([0.01, 0.013, 0.02, 0.05]))
    radius = float(rng.uniform(0.02, 0.4)) if trial % 6 else 3 * cell  # 6k: centres on the rim

    class Room:
        width, height = (float(v) for v in rng.uniform(0.6, 3.0, 2))

        def floor_mask(self, xs, ys):
            return ~((xs - 0.3) ** 2 + (ys - 0.3) ** 2 <= 0.1**2)

    room = Room()
    n = 3000
    xs = room.width / 2 + np.cumsum(rng.normal(0, 0.006, n))
    ys = room.height / 2 + np.cumsum(rng.normal(0, 0.006, n))
    if trial % 3 == 0:  # on cell centres: the disc's boundary cases
        xs = (np.floor(xs / cell) + 0.5) * cell
    if trial % 4 == 1:  # standing still now and then
        xs[100:200], ys[100:200] = xs[100], ys[100]
    floor = _floor(room, radius, cell)
    done = floor.done.copy()
    lo, hi, written = lib.unions(done.shape[0])
    par, scratch = floor.par, lib.scratch(radius, cell)
    rows = floor.rows
    grid = CoverageGrid.for_world(room, radius, cell)
    # Flushed at uneven boundaries: the count is exact at each of them.
    bounds = sorted({int(b) for b in rng.integers(1, n, 9)} | {n})
    new, start, state = 0, 0, lib.START
    for end in bounds:
        for k in range(start, end):
            got, state = lib.cov_add(done, lo, hi, scratch, rows, xs[k], ys[k], par, state)
            new += got
        got, state = lib.cov_flush(done, lo, hi, written, par, state)
        new += got
        grid.mark(xs[start:end], ys[start:end])
        assert new == grid.count
        start = end
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, grid.cleaned)


def _mark_in_loop(room, radius, cell, xs, ys, flush_every):
    """What the compiled loop's marking gives for these poses: (cells counted, done grid)."""
    from roombactl.sim.fastpath.engine import _floor

    floor = _floor(room, radius, cell)
    done = floor.done.copy()
    lo, hi, written = lib.unions(done.shape[0])
    scratch = lib.scratch(radius, cell)
    new, state = 0, lib.START
    for k in range(len(xs)):
        got, state = lib.cov_add(done, lo, hi, scratch, floor.rows, xs[k], ys[k], floor.par, state)
        new += got
        if (k + 1) % flush_every == 0:
            got, state = lib.cov_flush(done, lo, hi, written, floor.par, state)
            new += got
    got, state = lib.cov_flush(done, lo, hi, written, floor.par, state)
    return new + got, done


@settings(max_examples=60, deadline=None)
@given(
    cell=st.sampled_from([0.005, 0.01, 0.013, 0.02]),
    radius_cells=st.floats(1.0, 40.0),
    speed_cells=st.floats(0.0, 2.5),  # per step: the band's one- and two-cell growth, and past
    turn=st.floats(-0.6, 0.6),
    flush_every=st.integers(1, 90),
    seed=st.integers(0, 2**16),
)
def test_band_rows_grow_exactly_whatever_the_speed_and_heading(
    cell, radius_cells, speed_cells, turn, flush_every, seed
):
    """Rows inside both discs grow by the cell test on their next one or two cells, the
    rest by the square root: in every case the cells are the exact definition's."""
    rng = np.random.default_rng(seed)

    class Room:
        width, height = 1.7, 1.3

    radius = radius_cells * cell
    n = 400
    heading = np.cumsum(turn * rng.standard_normal(n)) + rng.uniform(-math.pi, math.pi)
    step = speed_cells * cell * rng.uniform(0.5, 1.0, n)
    step[rng.random(n) < 0.05] = 0.0  # turning on the spot now and then
    x0, y0 = rng.uniform(0.6, 1.1), rng.uniform(0.4, 0.9)  # off the lattice of centres
    xs = np.clip(x0 + np.cumsum(step * np.cos(heading)), 0.0, Room.width)
    ys = np.clip(y0 + np.cumsum(step * np.sin(heading)), 0.0, Room.height)
    count, done = _mark_in_loop(Room(), radius, cell, xs, ys, flush_every)
    grid = CoverageGrid.for_world(Room(), radius, cell)
    # The definition itself, cell by cell: a plain reference, independent of both engines.
    cx = (np.arange(grid.nx) + 0.5) * cell
    cy = (np.arange(grid.ny) + 0.5) * cell
    want = np.zeros((grid.ny, grid.nx), dtype=bool)
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
        want |= ((cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2) <= radius * radius
    assert np.array_equal(lib.done_cells(done, grid.nx), want)
    assert count == int(want.sum())
    grid.mark(xs, ys)  # and the CPython engine's marking agrees
    assert count == grid.count


@pytest.mark.parametrize("k", [1, 3, 5, 17])
def test_cell_centres_at_exactly_the_radius_are_marked_alike(k):
    """Poses on cell centres, a radius of k cells: centres at exactly the radius. The
    compiled marking, the CPython marking and the definition agree."""

    class Room:
        width, height = 1.0, 1.0

    cell = 0.01
    rng = np.random.default_rng(k)
    xs = (rng.integers(20, 80, 60) + 0.5) * cell
    ys = (rng.integers(20, 80, 60) + 0.5) * cell
    count, done = _mark_in_loop(Room(), k * cell, cell, xs, ys, 7)
    grid = CoverageGrid.for_world(Room(), k * cell, cell)
    grid.mark(xs, ys)
    assert np.array_equal(lib.done_cells(done, grid.nx), grid.cleaned)
    assert count == grid.count


def _fresh_grid(room, radius: float, cell: float):
    """A run's coverage state as the engine sets it up: (the floor, its done words, the
    empty unions UL and UH and their record, the row flags)."""
    from roombactl.sim.fastpath.engine import _floor

    floor = _floor(room, radius, cell)
    done = floor.done.copy()
    lo, hi, written = lib.unions(done.shape[0])
    return floor, done, lo, hi, written, lib.scratch(radius, cell)


def test_a_row_whose_union_would_have_a_gap_is_written_out_at_once():
    """Two poses far apart between two flushes: each row's union cannot be one interval,
    so the first pose's cells are written out when the second comes, and none is lost."""

    class Room:
        width, height = 2.0, 1.0

    cell, radius = 0.01, 0.1
    floor, done, lo, hi, past, scratch = _fresh_grid(Room(), radius, cell)
    par, rows = floor.par, floor.rows
    first, state = lib.cov_add(done, lo, hi, scratch, rows, 0.5, 0.5, par, lib.START)
    written, state = lib.cov_add(done, lo, hi, scratch, rows, 1.5, 0.5, par, state)
    assert first == 0 and written > 0  # the first disc, written out by the gap
    flushed, state = lib.cov_flush(done, lo, hi, past, par, state)
    total = written + flushed
    grid = CoverageGrid.for_world(Room(), radius, cell)
    grid.mark([0.5, 1.5], [0.5, 0.5])
    assert total == grid.count == 2 * written


THRESHOLDS = [
    None,
    # tight enough that every check fires, and windows open and close many times
    "stuck_press=0.2 stuck_window=0.5 stuck_distance=0.2 chatter_rate=0.5 chatter_window=2"
    " chatter_sustain=0.5 restart_loop=0.25",
    "stuck_press=0 stuck_window=0 stuck_distance=1 min_command=0.2 chatter_rate=1"
    " chatter_window=0.25 chatter_sustain=0 restart_loop=0",
]


FLAKY_ROOT = """\
kind: bt
name: flaky
leaves:
  Once: {drive: {linear: 0.2, angular: 1}, success: 'uniform(0, 1) < 0.995 - 0.002 * t'}
tree: Once
"""


@pytest.mark.parametrize("thresholds", THRESHOLDS)
@pytest.mark.parametrize("path", [*BEHAVIORS, "flaky-root"])
def test_compiled_diagnostics_find_what_the_block_hook_finds(path, thresholds, write):
    """sim.fastpath.faults.scan against RunDiagnostics fed block by block, on windows
    that open, close and stay open at the end (every check, with tight thresholds; the
    flaky root's restart loops come and go)."""
    flaky = path == "flaky-root"
    if flaky:
        path = write(FLAKY_ROOT)
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.diagnostics import RunDiagnostics, Thresholds
    from roombactl.sim.fastpath.engine import Loop
    from roombactl.sim.fastpath.faults import detector_after

    th = Thresholds.parse(thresholds.split()) if thresholds else None
    prepared = prepare(path, world="furnished-lab")
    compiled = compile_behavior(prepared.behavior, events=True)
    loop = Loop(compiled, prepared.world, prepared.behavior.robot)
    checks = set()
    for seed in (0, 3):
        out, _, wall = loop.run(steps=prepared.steps(300), seed=seed)
        result = loop.result(out, seed, wall)

        def fresh():
            return RunDiagnostics(
                kind=compiled.kind, names=compiled.names, dt=loop.dt, thresholds=th
            )

        want = fresh()
        loop.replay(out, None, want, False)
        _, _, bk_f, bk_i, nblocks = loop._last
        got = detector_after(fresh(), loop.functions.scan, bk_f, bk_i, nblocks)
        found = got.finish(result)
        assert found == want.finish(result)
        checks |= {d["check"] for d in found}
    if thresholds:
        assert checks >= ({"restart-loop"} if flaky else {"stuck", "chattering"})


def test_a_comparison_loads_its_compiled_loops_before_its_workers_fork():
    from roombactl.engine.compile import compile_behavior
    from roombactl.sim.compare import Settings, warm_up
    from roombactl.sim.executors import make_executor
    from roombactl.sim.fastpath import engine as fast

    prepared = prepare("behaviors/fsm.yaml")
    settings = Settings(duration=5, cell=0.05, engine="fast")
    assert make_executor("local", jobs=2).inherits  # forked workers see what is loaded here
    warm_up([prepared], settings)
    loop = fast.chunk_loop(prepared, compile_behavior(prepared.behavior, events=True), 0.05)
    assert loop.warm  # machine code in this process already, run once
    # and the chunk runs on that very loop, with the results of a fresh one
    got = fast.run_chunk(prepared, [4], duration=5, cell=0.05, diagnostics=True)
    assert fast.chunk_loop(prepared, compile_behavior(prepared.behavior), 0.05) is loop
    want = run(prepared, seed=4, duration=5, coverage=0.05, diagnostics=True)
    _same_result(want, got[0])


@settings(max_examples=300, deadline=None)
@given(
    st.integers(1, 5_000_000).flatmap(
        lambda n: st.tuples(st.just(n), st.lists(st.integers(0, n), max_size=50))
    )
)
def test_the_per_second_curve_rounds_as_python_does(case):
    """The vectorized curve is ``round(100.0 * count / floor_cells, 4)`` for every count,
    to the bit, as CPython's coverage has it."""
    from roombactl.sim.fastpath.engine import _curve

    floor_cells, counts = case
    want = [round(100.0 * c / floor_cells, 4) for c in counts]
    assert _curve(np.array(counts, dtype=np.int64), floor_cells) == want


def test_the_per_second_curve_is_exact_for_every_count_of_the_shipped_floors():
    from roombactl.sim.fastpath.engine import _curve, _floor

    floors = {_floor(prepare("behaviors/fsm.yaml", world=w).world, 0.17, 0.01).floor_cells
              for w in WORLDS}  # fmt: skip
    for n in sorted(floors | {2_000_000, 160_000, 3}):  # and floors with exact halves
        counts = np.arange(n + 1, dtype=np.int64)
        got = _curve(counts, n)
        want = [round(100.0 * c / n, 4) for c in range(n + 1)]
        assert got == want, n
    assert _curve(np.array([0, 5]), 0) == [0.0, 0.0]


def _mark_in_batches(room, radius, cell, xs, ys, flush_every, *, done_before=None):
    """What the compiled loop's marking gives when it marks its poses a second at a time
    (segments.cov_batch, the loop's buffer of poses) and flushes: (cells counted, done
    grid). ``done_before``: cells (bool, ny x nx) done at the
    start."""
    from roombactl.sim.fastpath import segments
    from roombactl.sim.fastpath.engine import _floor

    floor = _floor(room, radius, cell)
    done = floor.done.copy()
    if done_before is not None:  # those cells as the grid keeps what is not floor: done
        nx = done_before.shape[1]
        done = lib.done_words(~lib.done_cells(done, nx) & ~done_before)
    lo, hi, written = lib.unions(done.shape[0])
    scratch = lib.scratch(radius, cell)
    px, py = lib.poses()
    hs, hr = lib.segment_scratch(done.shape[0])
    new, state, n = 0, lib.START, 0
    for k in range(len(xs)):
        px[n], py[n] = xs[k], ys[k]  # as the loop: every pose (cov_batch drops repeats)
        n += 1
        last = k + 1 == len(xs)
        if n == len(px) or (k + 1) % flush_every == 0 or last:
            got, state = segments.cov_batch(
                done, lo, hi, scratch, floor.rows, floor.par, px, py, n, state, hs, hr
            )
            new += got
            n = 0
        if (k + 1) % flush_every == 0 or last:
            got, state = lib.cov_flush(done, lo, hi, written, floor.par, state)
            new += got
    return new, done


def _drive(rng, n, cell, speed_cells, width, height, spiral):
    """Poses the way the simulator steps them: straight runs, turns, arcs and spirals, and
    standing still, with the heading and speed held for a while (so that runs of poses
    form lines and arcs), then clipped into the room (sliding along its walls)."""
    xs, ys = np.empty(n), np.empty(n)
    x, y = rng.uniform(0.2, 0.8) * width, rng.uniform(0.2, 0.8) * height
    theta = rng.choice([0.0, math.pi / 2, rng.uniform(-math.pi, math.pi)])
    k = 0
    while k < n:
        hold = int(rng.integers(5, 90))
        v = speed_cells * cell * rng.choice([1.0, rng.uniform(0.1, 1.0), 0.0, -0.2])
        kind = rng.integers(0, 3)
        turn = 0.0 if kind == 0 else rng.uniform(-0.1, 0.1)
        rho0 = rng.uniform(0.5, 40.0) * cell
        for i in range(hold):
            if k == n:
                break
            xs[k], ys[k] = x, y
            w = turn if not (spiral and kind == 2) else v / (rho0 + 0.05 * cell * i)
            x = min(max(x + v * math.cos(theta), 0.0), width)
            y = min(max(y + v * math.sin(theta), 0.0), height)
            theta += w
            k += 1
    return xs, ys


@settings(max_examples=80, deadline=None)
@given(
    cell=st.sampled_from([0.005, 0.01, 0.013, 0.02]),
    radius_cells=st.floats(1.0, 40.0),
    speed_cells=st.floats(0.05, 2.5),
    spiral=st.booleans(),
    flush_every=st.sampled_from([1, 7, 60, 61, 200]),
    half_done=st.booleans(),
    seed=st.integers(0, 2**16),
)
def test_segments_mark_exactly_the_definitions_cells(
    cell, radius_cells, speed_cells, spiral, flush_every, half_done, seed
):
    """Poses marked a batch at a time, as lines and arcs (segments.py) and the rest one by
    one: the cells are the definition's, cell by cell, whatever the path, speed, radius,
    flush period and the floor already done; and the count is the new cells'."""
    rng = np.random.default_rng(seed)

    class Room:
        width, height = 1.9, 1.3

    radius = radius_cells * cell
    xs, ys = _drive(rng, 500, cell, speed_cells, Room.width, Room.height, spiral)
    grid = CoverageGrid.for_world(Room(), radius, cell)
    cx = (np.arange(grid.nx) + 0.5) * cell
    cy = (np.arange(grid.ny) + 0.5) * cell
    before = np.zeros((grid.ny, grid.nx), dtype=bool)
    if half_done:  # the floor along part of the path done already, in discs
        for k in rng.choice(len(xs), 40):
            before |= ((cx[None, :] - xs[k]) ** 2 + (cy[:, None] - ys[k]) ** 2) <= (
                radius * rng.uniform(0.5, 1.5)
            ) ** 2
    before &= grid.floor
    count, done = _mark_in_batches(Room(), radius, cell, xs, ys, flush_every, done_before=before)
    want = before.copy()
    for x, y in zip(xs.tolist(), ys.tolist(), strict=True):  # the definition, plainly
        want |= ((cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2) <= radius * radius
    got = lib.done_cells(done, grid.nx)
    assert np.array_equal(got & grid.floor, want & grid.floor)
    assert count == int((want & grid.floor).sum() - before.sum())


def test_lines_and_arcs_are_marked_as_segments():
    """A straight run and an arc go through the segment marking (not a pose at a time),
    and a segment over floor that is all done writes nothing."""
    from roombactl.sim.fastpath import segments
    from roombactl.sim.fastpath.engine import _floor

    class Room:
        width, height = 2.0, 2.0

    cell, radius = 0.01, 0.17
    floor = _floor(Room(), radius, cell)
    hs, hr = lib.segment_scratch(floor.done.shape[0])
    steps = np.arange(60)
    line = (0.5 + 0.008 * steps * math.cos(0.3), 0.5 + 0.008 * steps * math.sin(0.3))
    along_a_row = (0.5 + 0.008 * steps, np.full(60, 0.7))
    along_a_column = (np.full(60, 0.7), 1.5 - 0.008 * steps)
    angle = 0.4 + 0.01 * steps
    arc = (1.0 + 0.6 * np.cos(angle), 1.0 + 0.6 * np.sin(angle))
    for (xs, ys), mark in (
        (line, segments._line),
        (along_a_row, segments._line),
        (along_a_column, segments._line),
        (arc, segments._arc),
    ):
        done = floor.done.copy()
        new = mark(done, xs, ys, 0, 60, floor.par, hs, hr)
        grid = CoverageGrid.for_world(Room(), radius, cell)
        grid.mark(xs, ys)
        assert new == grid.count > 0
        assert np.array_equal(lib.done_cells(done, grid.nx), grid.cleaned | ~grid.floor)
        again = done.copy()
        assert mark(done, xs, ys, 0, 60, floor.par, hs, hr) == 0
        assert np.array_equal(done, again)


@settings(max_examples=300, deadline=None)
@given(
    poses=st.lists(
        st.tuples(st.sampled_from([0.0, -0.0, 1.0, 2.5]), st.sampled_from([0.0, 1.0, 7.0])),
        max_size=40,
    )
)
def test_repeats_of_a_pose_are_dropped_as_a_plain_loop_drops_them(poses):
    """segments._distinct keeps, in order and in place, each pose that differs from the
    one before it (turning on the spot repeats a pose; a pose seen earlier, not just
    before, is kept), and says how many it kept."""
    from roombactl.sim.fastpath import segments

    want: list[tuple[float, float]] = []
    for pose in poses:
        if not want or pose != want[-1]:  # (as floats compare: -0.0 == 0.0, the first kept)
            want.append(pose)
    xs = np.array([x for x, _ in poses] + [9.0], dtype=np.float64)
    ys = np.array([y for _, y in poses] + [9.0], dtype=np.float64)
    n = segments._distinct(xs, ys, len(poses))
    assert n == len(want)
    kept = np.array(want, dtype=np.float64).reshape(-1, 2)
    assert xs[:n].tobytes() == kept[:, 0].tobytes()  # bit for bit: the sign of a zero too
    assert ys[:n].tobytes() == kept[:, 1].tobytes()
    assert (xs[len(poses)], ys[len(poses)]) == (9.0, 9.0)  # nothing past the poses


def test_a_flush_with_no_rows_pending_writes_nothing_and_keeps_the_state():
    """The loop skips cov_flush at a sample point when no rows are pending (r0 > r1: no
    pose went through cov_add since the last flush): that call would count nothing, write
    nothing to the grid, the unions or their record, and keep the state but for r0, r1,
    which stay empty either way. Shown on a grid after poses were marked and flushed."""

    class Room:
        width, height = 1.5, 1.2

    floor, done, lo, hi, written, scratch = _fresh_grid(Room(), 0.17, 0.01)
    state = lib.START
    for k in range(30):  # a pose at a time, then flushed: the unions shrink, not empty
        _, state = lib.cov_add(
            done, lo, hi, scratch, floor.rows, 0.4 + 0.004 * k, 0.6, floor.par, state
        )
    _, state = lib.cov_flush(done, lo, hi, written, floor.par, state)
    assert state[2] > state[3] and np.isfinite(lo).any()
    before = [a.copy() for a in (done, lo, hi, written)]
    for r0, r1 in ((1, 0), (500, 479)):  # (a pose off the grid leaves j0 > j1)
        pending = (*state[:2], r0, r1, *state[4:])
        new, after = lib.cov_flush(done, lo, hi, written, floor.par, pending)
        assert new == 0
        assert after[:2] == state[:2] and after[4:] == state[4:] and after[2] > after[3]
        for a, b in zip((done, lo, hi, written), before, strict=True):
            assert np.array_equal(a, b)


@settings(max_examples=300, deadline=None)
@given(
    nx=st.integers(1, 200),
    ny=st.integers(1, 4),
    fills=st.lists(
        st.tuples(st.integers(0, 3), st.integers(-70, 270), st.integers(-70, 270)), max_size=12
    ),
    seed=st.integers(0, 2**16),
)
def test_the_bit_grid_fills_and_tests_cells_as_a_plain_array_does(nx, ny, fills, seed):
    """A bit per cell, 64 a word (layout.done_words): filling cells lo..hi of a row counts
    the ones that were not done, and "all done?" answers as a boolean array says, across
    word boundaries, past either end of the grid and for empty spans; the cells past the
    room's last column are done, and the words read back as the cells."""
    rng = np.random.default_rng(seed)
    floor = rng.random((ny, nx)) < 0.8
    done = lib.done_words(floor)
    assert done.dtype == np.int64 and done.shape == (ny, -(-nx // 64))
    plain = np.ones((ny, done.shape[1] * 64), dtype=bool)  # cells past nx: done
    plain[:, :nx] = ~floor
    assert np.array_equal(lib.done_cells(done, nx), plain[:, :nx])
    for j, lo, hi in fills:
        j %= ny
        a, b = max(lo, 0), min(hi, plain.shape[1] - 1)
        span = plain[j, a : b + 1] if a <= b else plain[j, :0]
        assert lib.all_done(done, j, lo, hi) == bool(span.all())
        assert lib._fill(done, j, lo, hi) == int((~span).sum())
        span[:] = True
        assert lib.all_done(done, j, lo, hi)
        assert np.array_equal(lib.done_cells(done, plain.shape[1]), plain)


@settings(max_examples=400, deadline=None)
@given(
    radius_cells=st.sampled_from([0.5, 1.0, 2.5, 5.0, 13.0, 17.0, 24.7]),
    block=st.tuples(st.integers(0, 30), st.integers(0, 18)),
    at=st.tuples(*[st.sampled_from([0.0, 0.5, 1.0 - 1e-12]) | st.floats(0.0, 1.0)] * 2),
)
def test_a_pose_at_the_edge_of_its_square_still_marks_the_farthest_cell_it_covers(
    radius_cells, block, at
):
    """The per-pose marking keeps a verdict per BLOCK x BLOCK square ("every cell within
    reach of any pose in it is done"): with the whole floor done but the one cell the pose
    covers farthest from it, a pose at a corner or an edge of its square, after a pose at
    the square's centre, still marks that cell."""
    from roombactl.sim.fastpath.engine import _floor

    class Room:
        width, height = 1.29, 0.8

    cell = 0.01
    radius = radius_cells * cell
    floor = _floor(Room(), radius, cell)
    ny, nx = floor.done.shape[0], 129
    span = lib.BLOCK * cell
    x, y = (block[0] + at[0]) * span, (block[1] + at[1]) * span
    cx = (np.arange(nx) + 0.5) * cell
    cy = (np.arange(ny) + 0.5) * cell
    d2 = (cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2
    covered = d2 <= radius * radius
    assume(covered.any())
    j, i = np.unravel_index(np.argmax(np.where(covered, d2, -1.0)), d2.shape)
    before = np.ones((ny, nx), dtype=bool)
    before[j, i] = False
    done = lib.done_words(~before)
    lo, hi, written = lib.unions(ny)
    scratch = lib.scratch(radius, cell)
    state, new = lib.START, 0
    centre = ((block[0] + 0.5) * span, (block[1] + 0.5) * span)
    if (cx[i] - centre[0]) ** 2 + (cy[j] - centre[1]) ** 2 > radius * radius:
        got, state = lib.cov_add(done, lo, hi, scratch, floor.rows, *centre, floor.par, state)
        new += got  # (its verdict, for the square, is worked out here)
    got, state = lib.cov_add(done, lo, hi, scratch, floor.rows, x, y, floor.par, state)
    new += got
    got, state = lib.cov_flush(done, lo, hi, written, floor.par, state)
    assert new + got == 1
    assert lib.done_cells(done, nx).all()


def test_a_buffer_whose_reach_is_done_is_skipped_whole():
    """A buffer of poses whose every cell within reach is done adds nothing and leaves the
    per-pose state as it was (no pose was added: the last one added stays the last); one
    that reaches floor still to do marks exactly the definition's cells."""
    from roombactl.sim.fastpath import segments
    from roombactl.sim.fastpath.engine import _floor

    class Room:
        width, height = 2.0, 2.0

    cell, radius = 0.01, 0.17
    grid = CoverageGrid.for_world(Room(), radius, cell)
    cx = (np.arange(grid.nx) + 0.5) * cell
    cy = (np.arange(grid.ny) + 0.5) * cell
    before = grid.floor.copy()
    before[(cy[:, None] < 0.4) & (cx[None, :] < 0.4)] = False  # a corner still to do
    k = np.arange(40)
    # a line, then turning on the spot, then a run too short for a segment: all in the
    # middle, over done floor (the short run would go a pose at a time, and move the
    # per-pose marking's state)
    xs = np.concatenate([1.0 + 0.006 * k[:30], np.full(6, 1.18), [1.18, 1.181, 1.183]])
    ys = np.concatenate([1.0 + 0.004 * k[:30], np.full(6, 1.12), [1.12, 1.121, 1.12]])
    floor = _floor(Room(), radius, cell)
    _, done = _mark_in_batches(Room(), radius, cell, xs[:0], ys[:0], 60, done_before=before)
    px, py = lib.poses()
    n = 0
    for x, y in zip(xs, ys, strict=True):
        px[n], py[n] = x, y
        n += 1
    hs, hr = lib.segment_scratch(done.shape[0])
    lo, hi, _ = lib.unions(done.shape[0])
    state = (1.2, 1.1, 1, 0, 7, False, 3)
    snapshot = done.copy()
    scratch = lib.scratch(radius, cell)
    new, after = segments.cov_batch(
        done, lo, hi, scratch, floor.rows, floor.par, px, py, n, state, hs, hr
    )
    assert new == 0 and after == state  # (the square key would have moved: 7 is none)
    assert np.array_equal(done, snapshot)
    # past the corner, near enough for the discs' edges to reach into it: its cells get
    # marked, exactly
    path = (np.linspace(1.0, 0.3, 300), np.full(300, 0.555))
    count, done = _mark_in_batches(Room(), radius, cell, *path, 60, done_before=before)
    want = before.copy()
    for x, y in zip(*path, strict=True):
        want |= ((cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2) <= radius * radius
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want & grid.floor)
    assert count == int((want & grid.floor).sum() - before.sum()) > 0


@pytest.mark.parametrize("dt", [1 / 60, 0.4, 0.05, 0.3, 1.0, 2.5, 7.3, 10.0, 0.001])
@pytest.mark.parametrize("checkpoints", [(), (60.0, 300.0, 600.0), (0.0, 0.1, 7.25, 1e9)])
def test_the_sample_points_are_the_trackers(dt, checkpoints):
    """The loop's sample points (every whole second and checkpoint) and where each second
    lands among them, worked out over arrays, are the plain loop's: CPython's ``round``
    (halves to even) of s / dt, at least 1, while within the run."""
    from roombactl.sim.fastpath.engine import Loop

    loop = Loop.__new__(Loop)
    loop.dt = dt
    for steps in (1, 2, 59, 600, 36_001):
        seconds, bounds, where = loop._bounds(steps, checkpoints)
        want, s = [], 0
        while max(1, round(s / dt)) <= steps:
            want.append(max(1, round(s / dt)))
            s += 1
        marks = sorted({max(1, round(c / dt)) for c in checkpoints} | set(want))
        marks = [m for m in marks if m <= steps]
        assert seconds.tolist() == want
        assert bounds.tolist() == [*marks, -1]
        position = {m: i for i, m in enumerate(marks)}  # (marks.index per second: minutes)
        assert where.tolist() == [position[b] for b in want]


@settings(max_examples=500, deadline=None)
@given(
    st.lists(st.tuples(st.integers(0, 127), st.integers(0, 39)), max_size=4),
    st.floats(-8.0, 135.0),
    st.floats(0.0, 60.0),
    st.floats(-8.0, 45.0),
    st.floats(0.0, 20.0),
    st.floats(0.3, 25.0),
    st.floats(-10.0, 50.0),
    st.data(),
)
def test_the_box_test_reads_a_box_with_rounded_corners_as_a_plain_scan_does(
    undone, u0, du, v0, dv, rad, vf, data
):
    """segments._box_done says whether every cell within ``rad`` of a box is done: as a
    plain scan of every cell of the grid says (cell centres at whole coordinates, rows from
    0, a grid of 40 rows of 128 cells, all done but a few, one of them mostly drawn from
    the cells within 1.5 of the rounded box's edge, inside or out). A test of the square
    box fails this, and so does a rounded width half a cell too narrow or too wide."""
    from roombactl.sim.fastpath import segments

    u1, v1 = u0 + du, v0 + dv
    ii = np.arange(128)[None, :]
    jj = np.arange(40)[:, None]
    gu = np.maximum(np.maximum(u0 - ii, ii - u1), 0.0)
    gv = np.maximum(np.maximum(v0 - jj, jj - v1), 0.0)
    d2 = gu * gu + gv * gv
    assume(not np.any(np.abs(d2 - rad * rad) < 1e-6))  # (no cell within rounding of the edge)
    cells = np.ones((40, 128), dtype=bool)
    for i, j in undone:
        cells[j, i] = False
    near = np.argwhere(np.abs(np.sqrt(d2) - rad) < 1.5)
    if len(near) and data.draw(st.integers(0, 3)):
        j, i = near[data.draw(st.integers(0, len(near) - 1))]
        cells[j, i] = False
    want = bool(cells[d2 <= rad * rad].all())
    got = segments._box_done(lib.done_words(~cells), u0, u1, v0, v1, rad, vf)
    assert got == want


def test_a_box_is_done_when_only_its_square_corners_are_not():
    """The undone cells in a box's square corners, out of reach of any disc the box holds,
    leave it done; one cell nearer in does not."""
    from roombactl.sim.fastpath import segments

    cells = np.ones((40, 128), dtype=bool)
    cells[2, 42] = cells[38, 78] = False  # the corners of (50..70) x (10..30), radius 8
    words = lib.done_words(~cells)
    assert segments._box_done(words, 50.0, 70.0, 10.0, 30.0, 8.0, 20.0)
    cells[5, 46] = False  # 4 columns and 5 rows out: within 8 of the box
    words = lib.done_words(~cells)
    assert not segments._box_done(words, 50.0, 70.0, 10.0, 30.0, 8.0, 20.0)


def test_turning_on_the_spot_across_flushes_marks_the_definitions_cells():
    """The robot drives, stops and turns on the spot for more than a second, then drives
    on: a buffer of nothing but the pose where the last marking ended adds nothing, one
    that starts there marks its other poses (short runs a pose at a time, long ones as
    segments), and the cells are the definition's."""

    class Room:
        width, height = 1.5, 1.5

    cell, radius = 0.01, 0.17
    t = np.arange(60)
    drive = 0.3 + 0.006 * t  # along a row for a flush's worth of poses, then it stops
    legs = [
        (drive, np.full(60, 0.4)),
        (np.full(130, drive[-1]), np.full(130, 0.4)),  # turning on the spot: two flushes
        (np.array([0.66, 0.666]), np.array([0.403, 0.406])),  # a run too short for a segment
        (0.666 + 0.004 * t[:50], 0.406 + 0.005 * t[:50]),  # and on, diagonally
    ]
    xs = np.concatenate([leg[0] for leg in legs])
    ys = np.concatenate([leg[1] for leg in legs])
    count, done = _mark_in_batches(Room(), radius, cell, xs, ys, 60)
    want, grid = _definition(Room(), radius, cell, xs, ys)
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want)
    assert count == int(want.sum()) > 0


@pytest.mark.parametrize("flush_every", [1, 7, 60, 128, 200])
def test_turning_on_the_spot_from_the_start_then_driving_off_marks_the_definitions_cells(
    flush_every,
):
    """Turning on the spot from the run's first step (no pose marked before), for more
    than a flush, then driving off: the first pose is marked, and the cells are the
    definition's, whatever the flushes."""

    class Room:
        width, height = 1.5, 1.5

    t = np.arange(80)
    xs = np.concatenate([np.full(130, 0.7), 0.7 + 0.006 * (t + 1)])
    ys = np.full(210, 0.5)
    count, done = _mark_in_batches(Room(), 0.17, 0.01, xs, ys, flush_every)
    want, grid = _definition(Room(), 0.17, 0.01, xs, ys)
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want)
    assert count == int(want.sum()) > 0


def test_a_runs_scratch_holds_no_last_pose_marked():
    """A fresh scratch's last pose marked is NaN, which equals no pose (a zero would be a
    robot standing at the origin, and its disc would be skipped)."""
    from roombactl.sim.fastpath import segments

    hs, _ = lib.segment_scratch(50)
    assert np.isnan(hs[segments.LAST, :2]).all()


def _definition(room, radius, cell, xs, ys):
    """The covered floor cells, cell by cell, plainly."""
    grid = CoverageGrid.for_world(room, radius, cell)
    cx = (np.arange(grid.nx) + 0.5) * cell
    cy = (np.arange(grid.ny) + 0.5) * cell
    want = np.zeros((grid.ny, grid.nx), dtype=bool)
    for x, y in zip(np.asarray(xs).tolist(), np.asarray(ys).tolist(), strict=True):
        want |= ((cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2) <= radius * radius
    return want & grid.floor, grid


@pytest.mark.parametrize(
    ("n", "width", "height", "radius", "y0", "bulge"),
    [
        (51, 1.5, 1.0, 0.17, 0.57501, 1.0),  # a row 0.001 cells inside: was left out
        (101, 3.0, 1.2, 0.20257164217262, 0.24245056783202554, -1.0),  # was marked whole
    ],
)
def test_a_run_along_a_row_that_bulges_by_ulps_is_not_taken_for_a_huge_circle(
    n, width, height, radius, y0, bulge
):
    """Poses along a row whose first and last share their y, bulging by ulps between (found
    by fuzzing): every step turns the same way, about a circle of 1e14 cells, whose rows
    would be rounded by hundredths of a cell. Such circles are declined (RHOMAX), and the
    cells are the definition's."""

    class Room:
        pass

    Room.width, Room.height = width, height
    k = np.arange(n)
    xs = 0.305 + 0.015 * k if bulge > 0 else 0.315 + 0.015 * k
    ys = y0 + bulge * 2.0**-53 * (k * (n - 1 - k))
    count, done = _mark_in_batches(Room(), radius, 0.01, xs, ys, 1000)
    want, grid = _definition(Room(), radius, 0.01, xs, ys)
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want)
    assert count == int(want.sum())


@pytest.mark.parametrize(("xs", "ys"), [((1.66, 0.5), (0.46, 0.5)), ((1.14, -0.01), (0.42, 0.46))])
def test_a_pose_off_the_grid_leaves_no_verdict_for_another_square(xs, ys):
    """The per-pose marking keeps an "everything near is done" verdict per 4 x 4-cell square,
    keyed by the square's index. A pose off the grid (far right, or left of x = 0) would
    share its key with a square of the room (found by fuzzing): it keeps no verdict, so the
    next pose is marked in full."""

    class Room:
        width, height = 1.0, 1.0

    count, done = _mark_in_loop(Room(), 0.05, 0.01, np.array(xs), np.array(ys), 1000)
    want, grid = _definition(Room(), 0.05, 0.01, xs, ys)
    assert count == int(want.sum()) > 0
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want)


def test_an_arc_whose_certain_sector_is_empty_marks_exactly():
    """A disc of 1.2 cells and steps of 2.6 cells: the certain sector's radius is not
    positive (found by a review: its intervals were infinite, and int(inf) is undefined in
    compiled code). The arc is still marked exactly, by the end discs and the cell test."""
    from roombactl.sim.fastpath import segments
    from roombactl.sim.fastpath.engine import _floor

    class Room:
        width, height = 1.0, 1.0

    cell, rc, rho = 0.01, 1.2, 30.0
    turn = 2 * math.asin(1.3 / rho)
    angle = math.pi + 3.5 * turn - turn * np.arange(8)  # clockwise, through the leftmost point
    xs = (60.0 + rho * np.cos(angle) + 0.5) * cell
    ys = (40.0 + rho * np.sin(angle) + 0.5) * cell
    floor = _floor(Room(), rc * cell, cell)
    done = floor.done.copy()
    hs, hr = lib.segment_scratch(done.shape[0])
    new = segments._arc(done, xs, ys, 0, 8, floor.par, hs, hr)
    want, grid = _definition(Room(), rc * cell, cell, xs, ys)
    assert new == int(want.sum()) > 0
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want)


@settings(max_examples=300, deadline=None)
@given(
    lo=st.one_of(st.integers(-80, 200).map(float), st.just(-math.inf), st.just(math.inf)),
    hi=st.one_of(st.integers(-80, 200).map(float), st.just(-math.inf), st.just(math.inf)),
    word=st.integers(0, 2),
)
def test_a_spans_mask_in_a_word_holds_the_spans_cells_of_that_word(lo, hi, word):
    """segments._span: the mask of the cells lo..hi (whole numbers, or infinite: an empty
    interval's ends) in the word of cells 64 w .. 64 w + 63, as a plain loop builds it."""
    from roombactl.sim.fastpath import segments

    base = 64 * word
    want = 0
    for bit in range(64):
        if lo <= base + bit <= hi:
            want |= 1 << bit
    got = int(segments._span(lo, hi, base)) & (2**64 - 1)
    assert got == want


def _spiral(n, t0, factor, cell):
    """n poses of the lab's spiral (0.5 m/s, radius 0.2 + factor t m) from time t0, stepped
    at 60 Hz as the simulator steps them."""
    x, y, theta, t = 1.0, 1.0, 0.3, t0
    xs, ys = np.empty(n), np.empty(n)
    for k in range(n):
        xs[k], ys[k] = x, y
        x += 0.5 * math.cos(theta) / 60
        y += 0.5 * math.sin(theta) / 60
        theta += 0.5 / (0.2 + factor * t) / 60
        t += 1 / 60
    return xs, ys


@pytest.mark.parametrize("half_done", [False, True])
def test_a_second_of_a_tightening_spiral_is_one_arc_marked_exactly(half_done):
    """A second of a spiral whose radius grows fast (its poses lie up to about 0.14
    cells off the arc's circle: past the old 0.05-cell limit, within DEVMAX) is marked as
    one arc. The bounds then lie about 0.3 cells apart, so
    many rows are settled a cell at a time (``_settle``): the cells are still the
    definition's, with the floor bare or done in places already."""

    class Room:
        width, height = 2.0, 2.0

    cell, radius = 0.01, 0.17
    xs, ys = _spiral(60, 1.0, 0.3, cell)
    want, _ = _definition(Room(), radius, cell, xs, ys)
    before = np.zeros_like(want)
    if half_done:  # every other column of the spiral's cells done already
        before[:, ::2] = want[:, ::2]
    _assert_one_arc_marks_the_definitions_cells(Room(), radius, cell, xs, ys, before)


def _assert_one_arc_marks_the_definitions_cells(room, radius, cell, xs, ys, before):
    """segments._arc takes poses xs, ys as one arc (not DECLINED) over a floor whose cells
    ``before`` (bool, ny x nx) are done: it marks the definition's cells, and counts the
    new ones."""
    from roombactl.sim.fastpath import segments
    from roombactl.sim.fastpath.engine import _floor

    want, grid = _definition(room, radius, cell, xs, ys)
    floor = _floor(room, radius, cell)
    done = lib.done_words(~lib.done_cells(floor.done, grid.nx) & ~before)
    hs, hr = lib.segment_scratch(done.shape[0])
    new = segments._arc(done, xs, ys, 0, len(xs), floor.par, hs, hr)
    assert new == int((want & ~before).sum()) > 0
    assert np.array_equal(lib.done_cells(done, grid.nx) & grid.floor, want | before)


@pytest.mark.parametrize(
    ("cell", "radius", "width", "height", "xs", "ys"),
    [
        # cell centres exactly at the radius (found by review: a < for <= in the cell test,
        # or a pose left out of it, went through every other test)
        (
            0.03125,
            0.0625,
            2.0,
            3.75,
            [0.09375, 0.0703125, 0.0390625, 0.015625],
            [3.046875, 3.078125, 3.109375, 3.140625],
        ),
        # 0.135 cells off the circle, the robot's radius in 5 cm cells: the end discs'
        # outer radius needs its 2 dev, and the cell test the end poses' outer intervals
        (
            0.05,
            0.17,
            3.25,
            4.75,
            [1.8669779968567832, 1.8745391688772366, 1.867467215543995, 1.8852273866298703],
            [1.6658062647722565, 1.6752383627684677, 1.6882645482276992, 1.6898769110579335],
        ),
        (
            0.0625,
            0.625,
            8.0,
            2.9375,
            [4.80078125, 4.80859375, 4.81640625, 4.8203125],
            [2.47265625, 2.61328125, 2.66796875, 2.671875],
        ),
        (
            0.0625,
            0.8125,
            8.0625,
            8.0625,
            [2.34375, 1.515625, 1.015625, 0.859375],
            [0.34375, 2.53125, 4.8125, 7.140625],
        ),
    ],
)
def test_short_arcs_with_cells_in_their_bounds_gaps_are_marked_exactly(
    cell, radius, width, height, xs, ys
):
    """Four-pose arcs whose outer and certain bounds leave cells to the cell test (some
    exactly at the radius, some only in an end pose's outer interval): marked by
    segments._arc, the cells and the count are the definition's."""

    class Room:
        pass

    Room.width, Room.height = width, height
    grid = CoverageGrid.for_world(Room(), radius, cell)
    nothing = np.zeros((grid.ny, grid.nx), dtype=bool)
    _assert_one_arc_marks_the_definitions_cells(
        Room(), radius, cell, np.array(xs), np.array(ys), nothing
    )


def test_a_deeply_composed_tree_compiles_without_a_recursion_error(tmp_path):
    """16 included files (the include limit), each a 23-level chain of inverters: numba's
    SSA pass recursed past Python's default 1,000 frames and the run crashed with a
    RecursionError traceback. In a process of its own (the limit is process-wide), with an
    empty cache and numba's own compiler (ROOMBACTL_NO_AOT)."""
    for i in range(16):
        leaf = (
            f"{{include: b{i + 1}.yaml}}"
            if i < 15
            else "{type: action, name: A, drive: {linear: 0.1}}"
        )
        tree = "{type: inverter, child: " * 22 + leaf + "}" * 22
        (tmp_path / f"b{i}.yaml").write_text(f"kind: bt\nname: b{i}\ntree: {tree}\n")
    env = {**os.environ, "ROOMBACTL_CACHE_DIR": str(tmp_path / "cache"), "ROOMBACTL_NO_AOT": "1"}
    command = ["run", str(tmp_path / "b0.yaml"), "--engine", "fast", "--duration", "1"]
    out = subprocess.run(
        [sys.executable, "-m", "roombactl", *command, "--no-coverage", "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert json.loads(out.stdout)["steps"] == 60


def test_a_second_run_compiles_nothing_and_copies_no_run_records(monkeypatch):
    """``api.run`` on the fast path pays its loop's set-up once: later runs of the same
    prepared behavior neither compile it again (with events, as the loop holds it) nor run
    the zero-step warm-up, which runs once per loaded loop on one-row block records (not
    copies of the run's), and give the same result."""
    import roombactl.engine.compile as compile_package
    from roombactl.sim.fastpath import codegen
    from roombactl.sim.fastpath import engine as fast

    prepared = prepare("behaviors/fsm.yaml")
    first = run(prepared, duration=30, seed=2, engine="fast")
    calls = []
    loaded = fast.Loop(
        prepared.compiled(events=True), prepared.world, prepared.behavior.robot
    ).functions

    def counted(steps, *rest):  # the loaded loop, noting each call's steps and blocks
        calls.append((steps, rest[-2].shape[0]))  # (BK_I: KF is last)
        return loaded.run(steps, *rest)

    monkeypatch.setattr(fast.Loop, "functions", property(lambda self: stand_in))
    stand_in = codegen.Functions(counted, loaded.scan, loaded.ahead_of_time)
    compiles = []
    real_compile = compile_package.compile_behavior
    monkeypatch.setattr(
        compile_package,
        "compile_behavior",
        lambda *a, **k: compiles.append(a) or real_compile(*a, **k),
    )
    runs = [run(prepared, duration=30, seed=2, engine="fast") for _ in range(2)]
    assert compiles == []
    assert calls == [(0, 1), (1800, 120), (1800, 120)]  # warm-up once, one-row records
    assert fast._warm[id(counted)] is counted  # held: its id cannot be reused by another
    for again in runs:
        assert again.final_pose == first.final_pose and again.entries == first.entries
