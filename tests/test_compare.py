"""compare: the same output whatever --jobs is, one row per behavior, JSON/CSV for
scripts, every bad file reported before any run."""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from fractions import Fraction
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import prepare
from roombactl.sim.compare import (
    Settings,
    Stat,
    Variant,
    default_checkpoints,
    parse_seeds,
    run_all,
    run_chunk,
    run_one,
    seeds_text,
)
from roombactl.sim.executors import make_executor

FILES = ["behaviors/fsm.yaml", "behaviors/bt.yaml"]


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_parse_seeds():
    assert parse_seeds("0-9") == list(range(10))
    assert parse_seeds("3,1,1,5-6") == [1, 3, 5, 6]
    for bad in ["", "a", "5-2", "-1", "1-"]:
        with pytest.raises(ValueError):
            parse_seeds(bad)


def test_seeds_text_is_the_shortest_range():
    assert seeds_text([0, 1, 2, 5]) == "0-2,5"
    assert seeds_text([7]) == "7"
    assert seeds_text(list(range(100))) == "0-99"
    assert parse_seeds(seeds_text([1, 3, 4, 5, 9])) == [1, 3, 4, 5, 9]


def test_default_checkpoints():
    assert default_checkpoints(600) == (60.0, 300.0, 600.0)
    assert default_checkpoints(100) == (60.0, 100.0)
    assert default_checkpoints(100, [10, 500]) == (10.0, 100.0)


def test_same_output_whatever_the_processes_and_the_chunks():
    args = ["compare", *FILES, "--seeds", "0-4", "--duration", "40", "--json"]
    runs = [("--jobs", "1"), ("--jobs", "2"), ("--jobs", "3"), ("-j", "2", "--chunk", "1"),
            ("-j", "1", "--chunk", "3"), ("-j", "2", "--chunk", "100")]  # fmt: skip
    outputs = [invoke(*args, *extra).stdout for extra in runs]
    assert all(out == outputs[0] for out in outputs)
    data = json.loads(outputs[0])
    assert data["complete"] is True and data["runs_done"] == data["runs_total"] == 10
    assert [b["behavior"] for b in data["behaviors"]] == ["roomba-lab-fsm", "roomba-lab-bt"]
    assert [b["runs"] for b in data["behaviors"]] == [5, 5]
    assert data["seeds"] == "0-4" and data["seed_count"] == 5


def test_runs_in_parallel_equal_single_runs():
    settings = Settings(duration=30, checkpoints=(10.0, 30.0))
    outcome = run_all(FILES, [0, 5], settings, jobs=2)
    assert outcome.complete and outcome.done == 4
    fsm = prepare("behaviors/fsm.yaml")
    single = run_one(fsm, 5, settings)
    assert run_chunk(fsm, [0, 5], settings)[1] == single
    assert single["checkpoints"]["30"] == single["coverage"]
    row = outcome.aggregates[0]
    assert row.checkpoints["30"].max == max(
        single["coverage"], run_one(fsm, 0, settings)["coverage"]
    )


def test_aggregates_against_a_plain_reference():
    settings = Settings(duration=20, checkpoints=(20.0,))
    fsm = prepare("behaviors/fsm.yaml")
    runs = run_chunk(fsm, [0, 1, 2], settings)
    (row,) = run_all(["behaviors/fsm.yaml"], [0, 1, 2], settings, jobs=1).aggregates
    values = [r["coverage"] for r in runs]
    stats = row.checkpoints["20"].to_json()
    assert stats["min"] == round(min(values), 4)
    assert stats["max"] == round(max(values), 4)
    assert stats["mean"] == round(math.fsum(values) / 3, 4)
    assert sum(row.time_share.values()) == pytest.approx(1.0, abs=1e-5)
    assert row.bumps.max == max(r["bumps"] for r in runs)
    assert row.runs == 3


def test_running_mean_is_exact_in_any_order():
    values = [1e16, 1.0, -1e16, 0.1, 0.2, 0.3] * 50
    forward, backward = Stat(), Stat()
    for v in values:
        forward.add(v)
    for v in reversed(values):
        backward.add(v)
    exact = float(sum(Fraction(v) for v in values) / len(values))
    assert forward.to_json() == backward.to_json()
    assert forward.to_json()["mean"] == round(exact, 4)
    assert (forward.min, forward.max) == (min(values), max(values))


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


