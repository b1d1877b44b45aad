"""compare: the same output whatever --jobs is, one row per behavior, JSON/CSV for
scripts, every bad file reported before any run."""

from __future__ import annotations

import csv
import io
import json

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.compare import (
    Settings,
    aggregate,
    default_checkpoints,
    parse_seeds,
    run_all,
    run_one,
)

FILES = ["behaviors/fsm.yaml", "behaviors/bt.yaml"]


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_parse_seeds():
    assert parse_seeds("0-9") == list(range(10))
    assert parse_seeds("3,1,1,5-6") == [1, 3, 5, 6]
    for bad in ["", "a", "5-2", "-1", "1-"]:
        with pytest.raises(ValueError):
            parse_seeds(bad)


def test_default_checkpoints():
    assert default_checkpoints(600) == (60.0, 300.0, 600.0)
    assert default_checkpoints(100) == (60.0, 100.0)
    assert default_checkpoints(100, [10, 500]) == (10.0, 100.0)


def test_same_output_whatever_the_number_of_processes():
    args = ["compare", *FILES, "--seeds", "0-3", "--duration", "40", "--json"]
    outputs = [invoke(*args, "--jobs", str(j)).stdout for j in (1, 2, 3)]
    assert outputs[0] == outputs[1] == outputs[2]
    data = json.loads(outputs[0])
    assert [b["behavior"] for b in data["behaviors"]] == ["roomba-lab-fsm", "roomba-lab-bt"]
    assert [r["seed"] for r in data["behaviors"][0]["runs"]] == [0, 1, 2, 3]


def test_runs_in_parallel_equal_single_runs():
    settings = Settings(duration=30, checkpoints=(10.0, 30.0))
    results = run_all(FILES, [0, 5], settings, jobs=2)
    assert [(r["file"], r["seed"]) for r in results] == [(f, s) for f in FILES for s in (0, 5)]
    assert results[1] == run_one("behaviors/fsm.yaml", 5, settings)
    assert results[1]["checkpoints"]["30"] == results[1]["coverage"]


def test_aggregate_over_seeds():
    settings = Settings(duration=20, checkpoints=(20.0,))
    results = run_all(["behaviors/fsm.yaml"], [0, 1, 2], settings, jobs=1)
    (row,) = aggregate(["behaviors/fsm.yaml"], results)
    values = [r["coverage"] for r in results]
    assert row.checkpoints["20"]["min"] == min(values)
    assert row.checkpoints["20"]["max"] == max(values)
    assert row.checkpoints["20"]["mean"] == pytest.approx(sum(values) / 3, abs=1e-4)
    assert sum(row.time_share.values()) == pytest.approx(1.0, abs=1e-5)
    assert row.bumps["max"] == max(r["bumps"] for r in results)


def test_table_has_a_row_per_behavior():
    result = invoke("compare", *FILES, "--seeds", "0-1", "--duration", "60", "--jobs", "2")
    assert result.exit_code == 0
    out = result.stdout
    assert "roomba-lab-fsm" in out and "roomba-lab-bt" in out
    assert "@60s" in out and "MoveInSpiral" in out and "2 seeds" in out


def test_csv_has_a_line_per_run():
    result = invoke("compare", *FILES, "--seeds", "0-2", "--duration", "10", "--csv", "-j", "1")
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert len(rows) == 6
    assert {"coverage", "coverage_at_10", "share_MoveForward", "diagnostics"} <= set(rows[0])


def test_overrides_apply_to_every_file():
    base = json.loads(
        invoke("compare", *FILES, "--seeds", "0", "--duration", "10", "--json").stdout
    )
    slow = json.loads(
        invoke(
            "compare", *FILES, "--seeds", "0", "--duration", "10", "--json",
            "--set", "FORWARD_SPEED=0.2",
        ).stdout
    )  # fmt: skip
    for a, b in zip(base["behaviors"], slow["behaviors"], strict=True):
        assert b["distance"]["mean"] < a["distance"]["mean"]


def test_diagnostics_are_counted_per_run(write):
    pinned = write(
        """
        kind: fsm
        name: pinned
        initial: Push
        states:
          Push:
            drive: {linear: 0.5, angular: 0}
        """
    )
    data = json.loads(
        invoke("compare", pinned, "--seeds", "0-1", "--duration", "20", "--json").stdout
    )
    assert data["behaviors"][0]["diagnostics"].get("stuck") == 2


def test_bad_files_are_all_reported_before_any_run(write):
    bad1 = write("kind: fsm\nname: x\ninitial: A\nstates: {A: {drive: {linear: 1 +}}}\n")
    bad2 = write("kind: fsm\nname: y\ninitial: Nope\nstates: {A: {}}\n")
    result = invoke("compare", "behaviors/fsm.yaml", bad1, bad2, "--seeds", "0")
    assert result.exit_code == 1
    assert f"{bad1}:4:" in result.stderr and f"{bad2}:" in result.stderr
    assert result.stdout == ""


def test_usage_errors():
    for args in (["--seeds", "x"], ["--json", "--csv"], ["--jobs", "0"], ["--plot", "a.jpg"]):
        result = invoke("compare", "behaviors/fsm.yaml", *args)
        assert result.exit_code == 2, args
        assert "Traceback" not in result.output


def test_plot_of_the_curves(tmp_path):
    out = tmp_path / "cmp.png"
    result = invoke("compare", *FILES, "--seeds", "0-1", "--duration", "20", "--plot", str(out))
    assert result.exit_code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_help_has_an_example():
    for command in ("compare", "plot"):
        result = invoke(command, "--help")
        assert result.exit_code == 0
        assert "Example:" in result.output and f"roombactl {command}" in result.output
