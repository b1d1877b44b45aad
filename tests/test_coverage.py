"""Floor coverage against brute force (every cell against every pose), the floor mask,
checkpoints and the per-second curve, and the CLI's coverage options.

The brute force here is written independently of sim/coverage.py: plain numpy over the
whole grid, one pose at a time; poses come from the plain-Python lab reference."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
import reference
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import prepare, run
from roombactl.sim.coverage import CoverageGrid, CoverageTracker, tracker_for
from roombactl.sim.coverage_options import parse_checkpoints


def brute_cleaned(width, height, radius, cell, xs, ys):
    """Every cell against every pose. Cells are counted by centre: a cell whose centre
    lies beyond the far wall is not part of the grid."""
    nx = max(1, math.ceil(width / cell - 0.5 - 1e-9))
    ny = max(1, math.ceil(height / cell - 0.5 - 1e-9))
    cx = (np.arange(nx) + 0.5) * cell
    cy = (np.arange(ny) + 0.5) * cell
    cleaned = np.zeros((ny, nx), dtype=bool)
    for x, y in zip(xs, ys, strict=True):
        cleaned |= (cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2 <= radius * radius
    return cleaned


def brute_percent(width, height, radius, cell, xs, ys, floor=None):
    cleaned = brute_cleaned(width, height, radius, cell, xs, ys)
    floor = np.ones_like(cleaned) if floor is None else floor
    return 100.0 * np.count_nonzero(cleaned & floor) / np.count_nonzero(floor)


def reference_poses(seed: int, steps: int):
    rows = reference.fsm_rows(seed, steps)
    return [r[2] for r in rows], [r[3] for r in rows]


def engine_coverage(path: str, seed: int, duration: float, **kw) -> dict:
    prepared = prepare(path)
    tracker = tracker_for(prepared, **kw)
    result = run(prepared, duration=duration, seed=seed, hook=tracker, record_poses=True)
    return tracker.attach(result)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_short_runs_match_brute_force(seed):
    # 20 s of the shipped FSM: forward, spiral, bumps and turns on some seeds.
    steps = 1200
    xs, ys = reference_poses(seed, steps)
    expected = brute_percent(6.4, 4.8, 0.17, 0.01, xs, ys)
    got = engine_coverage("behaviors/fsm.yaml", seed, steps / 60)
    assert abs(got["percent"] - expected) < 0.1
    assert got["percent"] == pytest.approx(expected, abs=1e-3)  # in fact exact


def test_bumping_run_matches_brute_force():
    # Seed 1 for 45 s reaches the wall: poses pressed against it, backing off, turning.
    steps = 2700
    xs, ys = reference_poses(1, steps)
    prepared = prepare("behaviors/fsm.yaml")
    tracker = tracker_for(prepared, cell=0.02)
    result = run(prepared, duration=45, seed=1, hook=tracker, record_poses=True)
    assert result.bumps > 0
    got = tracker.attach(result)["percent"]
    assert abs(got - brute_percent(6.4, 4.8, 0.17, 0.02, xs, ys)) < 0.1


@pytest.mark.parametrize("trial", range(40))
def test_marking_is_exact_cell_by_cell(trial):
    rng = np.random.default_rng(trial)
    cell = float(rng.choice([0.01, 0.013, 0.02, 0.05, 0.3]))
    width, height = rng.uniform(0.5, 4.0, 2)
    radius = float(rng.uniform(0.0, 0.6))
    n = int(rng.integers(1, 90))
    if trial % 2:  # a wandering path, as a robot makes
        xs = width / 2 + np.cumsum(rng.normal(0, 0.01, n))
        ys = height / 2 + np.cumsum(rng.normal(0, 0.01, n))
    else:  # anywhere, including outside the room
        xs, ys = rng.uniform(-1, width + 1, n), rng.uniform(-1, height + 1, n)
    if trial % 5 == 0:  # poses exactly on cell centres (boundary cases of the disc)
        xs = (np.floor(xs / cell) + 0.5) * cell
    grid = CoverageGrid(width, height, radius, cell)
    for part in np.array_split(np.arange(n), int(rng.integers(1, 5))):
        grid.mark(xs[part], ys[part])
        grid.mark(xs[part], ys[part])  # marking again changes nothing
    expected = brute_cleaned(width, height, radius, cell, xs, ys)
    assert np.array_equal(grid.cleaned, expected)
    assert grid.count == np.count_nonzero(expected)


@pytest.mark.parametrize("cell", [0.01, 0.013, 0.02, 0.05])
@pytest.mark.parametrize("k", [1, 3, 5, 17])
def test_cell_centres_at_exactly_the_radius_follow_the_definition(cell, k):
    """Poses on cell centres with a radius of k cells: a ring of centres lies at exactly
    the radius (5² = 3² + 4², 17² = 8² + 15²...), where a square root cannot tell in or out.
    The marking then asks the cell test itself, as the definition (and the compiled loop)
    has it."""
    rng = np.random.default_rng(k)
    size = 1.0 if cell < 0.02 else 4.0
    xs = (rng.integers(20, 60, 30) + 0.5) * cell
    ys = (rng.integers(20, 60, 30) + 0.5) * cell
    grid = CoverageGrid(size, size, k * cell, cell)
    grid.mark(xs[:12], ys[:12])
    grid.mark(xs[12:], ys[12:])
    expected = brute_cleaned(size, size, k * cell, cell, xs, ys)
    assert np.array_equal(grid.cleaned, expected)
    assert grid.count == np.count_nonzero(expected)


def test_sweeping_along_walls_and_into_corners_matches_brute_force():
    # Robot centres held at the walls (as the wall rule clamps them), corner to corner,
    # round after round: from the second round on, batches find nothing new and are
    # skipped; the corner cells that no disc can reach must not confuse that test.
    r, w, h = 0.17, 1.2, 0.9
    t = np.linspace(0, 1, 90)
    along = r + t * (w - 2 * r), r + t * (h - 2 * r)
    walls = [
        (along[0], np.full(90, r)),
        (np.full(90, w - r), along[1]),
        (along[0][::-1], np.full(90, h - r)),
        (np.full(90, r), along[1][::-1]),
    ]
    xs = np.concatenate([x for x, _ in walls] * 3)
    ys = np.concatenate([y for _, y in walls] * 3)
    grid = CoverageGrid(w, h, r, 0.01)
    new = [grid.mark(xs[i : i + 15], ys[i : i + 15]) for i in range(0, len(xs), 15)]
    assert sum(new) > 0 and not any(new[len(new) // 3 + 1 :])
    assert np.array_equal(grid.cleaned, brute_cleaned(w, h, r, 0.01, xs, ys))
    assert grid.percent < 100  # the corners stay unswept


def test_initial_pose_counts():
    result = engine_coverage("behaviors/fsm.yaml", 0, 1 / 60)  # one step
    disc = brute_cleaned(6.4, 4.8, 0.17, 0.01, [3.2], [2.4])
    assert result["cleaned_cells"] == np.count_nonzero(disc)
    # about pi r^2 of the room's area
    assert result["percent"] == pytest.approx(100 * math.pi * 0.17**2 / (6.4 * 4.8), rel=0.01)


def test_turning_on_the_spot_sweeps_one_disc():
    grid = CoverageGrid(6.4, 4.8, 0.17)
    grid.mark([1.0] * 60, [1.0] * 60)
    assert grid.count == np.count_nonzero(brute_cleaned(6.4, 4.8, 0.17, 0.01, [1.0], [1.0]))


def test_cells_outside_the_room_or_in_obstacles_are_not_floor():
    # 0.105 m wide at 1 cm: 10 cells whose centre is inside, the 11th centre would be
    # at 0.105, on the wall: counted; at 0.1049 it would not be.
    assert CoverageGrid(0.1049, 0.1, 0.05).nx == 10
    assert CoverageGrid(0.1051, 0.1, 0.05).nx == 11

    class Room:  # what a world offers: a vectorised floor mask
        width, height = 2.0, 1.0

        def floor_mask(self, xs, ys):
            return ~((xs - 1.0) ** 2 + (ys - 0.5) ** 2 <= 0.2**2)  # a round table

    grid = CoverageGrid.for_world(Room(), 0.17, 0.01)
    cx, cy = grid.centres()
    floor = np.broadcast_to(Room().floor_mask(cx, cy), grid.floor.shape)
    assert np.array_equal(grid.floor, floor)
    assert grid.floor_cells == np.count_nonzero(floor) < 200 * 100
    xs, ys = np.linspace(0.3, 1.7, 50), np.full(50, 0.5)
    grid.mark(xs, ys)
    assert grid.percent == pytest.approx(
        brute_percent(2.0, 1.0, 0.17, 0.01, xs, ys, floor=floor), abs=1e-9
    )
    assert not (grid.cleaned & ~floor).any()


def test_a_world_with_obstacles_excludes_them():
    prepared = prepare("behaviors/fsm.yaml", world="furnished-lab")
    tracker = tracker_for(prepared)
    grid = tracker.grid
    assert grid.floor_cells < grid.nx * grid.ny
    result = run(prepared, duration=30, seed=0, hook=tracker, record_poses=True)
    summary = tracker.attach(result)
    assert 0 < summary["percent"] < 100
    assert summary["floor_cells"] == grid.floor_cells


def test_checkpoints_equal_shorter_runs_and_curve_is_per_second():
    full = engine_coverage("behaviors/fsm.yaml", 3, 40, checkpoints=[5, 12.5, 40, 99])
    assert full["checkpoints"]["40"] == full["percent"]
    assert full["checkpoints"]["99"] is None  # not reached
    for t in (5, 12.5):
        assert (
            full["checkpoints"][f"{t:g}"] == engine_coverage("behaviors/fsm.yaml", 3, t)["percent"]
        )
    curve = full["over_time"]
    assert len(curve) == 41  # t = 0, 1, ..., 40 s
    assert curve[0] == engine_coverage("behaviors/fsm.yaml", 3, 1 / 60)["percent"]  # the start
    assert curve[7] == engine_coverage("behaviors/fsm.yaml", 3, 7)["percent"]
    assert curve[-1] == full["percent"]
    assert all(a <= b for a, b in itertools.pairwise(curve))


def test_same_seed_same_figure_and_batches_do_not_matter():
    a = engine_coverage("behaviors/fsm.yaml", 4, 60)
    b = engine_coverage("behaviors/fsm.yaml", 4, 60)
    assert a == b
    xs, ys = reference_poses(4, 3600)
    fed = CoverageTracker(CoverageGrid(6.4, 4.8, 0.17), 1 / 60)
    for i in range(0, 3600, 7):  # blocks of another size than the runner's
        fed.feed(xs[i : i + 7], ys[i : i + 7])
    assert fed.finish()["percent"] == a["percent"]


def test_finish_drops_poses_past_the_steps_run():
    tracker = CoverageTracker(CoverageGrid(6.4, 4.8, 0.17), 1 / 60)
    tracker.feed([1.0, 5.0], [1.0, 3.0])
    only_first = tracker.finish(steps=1)
    grid = CoverageGrid(6.4, 4.8, 0.17)
    grid.mark([1.0], [1.0])
    assert only_first["cleaned_cells"] == grid.count


def test_reference_figures_of_the_lab_fsm():
    # The shipped FSM at 600 s, 1 cm cells, seeds 0-4: 50-85 %, mean 63.5 % with the lab's
    # timer (issue 8; issue 4 measured 43-72 %, ~61 % under the earlier timer rule).
    figures = [engine_coverage("behaviors/fsm.yaml", s, 600)["percent"] for s in range(5)]
    assert min(figures) > 45 and max(figures) < 90
    assert 58 < sum(figures) / 5 < 69


def test_parse_checkpoints():
    assert parse_checkpoints("600, 60,300,60") == [60.0, 300.0, 600.0]
    assert parse_checkpoints(None) == []
    for bad in ["x", "-1", "nan", "inf"]:
        with pytest.raises(ValueError):
            parse_checkpoints(bad)


def test_bad_grid_parameters():
    with pytest.raises(ValueError):
        CoverageGrid(6.4, 4.8, 0.17, cell=0)
    # Far too many cells: the finest round size that fits (coverage_options.fitted_cell).
    assert CoverageGrid(6.4, 4.8, 0.17, cell=0.00001).cell == 0.001
    with pytest.raises(ValueError):
        CoverageGrid(0, 4.8, 0.17)


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_run_reports_coverage_by_default():
    out = invoke("run", "behaviors/fsm.yaml", "--duration", "20", "--coverage-at", "5,10")
    assert out.exit_code == 0
    assert "coverage" in out.output
    data = json.loads(
        invoke(
            "run", "behaviors/fsm.yaml", "--duration", "20", "--json", "--coverage-at", "10"
        ).stdout
    )
    cov = data["coverage"]
    assert cov["cell"] == 0.01 and set(cov["checkpoints"]) == {"10"}
    assert len(cov["over_time"]) == 21 and cov["over_time"][-1] == cov["percent"]
    coarse = json.loads(
        invoke("run", "behaviors/fsm.yaml", "--duration", "20", "--json", "--cell", "0.05").stdout
    )
    assert coarse["coverage"]["cell"] == 0.05
    assert abs(coarse["coverage"]["percent"] - cov["percent"]) < 2
    bare = json.loads(
        invoke("run", "behaviors/fsm.yaml", "--duration", "5", "--json", "--no-coverage").stdout
    )
    assert "coverage" not in bare


def test_run_coverage_option_errors_are_usage_errors():
    for args in (
        ["--coverage-at", "ten"],
        ["--coverage-at", "-5"],
        ["--cell", "0"],
        ["--cell", "x"],
    ):
        result = invoke("run", "behaviors/fsm.yaml", "--duration", "1", *args)
        assert result.exit_code == 2, args
        assert "Traceback" not in result.output


def test_python_api_reports_coverage():
    via_api = run("behaviors/fsm.yaml", duration=30, seed=2, coverage=True, checkpoints=[10])
    assert via_api.extras["coverage"] == engine_coverage(
        "behaviors/fsm.yaml", 2, 30, checkpoints=[10]
    )
    coarse = run("behaviors/fsm.yaml", duration=30, seed=2, coverage=0.05)
    assert coarse.extras["coverage"]["cell"] == 0.05
    assert "coverage" not in run("behaviors/fsm.yaml", duration=1).extras


def test_a_cell_given_too_fine_is_a_usage_error(tmp_path):
    """Left out, the cell is fitted to the room (tests/test_coverage_ranges.py); a --cell
    the user gave too fine is refused, saying which cell fits."""
    world = tmp_path / "hall.yaml"
    world.write_text("kind: world\nname: hall\nroom: {width: 100, height: 100}\n", encoding="utf-8")
    for command in (["run"], ["plot", "-o", str(tmp_path / "x.png")], ["compare", "--seeds", "0"]):
        result = invoke(
            *command, "behaviors/fsm.yaml", "--world", str(world), "--duration", "1",
            "--cell", "0.01",
        )  # fmt: skip
        assert result.exit_code == 2, command
        assert (
            "Invalid value for --cell: a 100 m x 100 m room in 0.01 m cells is 10000 x 10000 "
            "cells, too many to keep: the finest that fits is 0.02 m, which a run gets with "
            "the cell left out"
        ) in result.output
    ok = invoke(
        "run", "behaviors/fsm.yaml", "--world", str(world), "--duration", "1", "--cell", "0.05"
    )
    assert ok.exit_code == 0


def test_background_worker_gives_the_in_process_figures():
    from roombactl.sim.api import prepare, run
    from roombactl.sim.coverage import tracker_for
    from roombactl.sim.coverage_worker import BackgroundCoverage

    prepared = prepare("behaviors/fsm.yaml")
    summaries = []
    for tracker in (
        tracker_for(prepared, cell=0.01, checkpoints=[30, 90]),
        BackgroundCoverage(prepared, cell=0.01, checkpoints=[30, 90]),
    ):
        result = run(prepared, duration=120, seed=3, hook=tracker, record_poses=True)
        summaries.append(tracker.attach(result))
    assert summaries[0] == summaries[1]
    assert summaries[0]["checkpoints"]["30"] < summaries[0]["percent"]
