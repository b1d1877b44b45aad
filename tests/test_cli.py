"""The command line: exit codes 0/1/2, located errors and never a traceback, help with
examples, JSON/CSV/JSONL for scripts, byte-identical traces for the same seed."""

from __future__ import annotations

import csv
import io
import json
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def test_version_and_help_with_examples():
    assert invoke("--version").output.startswith("roombactl, version ")
    for command in ["validate", "run", "trace"]:
        result = invoke(command, "--help")
        assert result.exit_code == 0
        assert "Example:" in result.output and f"roombactl {command}" in result.output


def test_validate_exit_codes(write):
    assert invoke("validate", "behaviors/fsm.yaml", "behaviors/bt.yaml").exit_code == 0
    bad = write(
        "kind: fsm\nname: x\ninitial: A\nstates: {A: {transitions: [{when: t >, to: A}]}}\n"
    )
    result = invoke("validate", bad)
    assert result.exit_code == 1
    assert f"{bad}:4:" in result.output and "invalid expression" in result.output
    assert invoke("validate").exit_code == 2  # no file: usage error
    assert invoke("run", "behaviors/fsm.yaml", "--bogus").exit_code == 2


def test_validate_says_a_shared_files_mistake_once(tmp_path):
    """A world file given beside a behavior that uses it: its mistakes were printed twice
    (once through the behavior, once as itself), and twice in --json (review 68)."""
    (tmp_path / "w.yaml").write_text(
        "kind: world\nname: w\nroom: {width: -1, height: 4}\n", encoding="utf-8"
    )
    (tmp_path / "b.yaml").write_text(
        "kind: fsm\nname: b\nworld: w.yaml\ninitial: A\nstates: {A: {}}\n", encoding="utf-8"
    )
    b, w = str(tmp_path / "b.yaml"), str(tmp_path / "w.yaml")
    result = CliRunner().invoke(main, ["validate", b, w])
    assert result.exit_code == 1
    line = f"{w}:3:15: room.width: must be from 0.1 to 10000 m, got -1"
    # (the behavior's own line, at its world: key, says why it is not checked)
    own = f"{b}:3:1: world: world file 'w.yaml' is invalid (1 error in it): this behavior cannot be checked"
    assert result.output.splitlines() == [line, own]  # (neither file is ok)
    found = json.loads(CliRunner().invoke(main, ["validate", "--json", b, w]).stdout)
    assert [(d["file"], d["line"], d["col"]) for d in found] == [(w, 3, 15), (b, 3, 1)]


HOSTILE_FILES = {
    "empty.yaml": b"",
    "garbage.yaml": bytes(range(256)) * 4,
    "list.yaml": b"- 1\n- 2\n",
    "scalar.yaml": b"42\n",
    "tabs.yaml": b"kind: fsm\n\tname: x\n",
    "unclosed.yaml": b"kind: fsm\nstates: {A: [\n",
    "bomb.yaml": b"a: &a [x,x,x,x,x,x,x,x,x]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a]\n"
    b"c: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b]\nd: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c]\n"
    b"e: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: &f [*e,*e,*e,*e,*e,*e,*e,*e,*e]\n"
    b"g: [*f,*f,*f,*f,*f,*f,*f,*f,*f]\n",
    "evil.yaml": b"kind: fsm\nname: e\ninitial: A\nstates:\n  A:\n    drive:\n"
    b"      linear: \"__import__('os').system('touch /tmp/pwned')\"\n",
}


@pytest.mark.parametrize("name", sorted(HOSTILE_FILES))
def test_hostile_files_get_located_errors_not_tracebacks(tmp_path, name):
    path = tmp_path / name
    path.write_bytes(HOSTILE_FILES[name])
    for command in (["validate"], ["run"], ["trace"]):
        proc = subprocess.run(
            [sys.executable, "-m", "roombactl", *command, str(path)],
            capture_output=True, text=True, timeout=30,
        )  # fmt: skip
        assert proc.returncode == 1, (command, proc.stderr)
        assert "Traceback" not in proc.stderr
        first = proc.stderr.splitlines()[0]
        file, line, col, _ = first.split(":", 3)
        assert file == str(path) and line.isdigit() and col.isdigit()


def test_unknown_set_is_a_usage_error():
    result = invoke("run", "behaviors/fsm.yaml", "--set", "FORWARD_SPED=1")
    assert result.exit_code == 2 and "did you mean 'FORWARD_SPEED'" in result.output
    result = invoke("run", "behaviors/fsm.yaml", "--set", "novalue")
    assert result.exit_code == 2


def test_run_json_summary():
    result = invoke("run", "behaviors/fsm.yaml", "--duration", "30", "--seed", "2", "--json")
    summary = json.loads(result.stdout)
    assert summary["steps"] == 1800 and summary["seed"] == 2
    assert {s["name"] for s in summary["states"]} == {
        "MoveForward",
        "MoveInSpiral",
        "GoBack",
        "Rotate",
    }
    assert sum(s["time"] for s in summary["states"]) == pytest.approx(30)
    for key in ["transitions", "bumps", "distance", "final_pose", "wall_time", "real_time_factor"]:
        assert key in summary


