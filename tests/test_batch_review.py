"""compare and sweep, as a new user's trial found them: the engine auto picks for a sweep,
the bounds of -j and --duration, a comparison cut short before its first run, standard
input and output, the --vary and --seeds diagnostics, the CSV columns, a failing point
named, and tables that stay readable for a big FSM or a wide COLUMNS."""

from __future__ import annotations

import csv
import io
import json
import math
import pickle
import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl import cli
from roombactl.cli import main
from roombactl.engine.errors import Diagnostic, SimulationError
from roombactl.sim import compare as cmp
from roombactl.sim import fastpath
from roombactl.sim.api import prepare
from roombactl.sim.compare import RunFailed, Settings, Variant, parse_seeds
from roombactl.sim.executors import InProcess
from roombactl.sim.observe import caps, oneline

FSM = "behaviors/fsm.yaml"
BT = "behaviors/roomba-bt.yaml"
QUICK = ("--duration", "2", "--seeds", "0", "--engine", "python")
FAILING = """\
kind: fsm
name: fail
constants: {K: 1}
initial: A
states:
  A:
    drive: {linear: 0.1, angular: "sqrt(K - t)"}
"""


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


# -- 1. --engine auto weighs the work of one compiled loop -------------------------------


@dataclass
class FakePrepared:
    """As much of sim.api.Prepared as _resolve_engine asks for."""

    n: int

    def steps(self, duration: float | None) -> int:
        return self.n


def test_auto_weighs_points_sharing_a_loop_together_and_the_others_each_alone(monkeypatch):
    monkeypatch.setattr(fastpath, "available", lambda: True)
    monkeypatch.setattr(fastpath, "compiled_all", lambda several: "")
    monkeypatch.setattr(fastpath, "check_size", lambda several: 90)  # the lab FSM's lines
    settings = Settings(duration=600)
    points = [FakePrepared(36_000)] * 50
    assert fastpath.threshold(batch=True) <= 50 * 36_000
    # 50 points of 36,000 steps whose loops are one template (a sweep's: they differ in
    # their constants' values only): one build for 1.8 M steps in all: compiled.
    monkeypatch.setattr(fastpath, "_loop_source", lambda p: "one template")
    assert cli._resolve_engine(settings, "auto", points, 1).engine == "fast"
    # Each a loop of its own: each would be built for its 36,000 steps: CPython.
    made = iter(range(1_000))
    monkeypatch.setattr(fastpath, "_loop_source", lambda p: f"loop {next(made)}")
    assert cli._resolve_engine(settings, "auto", points, 1).engine == "python"
    # One point whose runs over every seed pay for its build: compiled.
    assert cli._resolve_engine(settings, "auto", [FakePrepared(36_000)], 30).engine == "fast"
    # The smallest loop decides: a big one does not drag the others to a build each.
    mixed = [FakePrepared(2_000_000), FakePrepared(100)]
    assert cli._resolve_engine(settings, "auto", mixed, 1).engine == "python"
    assert cli._resolve_engine(settings, "fast", points, 1).engine == "fast"


def test_auto_asks_a_big_loop_for_proportionally_more_steps_before_building_it(monkeypatch):
    """A 150-state FSM (3,861 lines) builds in about a minute, against 10 s for a shipped
    behavior, and runs about as fast a step on CPython: a first comparison of it over 30
    runs of 600 s took 95 s built against 7 s on CPython."""
    monkeypatch.setattr(fastpath, "available", lambda: True)
    monkeypatch.setattr(fastpath, "compiled_all", lambda several: "")
    lines = 3_861
    monkeypatch.setattr(fastpath, "check_size", lambda several: lines)
    settings = Settings(duration=600)
    scale = lines / fastpath.SCALE_FROM_LINES
    needed = fastpath.threshold(batch=True) * scale
    seeds = math.ceil(needed / 36_000)
    assert cli._resolve_engine(settings, "auto", [FakePrepared(36_000)], 30).engine == "python"
    assert cli._resolve_engine(settings, "auto", [FakePrepared(36_000)], seeds - 1).engine == (
        "python"
    )
    assert cli._resolve_engine(settings, "auto", [FakePrepared(36_000)], seeds).engine == "fast"
    # Up to SCALE_FROM_LINES the thresholds stand as they are; --engine fast is never scaled.
    assert fastpath.build_scale(fastpath.SCALE_FROM_LINES) == 1.0 == fastpath.build_scale(90)
    assert cli._resolve_engine(settings, "fast", [FakePrepared(36_000)], 1).engine == "fast"
    # A loop built already pays from AUTO_BUILT_STEPS whatever its size: no build to pay.
    monkeypatch.setattr(fastpath, "compiled_all", lambda several: fastpath.EXTENSION)
    assert cli._resolve_engine(settings, "auto", [FakePrepared(36_000)], 1).engine == "fast"


