"""A JSONL trace read back: its trailer says how the run ended (finished, interrupted or
neither, and where), and replaying it renders the table the run's own trace showed,
trees' leaf outcomes included. Older traces (no ``events``, a trailer only when cut
short) still replay."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner
from roombactl.cli import main

# Ends in its final state Home on its 4th step (t = 1.5 s), well before its duration.
DOCKS = (
    "kind: fsm\nname: docks\nsim: {dt: 0.5, duration: 10}\ninitial: Go\nstates:\n"
    "  Go: {drive: {linear: 0.2, angular: 0}, transitions: [{when: t > 1, to: Home}]}\n"
    "  Home: {final: success}\n"
)


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def table_rows(output: str) -> list[str]:
    """The table without its title (a replay is titled by its file) and the run's
    warnings (a replay has no diagnostics)."""
    lines = [line.rstrip() for line in output.splitlines()]
    return [line for line in lines[1:] if line and not line.startswith("⚠")]


@pytest.mark.parametrize("engine", ["python", "fast"])
def test_a_run_that_reached_its_final_state_is_finished_not_interrupted(write, tmp_path, engine):
    if engine == "fast":
        pytest.importorskip("numba")
    path, out = write(DOCKS), tmp_path / "docks.jsonl"
    result = invoke("run", path, "--engine", engine, "--trace-out", str(out), "--json")
    summary = json.loads(result.output)
    assert (result.exit_code, summary["interrupted"]) == (0, False)
    assert summary["trace_out"] == {"path": str(out), "complete": True, "steps": 4}
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + 4 + 1  # header, the 4 steps run (of 20), trailer
    assert json.loads(lines[-1]) == {
        "roombactl_trace_end": 1,
        "interrupted": False,
        "finished": True,
        "steps": 4,
        "x": pytest.approx(3.6),
        "y": 2.4,
        "theta": 0.0,
    }  # fmt: skip  (the lab's start is (3.2, 2.4); 4 steps of 0.2 m/s · 0.5 s)
    replay = invoke("trace", str(out))
    assert replay.exit_code == 0 and "interrupted" not in replay.output
    assert table_rows(replay.output)[-2:] == [
        "  1.500   Home    t > 1 → Home   3.500   2.400     0.000   0.200   0.000     ·",
        "  2.000   Home    end            3.600   2.400     0.000   0.200   0.000     ·",
    ]
    again = invoke("trace", str(out), "--format", "jsonl")  # rewritten as it was read
    assert again.output == out.read_text()


def test_the_end_row_is_the_final_pose_of_the_summary_and_theta_is_in_radians():
    rows = table_rows(invoke("trace", "behaviors/fsm.yaml").output)
    assert rows[0].split() == ["time", "state", "event", "x", "y", "θ", "(rad)", "v", "w",
                               "bumper"]  # fmt: skip
    # The summary: x = 3.203, y = 2.093, θ = -116.6° (48.230 rad unwrapped).
    assert rows[-1].split()[:6] == ["60.000", "MoveInSpiral", "end", "3.203", "2.093", "48.230"]
    summary = json.loads(invoke("run", "behaviors/fsm.yaml", "--json").output)
    pose = summary["final_pose"]
    assert (f"{pose['x']:.3f}", f"{pose['y']:.3f}", f"{pose['theta']:.3f}") == (
        "3.203", "2.093", "48.230",
    )  # fmt: skip


@pytest.mark.parametrize(
    ("behavior", "duration"),
    [("bt.yaml", "60"), ("roomba-bt.yaml", "40"), ("clean-and-dock.yaml", "90")],
)
def test_a_replayed_tree_trace_is_the_live_table(tmp_path, behavior, duration):
    file, out = f"behaviors/{behavior}", tmp_path / "t.jsonl"
    assert invoke("run", file, "--duration", duration, "--trace-out", str(out)).exit_code == 0
    live = table_rows(invoke("trace", file, "--duration", duration).output)
    assert table_rows(invoke("trace", str(out)).output) == live
    assert len(live) > 5


def test_bt_leaf_outcomes_survive_the_replay(tmp_path):
    out = tmp_path / "bt.jsonl"
    invoke("run", "behaviors/bt.yaml", "--duration", "60", "--trace-out", str(out))
    rows = table_rows(invoke("trace", str(out)).output)
    events = [" ".join(row.split()[1:3]) for row in rows[2:]]
    assert events[1] == "root/node1/MoveInSpiral MoveForward:"  # SUCCESS (t > ...)
    # A leaf that succeeds and is ticked again on the next step is a row of its own.
    assert any(row.split()[0] == "23.017" and "MoveInSpiral: SUCCESS" in row for row in rows)
    assert any(row.split()[0] == "41.783" and "Rotate: SUCCESS" in row for row in rows)


def old_trace(tmp_path, trailer: dict | None) -> str:
    """A trace as roombactl wrote it before rows named their events."""
    header = {
        "roombactl_trace": 1, "behavior": "old", "kind": "fsm", "file": "old.yaml",
        "world": "lab", "seed": 0, "dt": 0.5, "radius": 0.17, "steps": 3,
        "names": ["A", "B"], "event_labels": ["t > 1 → B"], "event_edges": [["A", "B"]],
    }  # fmt: skip
    rows = [
        {"step": k, "t": k * 0.5, "x": 1.0 + k, "y": 2.0, "theta": 0.0, "v": 0.5, "w": 0.0,
         "bumper": False, "active": "AB"[k > 0]}
        for k in range(3 if trailer is None else 2)
    ]  # fmt: skip
    path = tmp_path / "old.jsonl"
    lines = [header, *rows, *([trailer] if trailer else [])]
    path.write_text("".join(json.dumps(line) + "\n" for line in lines))
    return str(path)


def test_an_older_complete_trace_replays_with_its_events_inferred(tmp_path):
    result = invoke("trace", old_trace(tmp_path, None))
    assert result.exit_code == 0 and "interrupted" not in result.output
    assert [row.split()[:3] for row in table_rows(result.output)[2:]] == [
        ["0.000", "A", "start"],
        ["0.500", "B", "t"],  # t > 1 → B
        ["1.000", "B", "end"],  # no final pose known: the last step
    ]


def test_an_older_interrupted_trailer_still_means_interrupted(tmp_path):
    path = old_trace(tmp_path, {"roombactl_trace_end": 1, "interrupted": True, "steps": 2})
    result = invoke("trace", path)
    assert result.exit_code == 0 and "interrupted: partial" in result.output
    # It said neither how a final state stood nor where the robot stopped: null, not false.
    replayed = invoke("trace", path, "--format", "jsonl").output.splitlines()
    assert json.loads(replayed[-1]) == {
        "roombactl_trace_end": 1, "interrupted": True, "finished": None, "steps": 2,
        "x": None, "y": None, "theta": None,
    }  # fmt: skip


def test_an_older_complete_trace_replayed_as_jsonl_ends_with_a_trailer_of_an_unknown_end(
    tmp_path,
):
    """The last line is a trailer, as for every trace: all the steps are there, so not
    interrupted; whether a final state stopped the run and where it ended, the older
    trace does not say (null). Read back, that trailer says what the source did."""
    result = invoke("trace", old_trace(tmp_path, None), "--format", "jsonl")
    lines = result.output.splitlines()
    assert result.exit_code == 0 and len(lines) == 1 + 3 + 1  # header, 3 steps, trailer
    assert json.loads(lines[-1]) == {
        "roombactl_trace_end": 1, "interrupted": False, "finished": None, "steps": 3,
        "x": None, "y": None, "theta": None,
    }  # fmt: skip
    again = tmp_path / "again.jsonl"
    again.write_text(result.output)
    assert invoke("trace", str(again), "--format", "jsonl").output == result.output
    rows = table_rows(invoke("trace", str(again)).output)
    assert "interrupted" not in rows[0] and rows[-1].split()[:3] == ["1.000", "B", "end"]


def test_bad_events_and_trailers_are_located_errors(tmp_path):
    header = {
        "roombactl_trace": 1, "behavior": "x", "kind": "fsm", "file": "x.yaml", "world": "lab",
        "seed": 0, "dt": 0.5, "steps": 1, "names": ["A"], "event_labels": ["e"],
        "row_events": True,
    }  # fmt: skip
    row = {"step": 0, "t": 0.0, "x": 1.0, "y": 2.0, "theta": 0.0, "v": 0.0, "w": 0.0,
           "bumper": False, "active": "A"}  # fmt: skip
    cases = [
        ({**row, "events": [3]}, {"roombactl_trace_end": 1, "steps": 1}, ":2:", "events:"),
        (row, {"roombactl_trace_end": 1, "steps": 1, "finished": "yes"}, ":3:", "finished:"),
        (row, {"roombactl_trace_end": 1, "steps": 1, "x": None, "y": "2"}, ":3:", "y:"),
    ]
    for step, trailer, where, what in cases:
        path = tmp_path / "bad.jsonl"
        path.write_text("".join(json.dumps(line) + "\n" for line in (header, step, trailer)))
        result = CliRunner().invoke(main, ["trace", str(path)])
        assert result.exit_code == 1 and "Traceback" not in result.output
        assert f"{path}{where}" in result.output and what in result.output


def test_an_older_trace_replayed_as_jsonl_says_its_rows_name_no_events(tmp_path):
    """The header copies the source's fact: an older trace's rows name no events, so its
    replay neither claims they do nor writes the inferred ones as recorded."""
    source = old_trace(tmp_path, None)
    result = invoke("trace", source, "--format", "jsonl")
    lines = [json.loads(line) for line in result.output.splitlines()]
    assert result.exit_code == 0 and lines[0]["row_events"] is False
    rows = [line for line in lines[1:] if "roombactl_trace_end" not in line]
    assert [row["active"] for row in rows] == ["A", "B", "B"]
    assert not any("events" in row for row in rows)
    again = tmp_path / "again.jsonl"
    again.write_text(result.output)  # read back, its events are inferred as the source's
    assert table_rows(invoke("trace", str(again)).output) == table_rows(
        invoke("trace", source).output
    )