def test_set_changes_the_run():
    base = json.loads(invoke("run", "behaviors/fsm.yaml", "--duration", "2", "--json").stdout)
    slow = json.loads(
        invoke(
            "run", "behaviors/fsm.yaml", "--duration", "2", "--json", "--set", "FORWARD_SPEED=0.25"
        ).output
    )
    assert slow["distance"] == pytest.approx(base["distance"] / 2)


def test_trace_csv_columns_and_rows():
    result = invoke("trace", "behaviors/fsm.yaml", "--duration", "1", "--format", "csv")
    rows = list(csv.reader(io.StringIO(result.stdout)))
    assert rows[0] == ["step", "t", "x", "y", "theta", "v", "w", "bumper", "active"]
    assert len(rows) == 61
    assert rows[1][:3] == ["0", "0.0", "3.2"] and rows[1][-1] == "MoveForward"


def test_trace_jsonl_then_replay(tmp_path):
    out = tmp_path / "t.jsonl"
    assert (
        invoke(
            "trace", "behaviors/bt.yaml", "--duration", "40", "--format", "jsonl", "-o", str(out)
        ).exit_code
        == 0
    )
    lines = out.read_text().splitlines()
    assert json.loads(lines[0])["roombactl_trace"] == 1
    step = json.loads(lines[1])
    assert list(step) == ["step", "t", "x", "y", "theta", "v", "w", "bumper", "active"]
    assert len(lines) == 1 + 2400 + 1  # the header, the steps, the trailer
    trailer = json.loads(lines[-1])
    assert (trailer["interrupted"], trailer["finished"], trailer["steps"]) == (False, False, 2400)
    table = invoke("trace", str(out))
    assert table.exit_code == 0 and "GoBack" in table.output


def test_run_trace_out_matches_trace_jsonl(tmp_path):
    a, b = tmp_path / "a.jsonl", tmp_path / "b.jsonl"
    invoke("run", "behaviors/fsm.yaml", "--duration", "60", "--seed", "4", "--trace-out", str(a))
    invoke(
        "trace",
        "behaviors/fsm.yaml",
        "--duration",
        "60",
        "--seed",
        "4",
        "--format",
        "jsonl",
        "-o",
        str(b),
    )
    assert a.read_bytes() == b.read_bytes()


def test_traces_are_byte_identical_for_the_same_seed(tmp_path):
    outputs = []
    for name in ["1.csv", "2.csv"]:
        path = tmp_path / name
        invoke(
            "trace",
            "behaviors/bt.yaml",
            "--duration",
            "120",
            "--seed",
            "9",
            "--format",
            "csv",
            "-o",
            str(path),
        )
        outputs.append(path.read_bytes())
    assert outputs[0] == outputs[1]


def test_trace_table_shows_events():
    result = invoke("trace", "behaviors/fsm.yaml", "--duration", "40")
    assert "t > MOVE_FORWARD_TIME → MoveInSpiral" in result.output
    assert "bumper → GoBack" in result.output
    sampled = invoke("trace", "behaviors/fsm.yaml", "--duration", "10", "--every", "2")
    assert sampled.output.count("MoveInSpiral") >= 3
    # --every's range is said in full: a huge interval is refused for being huge.
    for every in ("0", "1e9"):
        wrong = invoke("trace", "behaviors/fsm.yaml", "--duration", "2", "--every", every)
        assert wrong.exit_code == 2
        assert "--every: must be a positive number of seconds, below 1e9" in wrong.output


def test_bad_jsonl_trace(tmp_path):
    bad = tmp_path / "x.jsonl"
    bad.write_text("not json\n")
    result = invoke("trace", str(bad))
    assert result.exit_code == 1 and result.output.startswith(f"{bad}:1:")


def test_every_bad_set_is_reported_at_once():
    """Once only the first: mending it showed the next."""
    result = invoke("run", "behaviors/fsm.yaml", "--set", "NOPE=1", "--set", "FORWARD_SPEED=nan",
                    "--set", "GO_BACK_TIME=1e400", "--duration", "1")  # fmt: skip
    assert result.exit_code == 2
    (error,) = [line for line in result.output.splitlines() if line.startswith("Error:")]
    assert error.startswith("Error: --set NOPE: unknown constant (constants: MOVE_FORWARD_TIME")
    assert error.endswith("; --set FORWARD_SPEED=nan: nan is not a number: a value must be "
                          "finite; --set GO_BACK_TIME=1e400: must be a finite number, got inf")  # fmt: skip


def test_bad_duration():
    assert invoke("run", "behaviors/fsm.yaml", "--duration", "-1").exit_code == 2
    assert invoke("run", "behaviors/fsm.yaml", "--duration", "nan").exit_code == 2