def test_the_install_hint_still_weighs_the_whole_sweep(monkeypatch, capsys):
    monkeypatch.setattr(fastpath, "available", lambda: False)
    chosen = cli._resolve_engine(Settings(duration=600), "auto", [FakePrepared(36_000)] * 50, 1)
    assert chosen.engine == "python"
    assert fastpath.INSTALL_HINT in capsys.readouterr().err


# -- 2, 3, 7: option bounds ---------------------------------------------------------------


@pytest.mark.parametrize(
    "command",
    [["compare", FSM], ["sweep", FSM, "--vary", "GO_BACK_TIME=1,2"], ["test", "behaviors"]],
)
def test_jobs_has_a_documented_maximum(command):
    result = invoke(*command, "-j", "100000")
    assert result.exit_code == 2 and "1<=x<=256" in result.stderr
    help_text = " ".join(invoke(command[0], "--help").output.split())  # unwrapped
    assert f"(default: all cores; at most {cli.MAX_JOBS})" in help_text


def test_a_duration_shorter_than_one_step_is_refused_for_every_file(write):
    coarse = write("kind: fsm\nname: coarse\ninitial: A\nsim: {dt: 0.5}\nstates: {A: {}}\n")
    for args in (["compare", FSM, BT], ["sweep", FSM, "--vary", "GO_BACK_TIME=1,2"]):
        result = invoke(*args, "--duration", "0.001")
        assert result.exit_code == 2
        assert f"{FSM}: 0.001 s is shorter than one step (dt = 0.0166667 s)" in result.stderr
    # The first file runs 6 steps of 0.1 s; the second, with dt 0.5 s, none: refused too.
    result = invoke("compare", FSM, coarse, "--duration", "0.1")
    assert result.exit_code == 2
    assert f"{coarse}: 0.1 s is shorter than one step (dt = 0.5 s)" in result.stderr


@pytest.mark.parametrize("command", ["compare", "run"])
def test_coverage_at_and_cell_need_coverage_on(command):
    result = invoke(command, FSM, "--no-coverage", "--coverage-at", "60")
    assert result.exit_code == 2
    assert "--coverage-at reports coverage: it needs coverage on" in result.stderr
    result = invoke(command, FSM, "--no-coverage", "--cell", "0.05")
    assert result.exit_code == 2
    assert "--cell sizes coverage's cells: it needs coverage on" in result.stderr
    assert invoke(command, FSM, "--no-coverage", "--duration", "1").exit_code == 0


def test_a_runs_csv_names_each_check_once_and_every_state_never_entered():
    result = invoke("compare", BT, *QUICK, "--csv")
    assert result.exit_code == 0
    (row,) = list(csv.DictReader(io.StringIO(result.stdout)))
    never = row["never_entered"].split(";")
    assert len(never) > 1  # several leaves, one check
    assert row["diagnostics"].split(";").count("never-entered") == 1


# -- 4. cut short before any run ----------------------------------------------------------


class CutAtOnce(InProcess):
    """An executor whose Ctrl-C comes before any chunk is done."""

    def start(self, fn, shared, settings) -> None:
        raise KeyboardInterrupt


