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
import subprocess
import sys
import threading
from pathlib import Path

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
