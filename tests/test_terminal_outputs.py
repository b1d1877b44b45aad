"""What the command line prints where (trial 67): standard output holds the data even when
a progress bar is live on a terminal; SIGTERM leaves no temporary file; a file name's
control characters are escaped the diagnostics' way wherever a name is printed.

Processes are real (a pseudo-terminal for standard error, real signals). Tests wait for a
state (a file exists), never for a time, and assert outcomes only.
"""

from __future__ import annotations

import json
import os
import pty
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from test_cli_hardening import part_files, wait_for  # tests/ is on sys.path

SPEC = "behaviors/specs/fsm.spec.yaml"


def _drain(fd: int, into: bytearray) -> None:
    """Read the terminal's side until it closes (a full pty would block the command)."""
    while True:
        try:
            chunk = os.read(fd, 4096)
        except OSError:  # EIO: the command closed its end
            return
        if not chunk:
            return
        into.extend(chunk)


def run_with_terminal_stderr(args: list[str], stdout_path: Path) -> tuple[int, bytes]:
    """Run ``python -m roombactl ARGS`` with standard error on a pseudo-terminal (so that
    progress bars show) and standard output to ``stdout_path``; the terminal's bytes."""
    master, slave = pty.openpty()
    seen = bytearray()
    reader = threading.Thread(target=_drain, args=(master, seen), daemon=True)
    reader.start()
    try:
        with open(stdout_path, "wb") as out:
            proc = subprocess.run(
                [sys.executable, "-m", "roombactl", *args],
                stdout=out,
                stderr=slave,
                stdin=subprocess.DEVNULL,
                timeout=300,
            )
    finally:
        os.close(slave)
        reader.join(timeout=30)
        os.close(master)
    return proc.returncode, bytes(seen)


def test_test_json_goes_to_stdout_with_a_bar_on_the_terminal(tmp_path):
    """On a terminal, `test --json > file` left the file empty: rich's live bar sent
    everything printed to standard output to its own console, standard error."""
    out = tmp_path / "report.json"
    code, terminal = run_with_terminal_stderr(["test", SPEC, "-j", "2", "--json"], out)
    assert code == 0, terminal
    report = json.loads(out.read_text())
    assert report["passed"] >= 1 and report["failed"] == 0
    assert b'"passed"' not in terminal


def test_test_report_goes_to_stdout_with_a_bar_on_the_terminal(tmp_path):
    out = tmp_path / "report.txt"
    code, terminal = run_with_terminal_stderr(["test", SPEC, "-j", "2"], out)
    assert code == 0, terminal
    assert "✔" in out.read_text(encoding="utf-8")
    assert "✔".encode() not in terminal


def _children(pid: int) -> set[int]:
    found: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        text = (task / "children").read_text()
        found |= {int(p) for p in text.split()}
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _terminate(args: list[str], folder: Path, *, workers: int = 0) -> tuple[int, str]:
    """Start ``python -m roombactl ARGS``, SIGTERM it once it writes a temporary file
    (and has ``workers`` child processes); its exit code and standard error, once its
    children are gone too."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "roombactl", *args],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        wait_for(lambda: any(p.stat().st_size for p in part_files(folder)), "a .part file")
        if workers:
            wait_for(lambda: len(_children(proc.pid)) >= workers, "the workers")
        children = _children(proc.pid)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    wait_for(lambda: not any(map(_alive, children)), "the workers to end")
    return proc.returncode, err


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_sigterm_removes_the_temporary_file_and_leaves_the_target(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old\n")
    args = ["trace", "behaviors/fsm.yaml", "--duration", "100000", "--format", "csv"]
    code, err = _terminate([*args, "-o", str(target)], tmp_path)
    assert code == 1
    assert err.strip() == "terminated (SIGTERM): unfinished outputs removed"
    assert part_files(tmp_path) == []
    assert target.read_text() == "old\n"


@pytest.mark.skipif(not Path("/proc/self/task").is_dir(), reason="needs Linux's /proc")
def test_sigterm_stops_compare_its_workers_and_its_out_file(tmp_path):
    target = tmp_path / "r.jsonl"
    target.write_text("old\n")
    args = ["compare", "behaviors/fsm.yaml", "--seeds", "0-100", "--engine", "python"]
    code, err = _terminate([*args, "-j", "2", "--out", str(target)], tmp_path, workers=2)
    assert code == 1
    assert "Traceback" not in err and "terminated (SIGTERM)" in err
    assert part_files(tmp_path) == []
    assert target.read_text() == "old\n"
