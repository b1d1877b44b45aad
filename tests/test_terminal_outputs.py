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


# A file name that is rich markup, an ANSI colour and a right-to-left override: printed,
# it must read as the diagnostics write it (\x1b, \u202e), neither raw nor stripped.
HOSTILE = "[bold]f\x1b[31mX\x1b[0m\u202ey.yaml"
SHOWN = "[bold]f\\x1b[31mX\\x1b[0m\\u202ey.yaml"
FSM_TEXT = Path("behaviors/fsm.yaml").read_text(encoding="utf-8")


def invoke(*args: str):
    from click.testing import CliRunner
    from roombactl.cli import main

    return CliRunner().invoke(main, list(args), catch_exceptions=False)


@pytest.fixture
def hostile(tmp_path, monkeypatch) -> str:
    monkeypatch.chdir(tmp_path)
    Path(HOSTILE).write_text(FSM_TEXT, encoding="utf-8")
    return HOSTILE


def assert_escaped(text: str, shown: str = SHOWN) -> None:
    assert shown in text
    assert "\x1b" not in text and "\u202e" not in text


def test_run_summary_escapes_the_file_name(hostile):
    result = invoke("run", hostile, "--duration", "1")
    assert result.exit_code == 0
    (line,) = [x for x in result.output.splitlines() if x.strip().startswith("behavior")]
    assert line.strip() == f"behavior  roomba-lab-fsm (fsm, {SHOWN})"


def test_compare_table_escapes_the_file_names(hostile):
    Path("2" + hostile).write_text(FSM_TEXT, encoding="utf-8")
    args = ["--duration", "1", "--seeds", "0", "-j", "1", "--no-coverage"]
    result = invoke("compare", hostile, "2" + hostile, *args)
    assert result.exit_code == 0
    assert_escaped(result.output)
    assert "2" + SHOWN in result.output


def test_validate_ok_line_escapes_the_file_name(hostile):
    result = invoke("validate", hostile)
    assert result.exit_code == 0
    assert result.output == f"{SHOWN}: ok\n"


def test_validate_json_names_the_real_file(hostile):
    bad = "bad" + hostile
    Path(bad).write_text(
        "kind: fsm\nname: x\ninitial: A\nstates:\n  A: {drive: {linear: 1/, angular: 0}}\n"
    )
    result = invoke("validate", "--json", bad)
    assert result.exit_code == 1
    (found,) = json.loads(result.stdout)
    assert found["file"] == bad
    assert Path(found["file"]).is_file()


def test_plot_names_the_written_file_escaped(hostile):
    result = invoke("plot", hostile, "--duration", "1")
    assert result.exit_code == 0
    written = HOSTILE.removesuffix(".yaml") + "-path.png"
    assert Path(written).is_file()
    assert result.output == SHOWN.removesuffix(".yaml") + "-path.png\n"


def test_compare_plot_names_the_written_file_escaped(hostile):
    picture = HOSTILE.removesuffix(".yaml") + ".png"
    args = ["--duration", "1", "--seeds", "0", "-j", "1", "--plot", picture, "--json"]
    result = invoke("compare", hostile, *args)
    assert result.exit_code == 0
    assert Path(picture).is_file()
    assert result.stderr.splitlines()[-1] == "wrote " + SHOWN.removesuffix(".yaml") + ".png"


def test_a_replayed_trace_table_escapes_its_file_name(hostile):
    trace = HOSTILE.removesuffix(".yaml") + ".jsonl"
    assert invoke("run", hostile, "--duration", "1", "--trace-out", trace).exit_code == 0
    result = invoke("trace", trace)
    assert result.exit_code == 0
    assert result.output.splitlines()[0].strip() == SHOWN.removesuffix(".yaml") + ".jsonl"


def test_the_readme_names_only_options_its_commands_have():
    """The README said `--no-coverage` of compare and sweep; sweep has none."""
    import re

    from roombactl.cli import main

    readme = Path("README.md").read_text(encoding="utf-8")
    names = "|".join(main.commands)
    found = re.findall(rf"`(?:roombactl )?({names}) (--[a-z][a-z-]*)", readme)
    assert ("compare", "--no-coverage") in found
    for command, option in found:
        params = main.commands[command].params
        options = {o for p in params for o in (*p.opts, *p.secondary_opts)}
        assert option in options, f"README: `{command} {option}`"


def _block_after(page: str, command: str) -> list[str]:
    """The output lines a doc page shows under ``$ COMMAND`` (up to the next ``$`` or the
    block's end)."""
    lines = Path(page).read_text(encoding="utf-8").splitlines()
    start = lines.index(f"$ {command}") + 1
    shown = []
    for text in lines[start:]:
        if text.startswith(("$ ", "```")):
            break
        shown.append(text)
    return shown


def test_the_readme_cliff_diagnostics_are_what_validate_prints():
    import importlib.metadata

    try:
        importlib.metadata.distribution("roombactl-cliff")
        pytest.skip("the README shows the example package not installed")
    except importlib.metadata.PackageNotFoundError:
        pass
    command = (
        "roombactl validate docs/examples/roombactl-cliff/cliff.yaml    # not installed: exit 1"
    )
    shown = [x for x in _block_after("README.md", command) if x != "..."]
    assert len(shown) == 3
    result = invoke("validate", "docs/examples/roombactl-cliff/cliff.yaml")
    assert result.exit_code == 1
    printed = result.output.splitlines()
    assert all(line in printed for line in shown), shown


def test_checks_md_shows_each_run_warning_on_one_line():
    command = "roombactl run tests/fixtures/bt_all_sequences.yaml --duration 120"
    shown = [x for x in _block_after("docs/checks.md", command) if x != "..."]
    # Three warnings, then (on stderr) the note that the static checks explain them.
    assert len(shown) == 4 and all(x.startswith("⚠ ") for x in shown[:3])
    assert shown[3].startswith("note: 2 warnings from the static checks")
    result = invoke("run", "tests/fixtures/bt_all_sequences.yaml", "--duration", "120")
    assert result.output.splitlines()[-4:] == shown


def test_trace_every_with_another_format_is_a_usage_error():
    for fmt in ("csv", "jsonl"):
        args = ["--duration", "1", "--every", "0.5", "--format", fmt]
        result = invoke("trace", "behaviors/fsm.yaml", *args)
        assert result.exit_code == 2
        assert "--every" in result.stderr and "--format table" in result.stderr
    assert invoke("trace", "behaviors/fsm.yaml", "--duration", "1", "--every", "0.5").exit_code == 0


def test_one_step_is_one_step_not_one_steps(tmp_path):
    result = invoke("run", "behaviors/fsm.yaml", "--duration", "0.0167")
    assert result.exit_code == 0
    assert "0.02 s in 1 step (dt = 0.0166667 s)" in result.output
    trace = tmp_path / "t.jsonl"
    args = ["--duration", "0.0167", "--trace-out", str(trace)]
    assert invoke("run", "behaviors/fsm.yaml", *args).exit_code == 0
    header = trace.read_text().splitlines()[0]
    trace.write_text(header + "\n")  # cut short: no row, no trailer
    result = invoke("trace", str(trace))
    assert result.exit_code == 1
    assert "the trace ends after 0 of its 1 step, with no trailer" in result.stderr