def test_no_coverage_keeps_every_other_figure():
    args = ["compare", "behaviors/fsm.yaml", "--seeds", "0-2", "--duration", "30", "--json"]
    with_cov = json.loads(invoke(*args).stdout)["behaviors"][0]
    data = json.loads(invoke(*args, "--no-coverage").stdout)
    without = data["behaviors"][0]
    assert data["coverage"] is False and data["cell"] is None and data["checkpoints"] == []
    assert without["coverage"] == {} and without["over_time"]["runs"] == 0
    for key in ("bumps", "distance", "time_share", "diagnostics", "never_entered", "runs"):
        assert without[key] == with_cov[key], key
    table = invoke(*args[:-1], "--no-coverage").stdout
    assert "cov %" not in table and "roomba-lab-fsm" in table
    result = invoke(*args[:-1], "--no-coverage", "--plot", "x.png")
    assert result.exit_code == 2 and "needs coverage" in result.stderr


def test_the_world_is_recorded_everywhere(monkeypatch, tmp_path):
    import roombactl.sim.observe.plot as plotting

    base = ["compare", "behaviors/fsm.yaml", "--seeds", "0-1", "--duration", "10"]
    base += ["--world", "furnished-lab"]
    data = json.loads(invoke(*base, "--json").stdout)
    assert data["world"] == "furnished-lab"
    assert data["behaviors"][0]["world"] == "furnished-lab"
    rows = list(csv.DictReader(io.StringIO(invoke(*base, "--csv").stdout)))
    assert {r["world"] for r in rows} == {"furnished-lab"}
    assert "world furnished-lab" in invoke(*base).stdout
    titles = []
    monkeypatch.setattr(plotting, "draw_compare", lambda c, out, title="": titles.append(title))
    assert invoke(*base, "--plot", str(tmp_path / "c.png")).exit_code == 0
    assert "furnished-lab" in titles[0]
    lab = json.loads(invoke(*base[:-2], "--json").stdout)
    assert lab["world"] == "lab"


def test_the_fault_column_names_the_states_never_entered():
    # 10 s of the lab FSM: no bump on seeds 0-1, so GoBack and Rotate never run.
    args = ["compare", "behaviors/fsm.yaml", "--seeds", "0-1", "--duration", "10"]
    data = json.loads(invoke(*args, "--json").stdout)["behaviors"][0]
    assert data["diagnostics"] == {"never-entered": 2}
    assert data["never_entered"] == {"GoBack": 2, "Rotate": 2}
    assert "never-entered 2/2: GoBack 2, Rotate 2" in invoke(*args).stdout
    rows = list(csv.DictReader(io.StringIO(invoke(*args, "--csv").stdout)))
    assert rows[0]["never_entered"] == "GoBack;Rotate"


def test_out_writes_a_line_per_run_in_order(tmp_path):
    out = tmp_path / "runs.jsonl"
    args = ["compare", *FILES, "--seeds", "0-2", "--duration", "10", "--set", "FORWARD_SPEED=0.3"]
    result = invoke(*args, "-j", "2", "--chunk", "1", "--out", str(out), "--csv")
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert [(r["file"], r["seed"]) for r in lines] == [(f, s) for f in FILES for s in (0, 1, 2)]
    assert all(r["set"] == {"FORWARD_SPEED": "0.3"} for r in lines)
    rows = list(csv.DictReader(io.StringIO(result.stdout)))
    assert [float(r["distance"]) for r in rows] == [r["distance"] for r in lines]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["runs.jsonl"]  # no temp file left
    again = tmp_path / "again.jsonl"
    invoke(*args, "-j", "1", "--out", str(again))
    assert again.read_bytes() == out.read_bytes()


def test_a_failing_run_leaves_no_output(write, tmp_path):
    # Divides by zero once the timer passes 1 s: valid, then fails at run time.
    bad = write(
        """
        kind: fsm
        name: fails
        initial: A
        states:
          A:
            drive: {linear: 0.2, angular: 1 / (1 - min(t, 1))}
        """
    )
    (tmp_path / "out").mkdir()
    out = tmp_path / "out" / "runs.jsonl"
    result = CliRunner().invoke(
        main, ["compare", bad, "--seeds", "0-1", "--duration", "5", "--out", str(out)]
    )
    assert result.exit_code == 1
    assert f"{bad}:" in result.stderr and "Traceback" not in result.output
    assert list((tmp_path / "out").iterdir()) == []


def test_out_must_be_jsonl():
    result = invoke("compare", "behaviors/fsm.yaml", "--out", "runs.csv")
    assert result.exit_code == 2 and "--out" in result.stderr