def test_an_aggregate_with_no_run_still_names_what_it_ran():
    settings = Settings(duration=2, checkpoints=(1.0, 2.0))
    variants = [Variant(FSM), Variant(BT)]
    outcome = cmp.run_variants(
        variants, [prepare(v.file) for v in variants], [0, 1], settings, CutAtOnce()
    )
    assert outcome.interrupted and outcome.done == 0
    fsm = outcome.aggregates[0]
    assert (fsm.behavior, fsm.world, fsm.runs) == ("roomba-lab-fsm", "lab", 0)
    assert fsm.to_json()["coverage"] == {k: dict.fromkeys(["mean", "min", "max"]) for k in "12"}
    assert cmp.faults_text(fsm).plain == "—"  # not "none": nothing was looked at
    assert "world lab" in cmp.title_text([0, 1], 2, outcome.aggregates)
    from rich.console import Console

    console = Console(width=200, file=io.StringIO())
    console.print(cmp.render_table(outcome.aggregates))
    text = console.file.getvalue()
    assert "roomba-lab-fsm" in text and "roomba-bt" in text
    assert "@1s" in text and "@2s" in text and "none" not in text


def test_compare_json_cut_short_before_any_run_keeps_names(monkeypatch):
    monkeypatch.setattr("roombactl.sim.executors.make_executor", lambda *a, **k: CutAtOnce())
    result = invoke("compare", FSM, *QUICK, "--json")
    assert result.exit_code == 130
    data = json.loads(result.stdout)
    assert data["world"] == "lab" and data["runs_done"] == 0
    assert [(b["behavior"], b["world"]) for b in data["behaviors"]] == [("roomba-lab-fsm", "lab")]
    assert list(data["behaviors"][0]["coverage"]) == ["2"]


# -- 5, 6: standard input and output -------------------------------------------------------


def test_compare_reads_standard_input_once():
    # A subprocess: "-" is read from the process's own standard input (sim.api reads the
    # file descriptor, once), which CliRunner's input does not replace.
    args = [sys.executable, "-m", "roombactl", "compare", "-", *QUICK, "--json"]
    with open(FSM) as stdin:
        result = subprocess.run(args, stdin=stdin, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout)["behaviors"][0]["behavior"] == "roomba-lab-fsm"
    twice = invoke("compare", "-", "-", *QUICK)
    assert twice.exit_code == 2 and "standard input" in twice.stderr


def test_out_dash_writes_the_runs_to_standard_output_and_the_table_to_standard_error():
    result = invoke("compare", FSM, "--duration", "2", "--seeds", "0-1", "--engine", "python",
                    "--out", "-")  # fmt: skip
    assert result.exit_code == 0
    runs = [json.loads(line) for line in result.stdout.splitlines()]
    assert [r["seed"] for r in runs] == [0, 1]
    assert "roomba-lab-fsm" in result.stderr and "time share" in result.stderr
    for flag in ("--json", "--csv"):
        refused = invoke("compare", FSM, "--out", "-", flag)
        assert refused.exit_code == 2 and f"where {flag} would go too" in refused.stderr


# -- 8, 9: --vary and --seeds diagnostics --------------------------------------------------


def test_vary_diagnostics_name_the_file_and_the_constant():
    case = invoke("sweep", FSM, "--vary", "move_in_spiral_time=5")
    assert case.exit_code == 2
    assert case.stderr.splitlines()[-1] == (
        f"Error: {FSM}: --vary move_in_spiral_time: unknown constant "
        "(did you mean 'MOVE_IN_SPIRAL_TIME'?)"
    )
    nan = invoke("sweep", FSM, "--vary", "MOVE_IN_SPIRAL_TIME=nan:40:3")
    assert nan.exit_code == 2
    assert "MOVE_IN_SPIRAL_TIME: first value 'nan' must be finite" in nan.stderr


@pytest.mark.parametrize(
    ("spec", "why"),
    [
        ("5,5", "value '5' given twice"),
        ("5,5.0", "value '5.0' given twice"),
        ("5:5:3", "FIRST and LAST are equal"),
        ("1:1.0000000000001:3", "too close to tell apart"),
    ],
)
def test_a_grid_point_given_twice_is_a_usage_error(spec, why):
    result = invoke("sweep", FSM, "--vary", f"MOVE_IN_SPIRAL_TIME={spec}")
    assert result.exit_code == 2 and why in result.stderr


def test_seeds_refuse_empty_items():
    for bad in ["0,,1", "0-9,", ",3"]:
        with pytest.raises(ValueError, match="empty item"):
            parse_seeds(bad)
    result = invoke("compare", FSM, "--seeds", "0,,1")
    assert result.exit_code == 2 and "empty item" in result.stderr


