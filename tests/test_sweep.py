"""sweep: a grid of constant values times seeds, each point exactly a compare with --set,
the best point marked, JSON and CSV with the same figures, names checked like --set."""

from __future__ import annotations

import csv
import io
import json

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.sweep import Vary, grid, parse_vary

FSM = "behaviors/fsm.yaml"


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_parse_vary_ranges_and_lists():
    assert parse_vary("A=1:5:5") == Vary("A", ("1", "2", "3", "4", "5"))
    assert parse_vary("A=0:1:3") == Vary("A", ("0", "0.5", "1"))
    assert parse_vary("A=0.1:0.3:3").values == ("0.1", "0.2", "0.3")  # not 0.30000000000000004
    assert parse_vary("A=2:2:1").values == ("2",)
    assert parse_vary(" B = 1, 2,5 ") == Vary("B", ("1", "2", "5"))
    assert parse_vary("A=5:5:1").values == ("5",)
    for bad in ["A", "=1,2", "A=", "A=1:5", "A=1:5:0", "A=1:5:x", "A=a:5:3", "A=1,,2",
                "A=1,x", "A=1:inf:3", "A=1:2:1001", "B=1,1,2", "A=5:5:3"]:  # fmt: skip
        with pytest.raises(ValueError):
            parse_vary(bad)


def test_grid_order_the_first_varied_changes_slowest():
    points = grid(FSM, [Vary("A", ("1", "2")), Vary("B", ("x", "y"))], {"C": "0"})
    assert [dict(p.overrides) for p in points] == [
        {"A": "1", "B": "x", "C": "0"},
        {"A": "1", "B": "y", "C": "0"},
        {"A": "2", "B": "x", "C": "0"},
        {"A": "2", "B": "y", "C": "0"},
    ]


def test_vary_names_are_checked_like_set():
    result = invoke("sweep", FSM, "--vary", "MOVE_FORWAD_TIME=1:5:3")
    assert result.exit_code == 2
    assert "--vary MOVE_FORWAD_TIME: unknown constant (did you mean 'MOVE_FORWARD_TIME'? " in (
        result.stderr
    )
    twice = invoke("sweep", FSM, "--vary", "GO_BACK_TIME=1,2", "--vary", "GO_BACK_TIME=3,4")
    assert twice.exit_code == 2 and "given twice" in twice.stderr
    fixed = invoke("sweep", FSM, "--vary", "GO_BACK_TIME=1,2", "--set", "GO_BACK_TIME=1")
    assert fixed.exit_code == 2 and "--vary GO_BACK_TIME: --set also fixes it" in fixed.stderr
    bad_value = invoke("sweep", FSM, "--vary", "GO_BACK_TIME=1:2")
    assert bad_value.exit_code == 2 and "FIRST:LAST:COUNT" in bad_value.stderr
    for result in (twice, fixed, bad_value):
        assert "Traceback" not in result.output


def test_each_point_is_a_compare_with_set():
    sweep = json.loads(
        invoke("sweep", FSM, "--vary", "MOVE_FORWARD_TIME=1,4", "--vary", "FORWARD_SPEED=0.3,0.5",
               "--seeds", "0-2", "--duration", "40", "--json", "-j", "2").stdout
    )  # fmt: skip
    assert sweep["complete"] and sweep["runs_total"] == 12
    assert [p["values"] for p in sweep["points"]] == [
        {"MOVE_FORWARD_TIME": 1.0, "FORWARD_SPEED": 0.3},
        {"MOVE_FORWARD_TIME": 1.0, "FORWARD_SPEED": 0.5},
        {"MOVE_FORWARD_TIME": 4.0, "FORWARD_SPEED": 0.3},
        {"MOVE_FORWARD_TIME": 4.0, "FORWARD_SPEED": 0.5},
    ]
    point = sweep["points"][2]
    compare = json.loads(
        invoke("compare", FSM, "--seeds", "0-2", "--duration", "40", "--json",
               "--set", "MOVE_FORWARD_TIME=4", "--set", "FORWARD_SPEED=0.3").stdout
    )["behaviors"][0]  # fmt: skip
    for key in ("coverage", "bumps", "distance", "time_share", "diagnostics", "runs"):
        assert point[key] == compare[key], key


