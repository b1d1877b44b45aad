"""A standard output whose reader has gone (`roombactl trace ... | head -1`) ends the command
quietly with exit code 1, a failed output: not 141 (killed by SIGPIPE, outside the
documented codes), no traceback, no "Exception ignored" at exit; a command's worker
processes are stopped as for any other failure."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
import time

import pytest
from test_terminal_outputs import _alive, _children  # tests/ is on sys.path: its /proc helpers

FSM, BT = "behaviors/fsm.yaml", "behaviors/bt.yaml"


def start(*args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "roombactl", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )


def ended(proc: subprocess.Popen) -> tuple[int, str]:
    """Exit code and standard error of a command whose output's reader has gone."""
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    return proc.wait(timeout=120), err


@pytest.mark.parametrize(
    "args",
    [
        ["trace", FSM, "--duration", "5", "--format", "csv"],
        ["trace", FSM, "--duration", "5"],
        ["run", FSM, "--duration", "2", "--json"],
        ["compare", FSM, BT, "--seeds", "0-3", "--duration", "2", "--csv"],
        ["graph", FSM],
        ["validate", FSM],
        ["--help"],
    ],
)
def test_an_output_nobody_reads_ends_the_command_quietly_with_1(args):
    """The reader is gone before the command writes a byte: its first write fails."""
    code, err = ended(start(*args))
    assert (code, err) == (1, "")


def test_trace_into_head_exits_1_at_the_line_it_cannot_write():
    proc = start("trace", FSM, "--duration", "60", "--format", "csv")  # (300 KB: more than
    assert proc.stdout is not None  # a pipe holds, so a write fails once the reader left)
    assert proc.stdout.readline().startswith(b"step,t,x,y,theta,v,w,bumper,active")
    assert ended(proc) == (1, "")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_compare_with_workers_into_head_stops_them_and_exits_1():
    """The rows are written as the workers send them: the first that cannot be, mid-run,
    stops the pool (a command killed by SIGPIPE could not)."""
    seeds = "0-399"  # (800 rows, 150 KB: more than a pipe holds)
    proc = start("compare", FSM, BT, "--seeds", seeds, "--duration", "5", "--csv", "--jobs", "2")
    assert proc.stdout is not None
    assert proc.stdout.readline().startswith(b"file,behavior,world,seed,")
    assert proc.stdout.readline().startswith(b"behaviors/fsm.yaml,")  # (from a worker)
    workers = _children(proc.pid)
    assert workers
    assert ended(proc) == (1, "")
    deadline = time.monotonic() + 30  # (a generous bound, only so that a broken build fails)
    while any(map(_alive, workers)) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert [pid for pid in workers if _alive(pid)] == []


def test_a_closed_pipe_met_by_the_last_flush_is_quiet_too(monkeypatch, capsys):
    """(click ends a command whose write fails so; a write left in the buffer fails only
    in the flush after it: the same quiet 1, not `cannot write: Broken pipe`.)"""
    from roombactl import cli

    read, write = os.pipe()
    os.close(read)
    stdout = io.TextIOWrapper(os.fdopen(write, "wb"), encoding="utf-8")
    monkeypatch.setattr(sys, "stdout", stdout)

    def command(*args, **kwargs) -> int:
        sys.stdout.write("a line, buffered\n")
        return 0

    try:
        assert cli._run_command(command, [], "roombactl", None, {}) == 1
    finally:
        monkeypatch.undo()
        with contextlib.suppress(OSError):
            stdout.close()
    assert capsys.readouterr().err == ""