# -- 10. CSV columns -----------------------------------------------------------------------


def test_compare_csv_leaves_other_behaviors_shares_empty():
    result = invoke("compare", FSM, BT, *QUICK, "--csv")
    fsm, bt = csv.DictReader(io.StringIO(result.stdout))
    assert fsm["share_MoveForward"] == "1.0" and fsm["share_MoveInSpiral"] == "0.0"
    assert fsm["share_BackUp"] == "" and bt["share_MoveForward"] == ""
    assert bt["share_BackUp"] == "0.0"


def test_sweep_csv_has_the_time_shares_of_its_json():
    args = ["sweep", FSM, "--vary", "MOVE_IN_SPIRAL_TIME=1,2", *QUICK]
    rows = list(csv.DictReader(io.StringIO(invoke(*args, "--csv").stdout)))
    points = json.loads(invoke(*args, "--json").stdout)["points"]
    assert len(rows) == len(points) == 2
    for row, point in zip(rows, points, strict=True):
        assert point["time_share"]
        assert {k: float(row[f"share_{k}"]) for k in point["time_share"]} == point["time_share"]


# -- 11. a failing point named -------------------------------------------------------------


ENGINES = ["python"] + (["fast"] if fastpath.available() else [])


@pytest.mark.parametrize("engine", ENGINES)
def test_a_failing_run_names_its_point_and_seed(write, engine):
    path = write(FAILING)
    result = invoke("sweep", path, "--vary", "K=20,1", "--duration", "2", "--seeds", "0-2",
                    "-j", "1", "--engine", engine)  # fmt: skip
    assert result.exit_code == 1
    (line,) = [line for line in result.stderr.splitlines() if "must not be negative" in line]
    assert line.startswith(f"{path}:7:35: states.A.drive.angular: at t = 0.983 s")
    assert line.endswith(": the argument must not be negative (point K=1, seed 0)")
    compared = invoke("compare", path, "--set", "K=1", "--duration", "2", "--seeds", "3-4",
                      "-j", "1", "--engine", engine)  # fmt: skip
    assert compared.exit_code == 1 and compared.stderr.rstrip().endswith(
        "must not be negative (seed 3)"
    )


class Backwards(InProcess):
    """An executor whose chunks finish last submitted, first: the worst order for naming
    the first failing run (workers finish in any order)."""

    slots = 16

    def start(self, fn, shared, settings) -> None:
        super().start(fn, shared, settings)
        self._jobs: list[tuple[int, int, list[int]]] = []

    def submit(self, index, which, seeds) -> None:
        self._jobs.append((index, which, seeds))

    def next_done(self) -> tuple[int, list]:
        index, which, seeds = self._jobs.pop()
        return index, self._fn(self._shared[which], seeds, self._settings)


@pytest.mark.parametrize("chunk", [1, 2])
def test_the_failure_named_is_the_first_chunks_whatever_finishes_first(write, chunk):
    """The ok file's three runs, then the failing one's (each of its runs fails): the
    line names the failing file's first seed, and every run before it is folded in."""
    failing = write(FAILING)
    variants = [Variant(FSM), Variant(failing)]
    prepared = [prepare(v.file) for v in variants]
    settings = Settings(duration=2, cell=None, checkpoints=())
    seen: list[tuple[int, int]] = []
    with pytest.raises(RunFailed) as raised:
        cmp.run_variants(variants, prepared, [0, 1, 2], settings, Backwards(), chunk=chunk,
                         sinks=[lambda which, row: seen.append((which, row["seed"]))])  # fmt: skip
    assert (raised.value.which, raised.value.seed) == (1, 0)
    assert seen == [(0, 0), (0, 1), (0, 2)]


class FailsUnknownSeed(InProcess):
    """An executor whose third chunk fails with a RunFailed that knows neither its seed
    nor its variant (RunFailed allows both None)."""

    def submit(self, index, which, seeds) -> None:
        if index == 2:
            raise RunFailed(SimulationError("boom").diagnostic)
        super().submit(index, which, seeds)