@pytest.mark.parametrize("command", ["run", "trace", "plot", "compare", "sweep"])
@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("5e8", "must be greater than 0 and at most 1e+06 s, got 5e+08"),
        ("inf", "must be a finite number of seconds, got inf"),
        ("2e5", "200000 s at dt = 0.0001 s is 2e+09 steps, more than 100,000,000"),
    ],
)
def test_duration_has_the_range_of_a_files_sim_duration(command, value, message, write):
    """--duration once took up to 1e9 s, 3e10 steps at dt = 1/60 s, a run that ran on and
    on, when a file's sim.duration stops at 1e6 s and 100,000,000 steps (engine.limits)."""
    fine = write("kind: fsm\nname: fine\nsim: {dt: 0.0001}\nrobot: {max_linear_speed: 0.3}\n"
                 "initial: A\nstates: {A: {drive: {linear: 0.1}}}\n")  # fmt: skip
    extra = {"sweep": ["--vary", "K=1,2"], "plot": ["-o", "x.png"]}.get(command, [])
    if command == "sweep":
        fine = write(Path(fine).read_text().replace("sim:", "constants: {K: 1}\nsim:"))
    result = invoke(command, fine, *extra, "--duration", value)
    assert result.exit_code == 2, result.output
    where = f"{fine}: " if command in ("compare", "sweep") and value == "2e5" else ""
    assert f"Invalid value for --duration: {where}{message}" in result.output


def test_plots_window_end_is_checked_as_a_duration(write):
    """Without --duration the window's END is the run's: it once got the range check only,
    and a too-short or too-long one was a traceback."""
    short = invoke("plot", "behaviors/fsm.yaml", "--window", "0:0.001", "-o", "x.png")
    assert short.exit_code == 2, short.output
    assert ("Invalid value for --window: END 0.001 s is shorter than one step "
            "(dt = 0.0166667 s)") in short.output  # fmt: skip
    fine = write("kind: fsm\nname: fine\nsim: {dt: 0.001}\ninitial: A\n"
                 "states: {A: {drive: {linear: 0.1}}}\n")  # fmt: skip
    long = invoke("plot", fine, "--window", "0:200000", "-o", "x.png")
    assert long.exit_code == 2, long.output
    assert ("Invalid value for --window: END 200000 s at dt = 0.001 s is 2e+08 steps, more "
            "than 100,000,000") in long.output  # fmt: skip


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["run", "--seed", "-1"], "Invalid value for --seed: must be from 0 to "
                                  "9223372036854775807, got -1"),
        (["trace", "--seed", str(2**63)], "Invalid value for --seed: must be from 0 to "
                                          "9223372036854775807, got 9223372036854775808"),
        (["compare", "--seeds", f"0,{2**63}"], "Invalid value for --seeds: bad seed "
         "9223372036854775808: must be from 0 to 9223372036854775807"),
    ],
)  # fmt: skip
def test_seeds_have_the_range_of_a_files_sim_seed(args, message):
    result = invoke(args[0], "behaviors/fsm.yaml", *args[1:], "--duration", "1")
    assert result.exit_code == 2 and message in result.output, result.output


def test_run_notes_the_static_warnings_on_stderr():
    """A student who only runs and sees faults learns that the checks explain them (trial
    83 #14): one line on stderr after the summary, naming the checks; none for a file they
    pass, nor for a run without faults."""
    from click.testing import CliRunner

    result = CliRunner().invoke(
        main, ["run", "tests/fixtures/bt_all_sequences.yaml", "--duration", "120"]
    )
    assert result.exit_code == 0 and "stuck in" in result.stdout
    assert result.stderr.splitlines()[-1] == (
        "note: 2 warnings from the static checks (unhandled-failure): "
        "`roombactl validate tests/fixtures/bt_all_sequences.yaml` shows them"
    )
    clean = CliRunner().invoke(main, ["run", "behaviors/fsm.yaml", "--duration", "120"])
    assert clean.exit_code == 0 and "static checks" not in clean.stderr


def test_the_note_needs_faults_and_quotes_the_file(tmp_path):
    """A file the checks warn about but whose run shows no fault gets no note (review 93
    #14); a path with a space is quoted, and --set values are said to be left out (#16)."""
    from pathlib import Path

    from click.testing import CliRunner

    text = Path("behaviors/fsm.yaml").read_text(encoding="utf-8")
    unused = tmp_path / "unused const.yaml"  # an unused constant: a warning, no fault
    unused.write_text(text.replace("constants:\n", "constants:\n  SPARE: 1\n", 1))
    quiet = CliRunner().invoke(main, ["run", str(unused), "--duration", "60"])
    assert quiet.exit_code == 0 and "⚠" not in quiet.stdout
    assert "static checks" not in quiet.stderr
    spaced = tmp_path / "all sequences.yaml"
    spaced.write_text(Path("tests/fixtures/bt_all_sequences.yaml").read_text(encoding="utf-8"))
    args = ["run", str(spaced), "--duration", "120", "--set", "GO_BACK_TIME=0.5"]
    noted = CliRunner().invoke(main, args)
    assert noted.stderr.splitlines()[-1] == (
        "note: 2 warnings from the static checks (unhandled-failure): "
        f"`roombactl validate '{spaced}'` shows them (with the file's own constants)"
    )