def test_executor_options_are_checked(monkeypatch):
    result = invoke("compare", "behaviors/fsm.yaml", "--address", "tcp://127.0.0.1:1")
    assert result.exit_code == 2 and "--executor dask" in result.stderr
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if not installed
    result = invoke("compare", "behaviors/fsm.yaml", "--seeds", "0", "--executor", "dask")
    assert result.exit_code == 2
    assert "pip install 'roombactl[dask]'" in result.stderr
    with pytest.raises(Exception, match="tcp://HOST:PORT"):
        make_executor("dask", address="127.0.0.1:8786")


def _interrupt(args, out, tmp_path):
    """Start a long compare, wait until its first runs are written, then Ctrl-C it the
    way a terminal does: SIGINT to the whole process group."""
    import os
    import signal
    import subprocess
    import time

    import roombactl

    # The folder that holds the roombactl package under test (installed or a source tree).
    package_parent = str(Path(roombactl.__file__).absolute().parent.parent)
    env = {**os.environ, "PYTHONPATH": package_parent}
    proc = subprocess.Popen(
        [sys.executable, "-m", "roombactl", "compare", *args, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
        env=env,
    )
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            # (the --out file is written to a hidden ".runs.jsonl.*.part" beside it, then
            # renamed: sim.outputs)
            temps = [p for p in tmp_path.iterdir() if p.name.endswith(".part")]
            if temps and temps[0].read_text().count("\n") >= 1:
                break
            time.sleep(0.1)
        os.killpg(proc.pid, signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    return proc.returncode, stdout.decode(), stderr.decode()


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_exits_130_with_partial_figures_marked(jobs, tmp_path):
    out = tmp_path / "runs.jsonl"
    args = ["behaviors/fsm.yaml", "--seeds", "0-99999", "--duration", "300", "--json"]
    code, stdout, stderr = _interrupt([*args, "-j", jobs, "--chunk", "1"], out, tmp_path)
    assert code == 130
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    assert "interrupted" in stderr
    data = json.loads(stdout)
    assert data["complete"] is False and data["runs_total"] == 100_000
    assert 1 <= data["runs_done"] < 100_000
    assert data["behaviors"][0]["runs"] == data["runs_done"]
    lines = [json.loads(line) for line in out.read_text().splitlines()]
    assert lines[-1] == {"partial": True, "complete": False, "runs_done": data["runs_done"],
                         "runs_total": 100_000}  # fmt: skip
    runs = lines[:-1]
    assert [r["seed"] for r in runs] == list(range(len(runs)))
    assert len(runs) == data["runs_done"]
    assert all(r["steps"] == 18000 for r in runs)  # no run cut short is counted


@pytest.mark.parametrize("command", ["compare", "sweep"])
def test_an_error_a_ctrl_c_caused_is_still_an_interrupt(command, tmp_path, monkeypatch):
    """A library that a Ctrl-C interrupts half-way may raise its own error instead of the
    KeyboardInterrupt (numba, caching a loop it was compiling: "no compiled object yet").
    Once a Ctrl-C was requested, that is an interrupt: exit 130, figures marked partial,
    the --out file ended with its partial trailer, no traceback. Without a Ctrl-C the same
    error is an error."""
    from roombactl.sim import compare, interrupts

    def interrupted_compile(prepared, settings):
        monkeypatch.setattr(interrupts, "_requested", True)
        raise RuntimeError("no compiled object yet for <Library 'run'>")

    monkeypatch.setattr(compare, "warm_up", interrupted_compile)
    out = tmp_path / "runs.jsonl"
    target = ["--vary", "FORWARD_SPEED=0.3,0.4"] if command == "sweep" else []
    args = [command, "behaviors/fsm.yaml", *target, "--seeds", "0-3", "--duration", "5"]
    result = CliRunner().invoke(main, [*args, "--json", "--out", str(out), "-j", "1"])
    assert result.exit_code == 130, result.output
    assert "Traceback" not in result.output and "RuntimeError" not in result.output
    data = json.loads(result.stdout)
    assert data["complete"] is False and data["runs_done"] == 0
    assert json.loads(out.read_text().splitlines()[-1])["partial"] is True

    monkeypatch.setattr(interrupts, "_requested", False)
    monkeypatch.setattr(compare, "warm_up", lambda p, s: (_ for _ in ()).throw(RuntimeError("x")))
    result = CliRunner().invoke(main, [*args, "--json", "-j", "1"])
    assert result.exit_code != 130 and isinstance(result.exception, RuntimeError)


def test_a_ctrl_c_with_one_job_loses_at_most_the_chunk_it_cuts_short(monkeypatch):
    """In process (-j 1) a chunk is 4 seeds: a Ctrl-C in the middle of seed 6 keeps the
    finished chunk of seeds 0-3, folded and written, not 0 of a 50-seed chunk."""
    from roombactl.sim import compare

    real = compare.run_one

    def interrupted_at_six(prepared, seed, settings):
        if seed == 6:
            raise KeyboardInterrupt
        return real(prepared, seed, settings)

    monkeypatch.setattr(compare, "run_one", interrupted_at_six)
    executor = make_executor("local", jobs=1)
    assert executor.chunk == 4
    file = "behaviors/fsm.yaml"
    variants = [Variant(file, ())]
    settings = Settings(duration=2.0, cell=None, checkpoints=(), engine="python")
    rows = []
    outcome = compare.run_variants(
        variants, [prepare(file)], list(range(200)), settings, executor,
        sinks=[lambda which, row: rows.append(row["seed"])],
    )  # fmt: skip
    assert outcome.interrupted and outcome.done == 4 and rows == [0, 1, 2, 3]


@pytest.mark.parametrize("policy", ["python", "installed"])
def test_a_ctrl_c_while_a_chunk_is_folded_in_never_splits_it(policy, monkeypatch):
    """A Ctrl-C that arrives while a chunk's rows are written and folded in is held back
    until the chunk is whole: the runs written, the runs folded in and the count agree
    (CI once saw 5 runs in the figures and 4 in runs_done). With Python's own handler (the
    API) and under the command line's policy (interrupts.install) alike, the comparison
    still stops there, marked interrupted."""
    import signal

    from roombactl.sim import compare, interrupts

    previous = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(interrupts, "_requested", False)
    if policy == "installed":
        interrupts.install()
    else:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    rows = []

    def sink(which, row):
        rows.append(row["seed"])
        if row["seed"] == 5:  # the second row of the second chunk (seeds 4-7)
            signal.raise_signal(signal.SIGINT)

    file = "behaviors/fsm.yaml"
    settings = Settings(duration=2.0, cell=None, checkpoints=(), engine="python")
    try:
        outcome = compare.run_variants(
            [Variant(file, ())], [prepare(file)], list(range(40)), settings,
            make_executor("local", jobs=1), sinks=[sink],
        )  # fmt: skip
    finally:
        signal.signal(signal.SIGINT, previous)
    assert outcome.interrupted
    assert rows == list(range(8))
    assert outcome.done == 8 and outcome.aggregates[0].runs == 8
    assert interrupts.requested() is (policy == "installed")


def test_a_lost_executor_keeps_the_runs_folded_in_and_the_api_raises(monkeypatch):
    """Losing the executor ends a comparison as a Ctrl-C does: the chunks folded in are
    kept, the outcome says it is not complete and why (the CLI prints those figures,
    marked partial, and exits 1); the Python API's run_all raises ExecutorLost instead of
    returning figures that look whole."""
    from roombactl.engine.errors import ExecutorLost
    from roombactl.sim import compare
    from roombactl.sim.executors import InProcess

    class LosesItsWorkers(InProcess):
        def next_done(self):
            if self.handed:
                raise ExecutorLost("lost the Dask workers at tcp://x:1: gone")
            self.handed += 1
            return super().next_done()

    def executor():
        made = LosesItsWorkers()
        made.handed = 0
        return made

    file = "behaviors/fsm.yaml"
    settings = Settings(duration=2.0, cell=None, checkpoints=(), engine="python")
    rows = []
    outcome = compare.run_variants(
        [Variant(file, ())], [prepare(file)], list(range(12)), settings, executor(),
        sinks=[lambda which, row: rows.append(row["seed"])],
    )  # fmt: skip
    assert outcome.lost == "lost the Dask workers at tcp://x:1: gone"
    assert not outcome.complete and not outcome.interrupted
    assert rows == [0, 1, 2, 3] and outcome.done == 4 and outcome.aggregates[0].runs == 4
    assert outcome.status() == {"complete": False, "runs_done": 4, "runs_total": 12}
    assert outcome.caption() == "executor lost: 4 of 12 runs; figures so far"
    with pytest.raises(ExecutorLost, match="lost the Dask workers"):
        compare.run_all([file], list(range(12)), settings, executor=executor())


@pytest.mark.parametrize("command", ["compare", "sweep"])
def test_a_lost_executor_prints_the_partial_figures_and_exits_1(command, tmp_path, monkeypatch):
    from roombactl.engine.errors import ExecutorLost
    from roombactl.sim.executors import InProcess

    real, handed = InProcess.next_done, []

    def loses_its_workers(self):
        if handed:
            raise ExecutorLost("lost the Dask workers at tcp://x:1: gone")
        handed.append(1)
        return real(self)

    monkeypatch.setattr(InProcess, "next_done", loses_its_workers)
    out = tmp_path / "runs.jsonl"
    target = ["--vary", "FORWARD_SPEED=0.3,0.4"] if command == "sweep" else []
    total = 20 if command == "sweep" else 10
    args = [command, "behaviors/fsm.yaml", *target, "--seeds", "0-9", "--duration", "2",
            "-j", "1", "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(main, [*args, "--json"])
    assert result.exit_code == 1, result.output
    assert result.stderr.splitlines() == [
        f"Error: lost the Dask workers at tcp://x:1: gone: 4 of {total} runs done, figures are "
        f"partial; {out} holds the runs so far"
    ]
    data = json.loads(result.stdout)
    assert (data["complete"], data["runs_done"], data["runs_total"]) == (False, 4, total)
    lines = out.read_text().splitlines()
    assert len(lines) == 5 and json.loads(lines[-1])["partial"] is True
    handed.clear()
    table = CliRunner().invoke(main, args)
    assert table.exit_code == 1
    assert f"executor lost: 4 of {total} runs;" in table.stdout


def test_titles_count_in_the_singular_for_one():
    from roombactl.sim.compare import counted

    assert [counted(n, "seed") for n in (0, 1, 2, 1000)] == [
        "0 seeds", "1 seed", "2 seeds", "1000 seeds"
    ]  # fmt: skip
    one = CliRunner().invoke(
        main, ["compare", "behaviors/fsm.yaml", "--seeds", "3", "--duration", "2"]
    )
    assert "1 seed (3) · 2 s each" in one.output
    sweep = CliRunner().invoke(
        main, ["sweep", "behaviors/fsm.yaml", "--vary", "FORWARD_SPEED=0.3", "--seeds", "3",
               "--duration", "2"],
    )  # fmt: skip
    assert "1 point × 1 seed (3) · 2 s each" in sweep.output


def test_a_composed_behaviors_repeated_leaves_are_two_shares_not_one():
    # clean-and-dock includes escape.yaml twice: both instances have a leaf GoBack.
    from types import SimpleNamespace

    from roombactl.sim.compare import reduce_run

    names = ["Work", "Work/escape/GoBack", "GoHome", "GoHome/escape_home/GoBack", "Dock"]
    result = SimpleNamespace(
        extras={},
        steps=10,
        names=names,
        is_leaf=[False, True, False, True, True],
        occupancy=[0, 3, 0, 7, 0],
        entries=[1, 1, 1, 1, 0],
        behavior="b",
        world="lab",
        bumps=0,
        distance=0.0,
        transitions=0,
    )
    row = reduce_run("b.yaml", 0, result)
    assert row["time_share"] == {"escape/GoBack": 0.3, "escape_home/GoBack": 0.7, "Dock": 0.0}
    assert row["never_entered"] == ["Dock"]


def test_one_seeds_table_has_no_range_under_its_figures():
    """With one seed, a whole-number range under a one-decimal mean read as a contradiction
    (19.6 over "20–20", trial 83 #12): no range then, and the caption says so."""
    from click.testing import CliRunner
    from roombactl.cli import main

    one = CliRunner().invoke(main, ["compare", FILES[0], "--seeds", "1", "--duration", "60"])
    assert one.exit_code == 0, one.output
    assert "–" not in one.stdout.replace("min–max", "")
    assert "the figures of the one seed" in one.stdout
    assert " 2  " in one.stdout.splitlines()[5] and "2.0" not in one.stdout  # a count
    two = CliRunner().invoke(main, ["compare", FILES[0], "--seeds", "1-2", "--duration", "60"])
    assert "20–24" in two.stdout and "mean, and min–max over the seeds" in two.stdout
    assert "27–27" not in two.stdout  # (distances 27.x m: their range reads as one number)


def test_a_range_whose_ends_read_the_same_is_left_out():
    """min 19.6, max 20.4 read "20–20" (review 93 #18): what is compared is what is shown."""
    from roombactl.sim.compare import _span

    assert _span(19.6, 20.4) == "" and _span(19.6, 21.0) == "20–21"
    assert _span(3, 3, "g") == "" and _span(3, 5, "g") == "3–5"