def test_a_failure_of_an_unknown_seed_is_raised_never_waited_on():
    settings = Settings(duration=1, cell=None, checkpoints=())
    variants = [Variant(FSM)]
    with pytest.raises(RunFailed) as raised:
        cmp.run_variants(variants, [prepare(FSM)], list(range(6)), settings,
                         FailsUnknownSeed(), chunk=1)  # fmt: skip
    assert raised.value.seed is None and str(raised.value).endswith("boom")


def test_local_processes_name_the_same_failing_run_every_time(write):
    failing = write(FAILING)
    lines = set()
    for _ in range(4):
        result = invoke("compare", failing, "--set", "K=0", "--duration", "2", "--seeds",
                        "0-9", "-j", "2", "--chunk", "1", "--engine", "python")  # fmt: skip
        assert result.exit_code == 1
        lines.add(result.stderr.strip().splitlines()[-1])
    assert len(lines) == 1 and lines.pop().endswith("(seed 0)")


def test_a_failed_run_keeps_its_seed_and_point_across_processes():
    error = SimulationError(Diagnostic("f.yaml", 8, 35, "states.A", "oops"), time=1.0)
    failed = RunFailed.of(error, 4)
    failed.which = 1
    back = pickle.loads(pickle.dumps(failed))  # as a worker process sends it
    assert (back.seed, back.which, back.time) == (4, 1, 1.0)
    assert back.line(["K=1", "K=2"]) == "f.yaml:8:35: states.A: oops (point K=2, seed 4)"
    assert back.line() == "f.yaml:8:35: states.A: oops (seed 4)"


# -- 12, 13: table widths -------------------------------------------------------------------


def test_columns_widens_the_sweep_table_off_a_terminal(monkeypatch):
    monkeypatch.setenv("COLUMNS", "250")
    result = invoke("sweep", BT, "--vary", "SPEED=1,2", *QUICK)
    assert result.exit_code == 0
    faults = [line for line in result.stdout.splitlines() if "never-entered" in line]
    assert len(faults) == 2 and all(line.endswith("CrissCross 1") for line in faults), faults
    assert max(len(line) for line in result.stdout.splitlines()) <= 250


def test_a_big_fsms_table_is_capped_but_json_keeps_everything(tmp_path):
    big = tmp_path / "big.yaml"
    text = subprocess.run([sys.executable, "benchmarks/big_fsm.py", "100"], check=True,
                          capture_output=True, text=True).stdout  # fmt: skip
    big.write_text(text)
    data = json.loads(invoke("compare", str(big), *QUICK, "--json").stdout)["behaviors"][0]
    never = data["never_entered"]
    assert len(data["time_share"]) == 100 and len(never) > caps.NAMES
    table = invoke("compare", str(big), *QUICK)
    assert table.exit_code == 0
    lines = table.stdout.splitlines()
    assert len(lines) < 20 + caps.ROWS and max(map(len, lines)) < 600
    assert f"… {100 - caps.ROWS} more" in table.stdout
    (faults,) = [line for line in lines if "never-entered" in line]
    assert faults.endswith(f"and {len(never) - caps.NAMES} more"), faults


SPACED = "my slow spiral wanderer v2"  # a behavior name with spaces


def fsm_named(path: Path, name: str) -> Path:
    """The shipped FSM, named ``name``, written to ``path``."""
    path.write_text(Path(FSM).read_text().replace("name: roomba-lab-fsm", f"name: {name}"))
    return path


def label_lines(output: str) -> list[list[str]]:
    """compare's table: each behavior's block of lines (blank lines part them), reduced
    to the label cell's text, the first field (fields are 2 or more spaces apart)."""
    lines = output.splitlines()
    rule = next(i for i, line in enumerate(lines) if line.lstrip().startswith("─"))
    body = "\n".join(lines[rule + 1 :]).strip("\n").split("\n\n")[:-1]  # the caption
    return [[re.split(r"\s{2,}", line.strip())[0] for line in block.split("\n")] for block in body]