def test_the_best_point_is_the_highest_mean_coverage():
    args = ["sweep", FSM, "--vary", "FORWARD_SPEED=0.1,0.5,0.3", "--seeds", "0-1"]
    args += ["--duration", "30"]
    data = json.loads(invoke(*args, "--json").stdout)
    means = [p["coverage"]["30"]["mean"] for p in data["points"]]
    assert data["best"] == means.index(max(means))  # a faster robot sweeps more
    assert [p["best"] for p in data["points"]] == [i == data["best"] for i in range(3)]
    table = invoke(*args).stdout
    best_line = next(line for line in table.splitlines() if "★" in line and "0." in line)
    assert "0.5" in best_line


def test_json_and_csv_give_the_same_figures():
    args = ["sweep", FSM, "--vary", "GO_BACK_TIME=0.3,0.8", "--seeds", "0-2", "--duration", "60"]
    data = json.loads(invoke(*args, "--json").stdout)
    rows = list(csv.DictReader(io.StringIO(invoke(*args, "--csv").stdout)))
    assert len(rows) == len(data["points"]) == 2
    for row, point in zip(rows, data["points"], strict=True):
        assert float(row["GO_BACK_TIME"]) == point["values"]["GO_BACK_TIME"]
        assert int(row["best"]) == point["best"]
        assert int(row["runs"]) == point["runs"] == 3
        for key in data["checkpoints"]:
            for stat in ("mean", "min", "max"):
                assert float(row[f"coverage_at_{key}_{stat}"]) == point["coverage"][key][stat]
        for stat in ("mean", "min", "max"):
            assert float(row[f"bumps_{stat}"]) == point["bumps"][stat]
            assert float(row[f"distance_{stat}"]) == point["distance"][stat]


def test_same_output_whatever_the_processes_and_the_chunks():
    args = ["sweep", FSM, "--vary", "GO_BACK_TIME=0.3:0.9:3", "--seeds", "0-3", "--json"]
    args += ["--duration", "20"]
    outputs = {invoke(*args, *extra).stdout for extra in
               (["-j", "1"], ["-j", "2"], ["-j", "2", "--chunk", "1"], ["-j", "3", "--chunk", "3"])}  # fmt: skip
    assert len(outputs) == 1


def test_out_rows_carry_the_point(tmp_path):
    out = tmp_path / "runs.jsonl"
    invoke("sweep", FSM, "--vary", "GO_BACK_TIME=0.3,0.8", "--seeds", "0-1", "--duration", "10",
           "--out", str(out))  # fmt: skip
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(r["set"]["GO_BACK_TIME"], r["seed"]) for r in rows] == [
        ("0.3", 0), ("0.3", 1), ("0.8", 0), ("0.8", 1)
    ]  # fmt: skip


@pytest.mark.parametrize("varies", [1, 2])
def test_plot_a_line_or_a_heat_map(tmp_path, varies):
    out = tmp_path / "sweep.png"
    extra = ["--vary", "FORWARD_SPEED=0.3,0.5"] if varies == 2 else []
    result = invoke("sweep", FSM, "--vary", "GO_BACK_TIME=0.3,0.8", *extra, "--seeds", "0",
                    "--duration", "10", "--plot", str(out))  # fmt: skip
    assert result.exit_code == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_refuses_three_constants():
    result = invoke("sweep", FSM, "--vary", "GO_BACK_TIME=1,2", "--vary", "FORWARD_SPEED=1,2",
                    "--vary", "ANGULAR_SPEED=1,2", "--plot", "x.png")  # fmt: skip
    assert result.exit_code == 2 and "one or two" in result.stderr


def test_world_in_title_and_json():
    args = ["sweep", FSM, "--vary", "GO_BACK_TIME=0.5", "--seeds", "0", "--duration", "5"]
    args += ["--world", "furnished-lab"]
    assert json.loads(invoke(*args, "--json").stdout)["world"] == "furnished-lab"
    assert "roomba-lab-fsm in furnished-lab" in invoke(*args).stdout


def test_help_has_an_example():
    result = invoke("sweep", "--help")
    assert result.exit_code == 0 and "roombactl sweep" in result.output