def whole_or_cut(shown: str, text: str, *, keep_end: bool = False) -> bool:
    """``shown`` is ``text`` on one line: whole, or cut with "…" at its end (a path: at
    its start)."""
    if keep_end:
        return shown == text or (shown.startswith("…") and text.endswith(shown[1:]))
    return shown == text or (shown.endswith("…") and text.startswith(shown[:-1].rstrip()))


@pytest.mark.parametrize("columns", ["80", "200"])
def test_a_behavior_or_file_name_with_spaces_stays_on_its_line(tmp_path, monkeypatch, columns):
    copy = fsm_named(tmp_path / "my fsm copy.yaml", "roomba-lab-fsm")  # told apart by files
    named = fsm_named(tmp_path / "named.yaml", SPACED)
    monkeypatch.setenv("COLUMNS", columns)
    result = invoke("compare", str(copy), FSM, str(named), *QUICK)
    assert result.exit_code == 0
    blocks = label_lines(result.stdout)
    expected = [("roomba-lab-fsm", str(copy)), ("roomba-lab-fsm", FSM), (SPACED, None)]
    assert len(blocks) == len(expected)
    for block, (name, file) in zip(blocks, expected, strict=True):
        assert whole_or_cut(block[0], name), block
        if file is not None:
            assert whole_or_cut(block[1], file, keep_end=True), block
        if columns == "200":  # room for every name: none is cut
            assert block[: 1 + (file is not None)] == [name, *([file] if file else [])]


@pytest.mark.parametrize("columns", ["45", "50", "200"])
def test_sweeps_title_keeps_the_behavior_name_on_one_line(tmp_path, monkeypatch, columns):
    long = f"{SPACED} with a name longer than the table"
    named = fsm_named(tmp_path / "named.yaml", long)
    monkeypatch.setenv("COLUMNS", columns)
    result = invoke("sweep", str(named), "--vary", "MOVE_FORWARD_TIME=1,3", *QUICK)
    assert result.exit_code == 0
    first, second = (line.strip() for line in result.stdout.splitlines()[:2])
    # The name is cut, never the world: " in lab" ends the line at every width.
    assert first.endswith(" in lab") and whole_or_cut(first.removesuffix(" in lab"), long), first
    assert second.startswith("2 points × 1 seed"), second
    assert (first == f"{long} in lab") == (columns == "200")
    if columns == "50":  # the title is the table's width: 50 cells, 7 of them " in lab"
        assert first == long[:42] + "… in lab"


@pytest.mark.parametrize("columns", ["60", "50"])
def test_two_same_named_files_keep_distinct_labels_on_a_narrow_terminal(
    tmp_path, monkeypatch, columns
):
    # Rich shrank the label column to 8 cells, where long.yaml and sub/long.yaml both
    # read "…ng.yaml": the very rows the file line is there to tell apart.
    name = "a very long behavior name with many spaces in it for wrapping"
    (tmp_path / "sub").mkdir()
    fsm_named(tmp_path / "long.yaml", name)
    fsm_named(tmp_path / "sub" / "long.yaml", name)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("COLUMNS", columns)
    result = invoke("compare", "long.yaml", "sub/long.yaml", *QUICK)
    assert result.exit_code == 0, result.output
    (name_a, file_a), (name_b, file_b) = (block[:2] for block in label_lines(result.stdout))
    # Each label line is its text whole or cut with … (a name loses its end, a path its
    # start), and the two files' lines differ. (The exact widths are rich's to choose:
    # they differ by a cell between rich 13.0, the floor, and later versions.)
    for shown in (name_a, name_b):
        assert shown == name or (shown.endswith("…") and name.startswith(shown[:-1])), shown
    for shown, path in ((file_a, "long.yaml"), (file_b, "sub/long.yaml")):
        assert shown == path or (shown.startswith("…") and path.endswith(shown[1:])), shown
    assert file_a != file_b
    # The columns after the label still fit: the faults column is not cropped off.
    lines = result.stdout.splitlines()
    header = " ".join(lines[: next(i for i, line in enumerate(lines) if "─" in line)])
    assert "faul" in header, header


def test_the_fewest_cells_that_keep_paths_apart():
    assert oneline.apart(["long.yaml", "sub/long.yaml"]) == 9  # "long.yaml", "…ong.yaml"
    assert oneline.apart(["a/x.yaml", "b/x.yaml"]) == 8  # whole: at 7 both "…/x.yaml"
    assert oneline.apart(["x/deep/a.yaml", "y/deep/a.yaml", "z.yaml"]) == 13
    assert oneline.apart(["one.yaml", "one.yaml"]) == 1  # a single file: nothing to part
    assert oneline.apart([]) == 0


def test_a_path_too_wide_loses_its_start():
    assert oneline.tail("behaviors/fsm.yaml", 18) == "behaviors/fsm.yaml"
    assert oneline.tail("behaviors/fsm.yaml", 10) == "…/fsm.yaml"
    assert oneline.tail("a/机器人.yaml", 9) == "…人.yaml"  # wide characters count two cells
    assert oneline.tail("abc", 0) == ""


# -- trial 2 (helper-27): sweep's file and its points' problems ----------------------------


def test_sweep_refuses_a_missing_file_as_compare_does():
    for command in (["sweep", "/no/such.yaml", "--vary", "A=1,2"], ["compare", "/no/such.yaml"]):
        result = invoke(*command)
        assert result.exit_code == 2
        assert "File '/no/such.yaml' does not exist." in result.stderr


def test_a_problem_that_only_a_sweep_point_makes_says_which_point():
    result = invoke("sweep", "behaviors/roomba-bt.yaml", "--vary", "CYCLE=0,60", *QUICK)
    assert result.exit_code == 1
    lines = result.stderr.splitlines()
    assert (
        "behaviors/roomba-bt.yaml:72:11: leaves.InFollowRound.when: division by zero"
        + (" (point CYCLE=0)")
        in lines
    )
    assert len(lines) == 3 and all(line.endswith(" (point CYCLE=0)") for line in lines), lines


def test_a_problem_of_several_points_is_reported_once_with_their_count(write):
    path = write("kind: fsm\nname: k\nconstants: {K: 3}\ninitial: A\nstates:\n"
                 "  A: {drive: {linear: 1 / (K * (K - 1))}}\n")  # fmt: skip
    result = invoke("sweep", path, "--vary", "K=0,1,2", *QUICK)
    assert result.exit_code == 1
    assert result.stderr.splitlines() == [
        f"{path}:6:23: states.A.drive.linear: division by zero (point K=0, and 1 more)"
    ]


@pytest.mark.parametrize("script", ["benchmarks/big_fsm.py", "benchmarks/bench.py"])
def test_the_benchmark_scripts_help_has_examples(script):
    shown = subprocess.run([sys.executable, script, "--help"], capture_output=True, text=True)
    assert shown.returncode == 0 and "examples:\n  " in shown.stdout
    assert f"python {script} " in shown.stdout


def test_the_benchmark_shows_commands_as_typed_in_an_activated_environment(monkeypatch):
    """A whole-process row's footnote is the command a reader types: with the README's
    virtual environment inside the checkout activated, ``python`` and ``roombactl``, not
    their paths under .venv/bin; other paths in the checkout are relative to it, even one
    whose name is roombactl (the checkout's own folder)."""
    from bench_files import ROOT, harness

    h = harness()
    venv = ROOT / ".venv" / "bin"
    monkeypatch.setattr(sys, "executable", str(venv / "python"))
    monkeypatch.setattr(h, "roombactl", lambda: [str(venv / "roombactl")])
    argv = [sys.executable, str(ROOT / "benchmarks" / "handwritten.py"), "fsm", "1200000"]
    assert h.shell(argv) == "python benchmarks/handwritten.py fsm 1200000"
    shown = h.shell([str(venv / "roombactl"), "run", str(ROOT / "behaviors" / "fsm.yaml")])
    assert shown == "roombactl run behaviors/fsm.yaml"
    assert h.shell(["ls", str(ROOT / "out" / "roombactl")]) == "ls out/roombactl"


@pytest.mark.parametrize("states", ["0", "-5"])
def test_big_fsm_refuses_a_ring_of_no_states(states):
    made = subprocess.run([sys.executable, "benchmarks/big_fsm.py", states],
                          capture_output=True, text=True)  # fmt: skip
    assert made.returncode == 2 and made.stdout == ""
    assert "states and --repeats must be at least 1" in made.stderr
