"""The command line as a hostile or unlucky user meets it (issue 14, CLI side; issue 13's
CLI conventions): text from files is never markup, outputs are whole or untouched, Ctrl-C
exits 130 at any moment, full disks and dead parents are handled, replayed traces are
checked input, and pipes, stdin/stdout and shell completion follow the usual conventions.

Interrupt tests send real SIGINTs to real processes. They wait for a state (a file exists,
a module was imported), never for a time, and assert outcomes only, never durations.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim import outputs
from roombactl.sim.observe.palette import FLOOR, PALETTE
from roombactl.sim.observe.summary import format_pose, heading_degrees

FSM = "behaviors/fsm.yaml"
LONG = "100000"  # seconds: a run that only an interrupt ends


def invoke(*args: str, input: str | None = None):
    return CliRunner().invoke(main, list(args), catch_exceptions=False, input=input)


def cli(*args: str, stdout=None, stdin=None, env=None, timeout=120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "roombactl", *args],
        stdout=stdout if stdout is not None else subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=stdin,
        text=True,
        timeout=timeout,
        env={**os.environ, **(env or {})},
    )


def start(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, *kwargs.pop("python", []), "-m", "roombactl", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **kwargs,
    )


def wait_for(predicate, what: str, limit: float = 120.0) -> None:
    """Poll until ``predicate()`` (a generous bound, only so that a broken build fails)."""
    deadline = time.monotonic() + limit
    while not predicate():
        if time.monotonic() > deadline:
            pytest.fail(f"never happened: {what}")
        time.sleep(0.02)


def interrupt(proc: subprocess.Popen) -> tuple[int, str, str]:
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=120)
    return proc.returncode, out, err


def part_files(folder: Path) -> list[Path]:
    return [p for p in folder.iterdir() if p.name.endswith(".part")]


def assert_clean(err: str) -> None:
    assert "Traceback" not in err and "Aborted!" not in err, err


# -- text from files is data, never markup ---------------------------------------------


@pytest.mark.parametrize("name", ["x[/bold]y", "[/x]", "[bold]loud", ":smile:"])
def test_names_from_files_are_printed_as_they_are(write, name):
    path = write(
        f"""\
        kind: fsm
        name: {json.dumps(name)}
        initial: A
        states:
          A:
            drive: {{linear: 0.5, angular: 0}}
            transitions: [{{when: "t > 1  # [/x] a comment", to: B}}]
          B: {{drive: {{linear: 0, angular: 1}}}}
        """
    )
    run = invoke("run", path, "--duration", "3")
    assert run.exit_code == 0 and f"{name} (fsm," in run.output
    table = invoke("trace", path, "--duration", "3")
    assert table.exit_code == 0 and f"{name} · seed 0" in table.output
    assert "[/x] a comment" in table.output  # the transition's label, comment included
    compare = invoke("compare", path, "--seeds", "0", "--duration", "2", "-j", "1")
    assert compare.exit_code == 0 and name in compare.output


def test_file_names_are_printed_as_they_are(tmp_path):
    path = tmp_path / "[" / "x]b[" / "bold].yaml"  # the path reads .../[/x]b[/bold].yaml
    path.parent.mkdir(parents=True)
    path.write_text(Path(FSM).read_text())
    run = invoke("run", str(path), "--duration", "2")
    assert run.exit_code == 0 and f"{path}" in run.output
    table = invoke("trace", str(path), "--duration", "2")
    assert table.exit_code == 0


# -- outputs are whole, or the old file is untouched -------------------------------------


INVALID = "kind: fsm\nname: x\ninitial: Nowhere\nstates: {A: {}}\n"


@pytest.mark.parametrize(
    "command",
    [
        ["trace", "{bad}", "--format", "csv", "-o", "{out}"],
        ["trace", "{bad}", "-o", "{out}"],
        ["graph", "{bad}", "-o", "{out}"],
        ["run", "{bad}", "--trace-out", "{out}"],
        ["plot", "{bad}", "-o", "{out}"],
        ["trace", FSM, "--world", "nowhere", "-o", "{out}"],
        ["trace", FSM, "--duration", "1e-9", "-o", "{out}"],
    ],
)
def test_a_failing_command_leaves_an_existing_output_as_it_was(tmp_path, command):
    bad = tmp_path / "bad.yaml"
    bad.write_text(INVALID)
    suffix = {"plot": ".png", "run": ".jsonl"}.get(command[0], ".csv")
    out = tmp_path / f"existing{suffix}"
    out.write_bytes(b"precious\n")
    args = [a.format(bad=bad, out=out) for a in command]
    result = invoke(*args)
    assert result.exit_code in (1, 2)
    assert out.read_bytes() == b"precious\n"
    assert part_files(tmp_path) == []


# Every output option, named as a file the command reads: the behavior, a file it
# includes, its world, its spec; directly, under another spelling, or through a symbolic
# link ({link_EXT} -> {top}). A trace replayed onto itself is whole and the same (below).
@pytest.mark.parametrize(
    "command",
    [
        ["trace", "{top}", "--format", "csv", "-o", "{top}"],
        ["trace", "{top}", "-o", "{part}"],
        ["trace", "{top}", "-o", "{folder}/./sub/../sub/part.yaml"],
        ["trace", "{top}", "--world", "{world}", "-o", "{world}"],
        ["graph", "{top}", "-o", "{top}"],
        ["graph", "{top}", "-o", "{part}"],
        ["compile", "{top}", "-o", "{top}"],
        ["compile", "{top}", "-o", "{link_yaml}"],
        ["run", "{top}", "--trace-out", "{link_jsonl}"],
        ["plot", "{top}", "-o", "{link_png}"],
        ["compare", "{top}", "--seeds", "0", "--out", "{link_jsonl}"],
        ["compare", "{top}", "--seeds", "0", "--plot", "{link_png}"],
        ["sweep", "{top}", "--vary", "GO=0.1,0.2", "--seeds", "0", "--out", "{link_jsonl}"],
        ["sweep", "{top}", "--vary", "GO=0.1,0.2", "--seeds", "0", "--plot", "{link_png}"],
        ["test", "{spec}", "--junit", "{spec}"],
        ["test", "{spec}", "--junit", "{top}"],
        ["test", "{spec}", "--junit", "{part}"],
    ],
)
def test_an_output_that_is_an_input_is_a_usage_error(tmp_path, command):
    folder = tmp_path
    (folder / "sub").mkdir()
    files = {
        "top": "kind: bt\nname: top\nconstants: {GO: 0.1}\nsim: {duration: 1}\n"
        "tree: {type: sequence, children: [{include: sub/part.yaml}]}\n",
        "part": "kind: bt\nname: part\ntree: {type: action, name: A, drive: {linear: 0.1}}\n",
        "world": "kind: world\nname: box\nroom: {width: 6, height: 4}\n",
        "spec": "behavior: top.yaml\nduration: 1\nexpect:\n  - always: v >= 0\n",
    }
    paths = {
        "top": folder / "top.yaml",
        "part": folder / "sub" / "part.yaml",
        "world": folder / "room.yaml",
        "spec": folder / "top.spec.yaml",
    }
    for name, text in files.items():
        paths[name].write_text(text)
    names = {name: str(path) for name, path in paths.items()}
    names["folder"] = str(folder)
    for ext in ("yaml", "jsonl", "png"):
        link = folder / f"link.{ext}"
        link.symlink_to(paths["top"])
        names[f"link_{ext}"] = str(link)
    before = {p: p.read_bytes() for p in paths.values()}
    result = invoke(*[a.format(**names) for a in command])
    assert result.exit_code == 2, result.output
    assert result.output.startswith("Usage: ") and f" {command[0]} [OPTIONS]" in result.output
    assert "is a file this command reads" in result.output
    assert {p: p.read_bytes() for p in before} == before
    assert part_files(folder) == [] and part_files(folder / "sub") == []


def test_an_output_beside_its_inputs_is_written(tmp_path):
    behavior = tmp_path / "b.yaml"
    behavior.write_text(Path(FSM).read_text())
    result = invoke("graph", str(behavior), "-o", str(tmp_path / "b.mmd"))
    assert result.exit_code == 0 and (tmp_path / "b.mmd").read_text().startswith("stateDiagram")


def test_a_runtime_error_leaves_an_existing_trace_as_it_was(write, tmp_path):
    path = write(
        """\
        kind: fsm
        name: div
        initial: A
        states:
          A: {drive: {linear: sqrt(1 - t), angular: 0}}
        """
    )
    out = tmp_path / "old.csv"
    out.write_text("precious\n")
    assert invoke("trace", path, "--format", "csv", "-o", str(out)).exit_code == 1
    assert out.read_text() == "precious\n" and part_files(tmp_path) == []


def test_a_successful_output_replaces_the_file_whole(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    assert invoke("trace", FSM, "--duration", "1", "--format", "csv", "-o", str(out)).exit_code == 0
    rows = list(csv.reader(out.open()))
    assert rows[0][0] == "step" and len(rows) == 61
    assert part_files(tmp_path) == []


def test_atomic_output_keeps_the_old_file_on_any_exception(tmp_path):
    out = tmp_path / "o.txt"
    out.write_text("old")
    with pytest.raises(KeyboardInterrupt), outputs.atomic_output(str(out)) as stream:
        stream.write("half")
        raise KeyboardInterrupt
    assert out.read_text() == "old" and part_files(tmp_path) == []


def test_a_read_only_folder_is_a_clean_error(tmp_path, monkeypatch):
    import errno
    import tempfile

    def refuse(*args, **kwargs):
        raise OSError(errno.EROFS, "Read-only file system")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    out = tmp_path / "t.csv"
    result = invoke("trace", FSM, "--duration", "1", "--format", "csv", "-o", str(out))
    assert result.exit_code == 1
    assert f"{out}: cannot write: Read-only file system" in result.output
    result = invoke("plot", FSM, "--duration", "1", "-o", str(tmp_path / "p.png"))
    assert result.exit_code == 1 and "cannot write: Read-only file system" in result.output


@pytest.mark.parametrize(
    "args",
    [
        ["trace", FSM, "--duration", "5", "--format", "csv", "-o", "/dev/full"],
        ["trace", FSM, "--duration", "5", "--format", "jsonl", "-o", "/dev/full"],
        ["graph", FSM, "-o", "/dev/full"],
    ],
)
@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_a_full_disk_is_a_clean_error(args):
    proc = cli(*args)
    assert proc.returncode == 1, proc.stderr
    assert_clean(proc.stderr)
    assert "/dev/full: cannot write: No space left on device" in proc.stderr


@pytest.mark.parametrize(
    "args",
    [
        ["trace", FSM, "--duration", "5", "--format", "csv"],
        ["trace", FSM, "--duration", "5"],
        ["run", FSM, "--duration", "2"],
        ["run", FSM, "--duration", "2", "--json"],
        ["graph", FSM],
        ["schema"],
        ["validate", FSM],
        ["validate", FSM, "--json"],
    ],
)
@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="needs /dev/full")
def test_standard_output_on_a_full_disk_is_a_clean_error(args):
    with open("/dev/full", "w") as full:
        proc = cli(*args, stdout=full)
    assert proc.returncode == 1, proc.stderr
    assert_clean(proc.stderr)
    assert proc.stderr.strip().endswith("standard output: cannot write: No space left on device"), (
        proc.stderr
    )


# -- Ctrl-C ----------------------------------------------------------------------------


def test_ctrl_c_in_trace_keeps_a_valid_csv_and_exits_130(tmp_path):
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    proc = start("trace", FSM, "--duration", LONG, "--format", "csv", "-o", str(out))
    wait_for(lambda: any(p.stat().st_size > 100_000 for p in part_files(tmp_path)), "rows")
    code, _, err = interrupt(proc)
    assert code == 130
    assert_clean(err)
    assert f"interrupted: {out} holds the" in err and "valid CSV" in err
    rows = list(csv.reader(out.open()))
    steps = int(err.split("holds the ")[1].split()[0])  # the rows written, all whole
    assert rows[0][0] == "step" and len(rows) == 1 + steps
    assert all(len(r) == 9 for r in rows) and [int(r[0]) for r in rows[1:]] == list(range(steps))
    assert part_files(tmp_path) == []


def test_ctrl_c_in_run_marks_the_jsonl_trace_and_the_json_summary_partial(tmp_path):
    out = tmp_path / "r.jsonl"
    proc = start("run", FSM, "--duration", LONG, "--json", "--trace-out", str(out))
    wait_for(lambda: any(p.stat().st_size > 100_000 for p in part_files(tmp_path)), "rows")
    code, stdout, err = interrupt(proc)
    assert code == 130
    assert_clean(err)
    summary = json.loads(stdout)
    assert summary["interrupted"] is True
    rows = out.read_text().splitlines()
    written = len(rows) - 2  # the header and the trailer
    assert summary["trace_out"] == {"path": str(out), "complete": False, "steps": written}
    pose = summary["final_pose"]
    assert json.loads(rows[-1]) == {
        "roombactl_trace_end": 1, "interrupted": True, "finished": False, "steps": written,
        "x": pose["x"], "y": pose["y"], "theta": pose["theta"],
    }  # fmt: skip
    assert f"interrupted: {out} holds the {written} steps" in err
    replay = invoke("trace", str(out))  # a partial trace replays, and says so
    assert replay.exit_code == 0 and "interrupted: partial" in replay.output


class ImportWatch:
    """Reads a ``python -X importtime`` process's stderr in a thread, so that a test can
    wait until a module has been imported, then interrupt the process there."""

    def __init__(self, proc: subprocess.Popen) -> None:
        import threading

        self.proc, self.lines = proc, []
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for line in self.proc.stderr:
            self.lines.append(line)

    def imported(self, module: str) -> bool:
        return any(line.split("|")[-1].strip() == module for line in list(self.lines))

    def interrupt_after(self, module: str) -> tuple[int, str]:
        wait_for(lambda: self.imported(module), f"import of {module}")
        self.proc.send_signal(signal.SIGINT)
        code = self.proc.wait(timeout=120)
        self.thread.join(timeout=60)
        err = "".join(line for line in self.lines if not line.startswith("import time"))
        return code, err


def test_ctrl_c_in_plot_draws_nothing(tmp_path):
    out = tmp_path / "p.png"
    proc = start("plot", FSM, "--duration", LONG, "-o", str(out), python=["-X", "importtime"])
    code, err = ImportWatch(proc).interrupt_after("roombactl.sim.runner")  # the run starts
    assert code == 130
    assert_clean(err)
    assert not out.exists() and part_files(tmp_path) == []


STARTUP_POINTS = [  # modules imported in this order by `roombactl trace`
    "click",
    "roombactl.cli",
    "roombactl.sim.interrupts",
    "roombactl.engine.errors",
    "roombactl.engine.validate",
    "roombactl.sim.api",
    "roombactl.sim.observe.files",
]


@pytest.mark.parametrize("point", STARTUP_POINTS)
def test_ctrl_c_during_start_up_exits_130_quietly(tmp_path, point):
    """Interrupt just after ``point`` was imported (python -X importtime says when). It used
    to race: a KeyboardInterrupt raised inside ``exec`` of a string (a dataclass being
    made) made CPython kill itself by SIGINT at exit (-2), one raised in a descriptor's
    ``__set_name__`` became a RuntimeError, and one raised in the import system's weakref
    callback was lost (the run went on). See sim.interrupts."""
    out = tmp_path / "t.csv"
    out.write_text("old\n")
    proc = start(
        "trace", FSM, "--duration", LONG, "--format", "csv", "-o", str(out),
        python=["-X", "importtime"],
    )  # fmt: skip
    code, err = ImportWatch(proc).interrupt_after(point)
    assert code == 130, err
    assert_clean(err)
    assert part_files(tmp_path) == []


def test_a_ctrl_c_passing_through_exec_still_exits_130(tmp_path):
    """Once a KeyboardInterrupt has left an ``exec`` of a string, CPython run with ``-m``
    kills itself by SIGINT at exit (-2), whatever exit code was chosen; the command line
    leaves with os._exit. Here the interrupt hits while roombactl.cli is being imported
    (as when a dataclass is being made)."""
    (tmp_path / "start_roombactl.py").write_text(
        f"""
import sys, types
sys.argv = ["roombactl", "validate", {FSM!r}]
fake = types.ModuleType("roombactl.cli")
fake.__getattr__ = lambda name: exec("raise KeyboardInterrupt")
sys.modules["roombactl.cli"] = fake
from roombactl.__main__ import run
run()
"""
    )
    path = os.pathsep.join(filter(None, [str(tmp_path), os.environ.get("PYTHONPATH")]))
    proc = subprocess.run(
        [sys.executable, "-m", "start_roombactl"],
        capture_output=True, text=True, timeout=120, env={**os.environ, "PYTHONPATH": path},
    )  # fmt: skip
    assert (proc.returncode, proc.stderr) == (130, "")


@pytest.mark.skipif(not importlib.util.find_spec("numba"), reason="needs the [fast] extra")
def test_a_ctrl_c_during_a_compiled_run_shows_nothing_and_exits_130(monkeypatch):
    """The compiled loop looks at no signal: a Ctrl-C pressed while it runs takes effect
    when it returns, before the summary, rather than a whole run shown with code 130."""
    from roombactl.sim import api, interrupts

    real = api.run

    def pressed_meanwhile(*args, **kwargs):
        result = real(*args, **kwargs)
        monkeypatch.setattr(interrupts, "_requested", True)
        return result

    monkeypatch.setattr(interrupts, "_requested", False)
    monkeypatch.setattr(api, "run", pressed_meanwhile)
    result = CliRunner().invoke(main, ["run", FSM, "--duration", "5", "--engine", "fast", "--json"])
    assert result.exit_code == 130 and result.stdout == ""
    monkeypatch.setattr(interrupts, "_requested", False)
    monkeypatch.setattr(api, "run", real)
    result = CliRunner().invoke(main, ["run", FSM, "--duration", "5", "--engine", "fast", "--json"])
    assert result.exit_code == 0 and '"steps": 300' in result.stdout


def test_a_ctrl_c_that_cpython_wrapped_exits_130(monkeypatch):
    """A KeyboardInterrupt raised in a descriptor's __set_name__ (during an import) reaches
    the command as a RuntimeError (CPython 3.11); it is still an interrupt."""
    from roombactl.sim import api

    class Interrupted:
        def __set_name__(self, owner, name):
            raise KeyboardInterrupt

    def validate(*args, **kwargs):
        type("Made", (), {"field": Interrupted()})
        return []

    monkeypatch.setattr(api, "validate", validate)
    result = CliRunner().invoke(main, ["validate", FSM])
    assert result.exit_code == 130 and "Traceback" not in result.output


def test_any_error_raised_after_a_ctrl_c_exits_130(monkeypatch):
    """A library a Ctrl-C interrupted may raise an error of its own instead of the
    KeyboardInterrupt (numba while caching a loop); once a Ctrl-C was requested, the
    command exits 130 without a traceback. Without one, the error is a bug: it is raised."""
    from roombactl.sim import api, interrupts

    def interrupted(*args, **kwargs):
        monkeypatch.setattr(interrupts, "_requested", True)
        raise RuntimeError("no compiled object yet")

    monkeypatch.setattr(api, "validate", interrupted)
    result = CliRunner().invoke(main, ["validate", FSM])
    assert result.exit_code == 130 and "Traceback" not in result.output
    monkeypatch.setattr(interrupts, "_requested", False)
    monkeypatch.setattr(api, "validate", lambda *a, **k: (_ for _ in ()).throw(RuntimeError()))
    result = CliRunner().invoke(main, ["validate", FSM])
    assert isinstance(result.exception, RuntimeError)


def test_a_ctrl_c_that_python_lost_still_exits_130_quietly(monkeypatch, capfd):
    """Raised inside a weakref callback or a __del__ (the import system has one), a
    KeyboardInterrupt is only "ignored"; the flag keeps it: nothing is printed, a run
    would stop between blocks, and the command exits 130."""
    from roombactl.sim import interrupts

    previous = signal.getsignal(signal.SIGINT), sys.unraisablehook
    monkeypatch.setattr(interrupts, "_requested", False)

    class Finalized:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)  # the handler runs here, inside __del__

    try:
        interrupts.install()
        Finalized()  # dropped at once: __del__ runs, its KeyboardInterrupt is lost
        assert interrupts.requested() and interrupts.stop_hook()
        assert "KeyboardInterrupt" not in capfd.readouterr().err
        result = CliRunner().invoke(main, ["validate", FSM])
        assert result.exit_code == 130
    finally:
        signal.signal(signal.SIGINT, previous[0])
        sys.unraisablehook = previous[1]


def test_ctrl_c_in_validate_exits_130_quietly():
    proc = start("validate", *[FSM] * 2000, python=["-X", "importtime"])
    code, err = ImportWatch(proc).interrupt_after("roombactl.sim.api")
    assert code == 130
    assert_clean(err)


# -- the forked coverage worker dies with its parent -------------------------------------


def _children(pid: int) -> list[int]:
    try:
        text = Path(f"/proc/{pid}/task/{pid}/children").read_text()
    except OSError:
        return []
    return [int(c) for c in text.split()]


@pytest.mark.skipif(
    not Path("/proc/self/task").exists() or (os.cpu_count() or 1) < 2,
    reason="Linux with a spare core (where coverage runs in a worker)",
)
def test_the_coverage_worker_dies_with_its_parent():
    proc = start("run", FSM, "--duration", LONG, "--engine", "python")  # the CPython worker
    wait_for(lambda: _children(proc.pid), "the coverage worker")
    (worker,) = _children(proc.pid)
    proc.kill()  # SIGKILL: the parent gets no chance to clean up
    proc.communicate(timeout=60)
    wait_for(lambda: not Path(f"/proc/{worker}").exists() or _zombie(worker), "the worker to die")


def _zombie(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] in ("Z", "X")
    except OSError:
        return True


# -- replayed traces are input ---------------------------------------------------------


def _trace(tmp_path) -> list[str]:
    out = tmp_path / "good.jsonl"
    assert invoke("run", FSM, "--duration", "2", "--trace-out", str(out)).exit_code == 0
    return out.read_text().splitlines()


def _header_edit(lines, **changes):
    header = json.loads(lines[0])
    header.update(changes)
    return [json.dumps(header), *lines[1:]]


def _row_edit(lines, index, **changes):
    row = json.loads(lines[index])
    row.update(changes)
    return [*lines[:index], json.dumps(row), *lines[index + 1 :]]


BAD_TRACES = {
    "dt zero": (lambda ls: _header_edit(ls, dt=0), 1, "header.dt: "),
    "dt string": (lambda ls: _header_edit(ls, dt="fast"), 1, "header.dt: "),
    "radius huge": (lambda ls: _header_edit(ls, radius=1e308), 1, "header.radius: "),
    "edges malformed": (lambda ls: _header_edit(ls, event_edges=[["A"]]), 1, "event_edges"),
    "edges not a list": (lambda ls: _header_edit(ls, event_edges=5), 1, "event_edges"),
    "names missing": (lambda ls: _header_edit(ls, names=None), 1, "header.names: "),
    "kind": (lambda ls: _header_edit(ls, kind=["fsm"]), 1, "header.kind: "),
    "x huge": (lambda ls: _row_edit(ls, 5, x=1e308), 6, "x: must be a finite number"),
    "x string": (lambda ls: _row_edit(ls, 5, x="1"), 6, "x: must be a finite number"),
    "bumper": (lambda ls: _row_edit(ls, 3, bumper=1), 4, "bumper"),
    "active": (lambda ls: _row_edit(ls, 3, active="Elsewhere"), 4, "active"),
    "steps skip": (lambda ls: _row_edit(ls, 3, step=7), 4, "expected step 2"),
    "cut short": (lambda ls: ls[:50], 50, "cut short"),
    "after trailer": (
        lambda ls: [*ls, '{"roombactl_trace_end": 1, "interrupted": true, "steps": 120}', ls[1]],
        123,
        "after the trailer",
    ),
    "bad json": (lambda ls: [*ls[:9], "{nope", *ls[10:]], 10, "bad JSON"),
    "key spelt as a value": (lambda ls: _row_edit(ls, 3, MoveForward=1), 4,
                             "unknown key 'MoveForward'"),
    "extra key": (lambda ls: _row_edit(ls, 3, extra=1), 4,
                  "unknown key 'extra' (a row has step, t, x, y, theta, v, w, bumper, active)"),
    "missing key": (lambda ls: [*ls[:3], ls[3].replace(', "bumper": false', ""), *ls[4:]], 4,
                    "missing key 'bumper' (a row has step, t, x, y, theta, v, w, bumper, active)"),
}  # fmt: skip


def test_a_trace_names_the_key_it_does_not_expect_at_its_column(tmp_path):
    """Once `expected keys ...` in a set's order (another on every run), at column 1."""
    lines = _row_edit(_trace(tmp_path), 3, extra=1)
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join(lines) + "\n")
    column = lines[3].index('"extra"') + 1
    first = invoke("trace", str(path)).output.splitlines()[0]
    assert first == (f"{path}:4:{column}: extra: unknown key 'extra' (a row has step, t, x, y, "
                     "theta, v, w, bumper, active)")  # fmt: skip
    # A key that the row also has as a value ("active": "MoveForward"): at the key.
    lines = _row_edit(_trace(tmp_path), 3, MoveForward=1)
    path.write_text("\n".join(lines) + "\n")
    column = lines[3].index('"MoveForward":') + 1
    assert lines[3].index('"MoveForward"') + 1 < column
    first = invoke("trace", str(path)).output.splitlines()[0]
    assert first.startswith(f"{path}:4:{column}: MoveForward: unknown key 'MoveForward'")


def test_a_byte_that_is_not_utf8_is_located_on_its_own_line(tmp_path):
    """A text stream decodes ahead by blocks: a bad byte on line 4 was put on line 1."""
    lines = _trace(tmp_path)
    path = tmp_path / "bad.jsonl"
    data = "\n".join(lines[:3]).encode() + b'\n{"st\xe9p": 2\xff}\n'
    path.write_bytes(data)
    first = invoke("trace", str(path)).output.splitlines()[0]
    assert first == f"{path}:4:5: (file): not UTF-8 text: invalid continuation byte"  # (the \xe9)


@pytest.mark.parametrize("case", sorted(BAD_TRACES))
@pytest.mark.parametrize("command", ["trace", "plot"])
def test_a_bad_trace_is_a_located_error(tmp_path, case, command):
    edit, line, message = BAD_TRACES[case]
    path = tmp_path / "bad.jsonl"
    path.write_text("\n".join(edit(_trace(tmp_path))) + "\n")
    args = [command, str(path)] + (["-o", str(tmp_path / "p.png")] if command == "plot" else [])
    result = invoke(*args)
    assert result.exit_code == 1, result.output
    first = result.output.splitlines()[0]
    assert first.startswith(f"{path}:{line}:") and message in first, first
    assert not (tmp_path / "p.png").exists()


def test_a_trace_replayed_as_jsonl_is_the_same_trace(tmp_path):
    out = tmp_path / "t.jsonl"
    assert invoke("run", FSM, "--duration", "3", "--trace-out", str(out)).exit_code == 0
    before = out.read_bytes()
    assert invoke("trace", str(out), "--format", "jsonl", "-o", str(out)).exit_code == 0
    assert out.read_bytes() == before and part_files(tmp_path) == []


def test_a_trace_of_an_inline_world_can_be_plotted_again(write, tmp_path):
    path = write(
        """\
        kind: fsm
        name: boxed
        world:
          name: box
          room: {width: 3, height: 2}
          obstacles: [{type: circle, center: [0.5, 0.5], radius: 0.1}]
        robot: {start: {x: 1.5, y: 1.0, theta: 0}}
        initial: A
        states: {A: {drive: {linear: 0.5, angular: 0.3}}}
        """
    )
    out = tmp_path / "boxed.jsonl"
    assert invoke("run", path, "--duration", "5", "--trace-out", str(out)).exit_code == 0
    assert json.loads(out.read_text().splitlines()[0])["world_ref"]["name"] == "box"
    result = invoke("plot", str(out), "-o", str(tmp_path / "p.png"))
    assert result.exit_code == 0, result.output
    from roombactl.sim.api import plot_data_from_trace

    data = plot_data_from_trace(str(out))
    assert (data.world.width, data.world.height, len(data.world.obstacles)) == (3, 2, 1)


# -- silent nonsense -------------------------------------------------------------------


def test_zero_step_runs_are_errors(write):
    for command in ("run", "trace", "plot"):
        assert invoke(command, FSM, "--duration", "1e-9").exit_code == 2
    path = write("kind: fsm\nname: z\ninitial: A\nsim: {duration: 0.001}\nstates: {A: {}}\n")
    result = invoke("run", path)
    assert result.exit_code == 1 and result.output.startswith(f"{path}:4:")


def test_speed_without_live_warns():
    result = invoke("run", FSM, "--duration", "1", "--speed", "5")
    assert result.exit_code == 0 and "warning: --speed applies to --live only" in result.output
    assert "--speed" not in invoke("run", FSM, "--duration", "1").output


def test_a_run_whose_world_file_is_invalid_is_not_ok(write, tmp_path):
    (tmp_path / "w.yaml").write_text("kind: world\nname: w\nroom: {width: -1, height: 3}\n")
    path = write(
        f"{Path(FSM).read_text()}\nworld: w.yaml\n".replace("name: roomba-lab-fsm", "name: q")
    )
    result = invoke("validate", path)
    assert result.exit_code == 1
    assert "w.yaml:3:" in result.output and ": ok" not in result.output


# -- rough edges of plots and summaries ------------------------------------------------


def test_windowed_coverage_counts_from_the_window_start():
    """Against a plain reference: cells whose centre lies within the radius of a pose of
    a step started inside the window."""
    from roombactl.sim.api import plot_data, prepare

    data = plot_data(prepare(FSM), seed=0, cell=0.05, window=(10.0, 30.0), track_first=True)
    k0, k1 = round(10 / data.dt), round(30 / data.dt)
    cx = (np.arange(128) + 0.5) * 0.05
    cy = (np.arange(96) + 0.5) * 0.05
    swept = np.zeros((96, 128), bool)
    for x, y in zip(data.x[k0:k1], data.y[k0:k1], strict=True):
        swept |= (cx[None, :] - x) ** 2 + (cy[:, None] - y) ** 2 <= data.radius**2
    assert data.coverage["percent"] == pytest.approx(100 * swept.mean(), abs=1e-3)
    assert data.origin == pytest.approx(10.0)
    whole = plot_data(prepare(FSM), seed=0, cell=0.05, duration=30.0, track_first=True)
    assert whole.coverage["percent"] > data.coverage["percent"]


def test_window_after_the_end_and_endless_windows_are_usage_errors(tmp_path):
    out = str(tmp_path / "p.png")
    result = invoke("plot", FSM, "--duration", "20", "--window", "30:40", "-o", out)
    assert result.exit_code == 2 and "after the run's end" in result.output
    assert invoke("plot", FSM, "--window", "0:1e12", "-o", out).exit_code == 2
    assert not Path(out).exists()


def test_plots_label_furniture_and_key_the_unswept_floor():
    from roombactl.sim.api import plot_data, prepare
    from roombactl.sim.observe import plot as plotting

    prepared = prepare(FSM, world="furnished-lab")
    data = plot_data(prepared, duration=5, seed=0, track_first=True)
    texts = {t.get_text() for t in plotting.render("path", data).axes[0].texts}
    assert {"table", "chair", "sofa"} <= texts
    coverage = plotting.render("coverage", data)
    legend = [t.get_text() for t in coverage.axes[0].get_legend().get_texts()]
    assert legend == ["never swept"]
    windowed = plot_data(prepared, duration=5, seed=0, window=(1.0, 4.0), track_first=False)
    fig = plotting.render("path", windowed)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "start of window" in labels and "start" not in labels


def test_world_labels_are_checked(write):
    path = write(
        """\
        kind: world
        name: w
        room: {width: 3, height: 2}
        labels: [{text: pot, at: [1, oops]}]
        """
    )
    result = invoke("validate", path)
    assert result.exit_code == 1 and f"{path}:4:" in result.output


def _luminance(color: str) -> float:
    channels = [int(color[i : i + 2], 16) / 255 for i in (1, 3, 5)]
    linear = [c / 12.92 if c <= 0.03928 else ((c + 0.055) / 1.055) ** 2.4 for c in channels]
    return 0.2126 * linear[0] + 0.7152 * linear[1] + 0.0722 * linear[2]


def test_every_palette_colour_stands_out_on_the_floor():
    floor = _luminance(FLOOR)
    for color in PALETTE:
        assert (floor + 0.05) / (_luminance(color) + 0.05) >= 2.0, color


def test_the_summary_gives_the_heading_in_degrees_wrapped():
    assert heading_degrees(0.0) == 0.0
    assert heading_degrees(3 * math.pi) == pytest.approx(180.0)
    assert heading_degrees(-math.pi / 2) == pytest.approx(-90.0)
    assert heading_degrees(420.745) == pytest.approx(math.degrees(420.745 - 67 * math.tau))
    assert format_pose(1, 2, math.pi / 2) == "x = 1.000, y = 2.000, θ = 90.0°"
    assert format_pose(1, 2, 4 * math.pi + 0.5) == (
        f"x = 1.000, y = 2.000, θ = {math.degrees(0.5):.1f}° (net +2.08 turns)"
    )
    result = invoke("run", FSM, "--duration", "60")
    assert "θ = " in result.output and "°" in result.output


# -- conventions: -, missing files, pipes, completion ----------------------------------


def test_validate_reads_standard_input():
    with open(FSM) as stdin:
        ok = cli("validate", "-", stdin=stdin)
    assert ok.returncode == 0 and ok.stdout == "<stdin>: ok\n"
    with open(os.devnull) as stdin:
        bad = cli("validate", "-", stdin=stdin)
    assert bad.returncode == 1 and bad.stderr.startswith("<stdin>:1:1: ")


def test_every_command_that_reads_a_behavior_reads_standard_input(tmp_path):
    """run, trace, graph and plot once answered `File '-' does not exist`."""

    def piped(*args):
        with open(FSM) as stdin:
            return cli(*args, stdin=stdin)

    trace = piped("trace", "-", "--duration", "2", "--format", "csv")
    assert trace.returncode == 0
    assert trace.stdout == cli("trace", FSM, "--duration", "2", "--format", "csv").stdout
    run = piped("run", "-", "--duration", "2", "--json")
    assert run.returncode == 0 and json.loads(run.stdout)["file"] == "<stdin>"
    graph = piped("graph", "-")
    assert graph.returncode == 0 and graph.stdout == cli("graph", FSM).stdout
    out = tmp_path / "p.png"
    plot = piped("plot", "-", "--duration", "2", "-o", str(out))
    assert plot.returncode == 0 and out.read_bytes().startswith(b"\x89PNG")


def test_validate_of_standard_input_reports_duplicate_keys_with_the_rest(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("kind: fsm\nname: x\ninitial: S\nstates:\n  S: {}\n  S: {}\n  T: {drve: 1}\n")
    with open(path) as stdin:
        bad = cli("validate", "-", stdin=stdin)
    assert bad.returncode == 1
    assert bad.stderr.splitlines() == [
        "<stdin>:6:3: states.S: duplicate key 'S' (first at 5:3)",
        "<stdin>:7:7: states.T.drve: unknown key 'drve' (did you mean 'drive'?)",
    ]


def test_dash_writes_standard_output(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    root = Path(__file__).resolve().parent.parent
    trace = invoke("trace", str(root / FSM), "--duration", "1", "--format", "csv", "-o", "-")
    assert trace.exit_code == 0 and trace.stdout.startswith("step,t,x")
    graph = invoke("graph", str(root / FSM), "-o", "-")
    assert graph.exit_code == 0 and graph.stdout.startswith("stateDiagram-v2")
    picture = invoke("plot", str(root / FSM), "--duration", "2", "-o", "-")
    assert picture.exit_code == 0 and picture.stdout_bytes.startswith(b"\x89PNG\r\n\x1a\n")
    assert not (tmp_path / "-").exists()


def test_dash_is_refused_where_standard_output_holds_something_else():
    root = Path(__file__).resolve().parent.parent
    runs = invoke("run", str(root / FSM), "--duration", "1", "--trace-out", "-")
    assert runs.exit_code == 2
    assert "--trace-out: standard output holds the summary: name a .jsonl file" in runs.output
    table = invoke("compare", str(root / FSM), "--seeds", "0-1", "--duration", "1", "--plot", "-")
    assert table.exit_code == 2
    assert "--plot: standard output holds the table (or --json, --csv)" in table.output


@pytest.mark.parametrize("command", ["validate", "run", "trace", "graph", "plot", "compare"])
def test_a_missing_file_is_a_usage_error(command):
    result = invoke(command, "no/such/file.yaml")
    assert result.exit_code == 2 and "does not exist" in result.output
    assert ":0:0:" not in result.output


# -- inputs that are no regular file: refused before they are opened -------------------
# Reading a FIFO waits for a writer that never comes: every check runs under a timeout, so
# that a regression fails rather than hangs.

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs os.mkfifo")
FIFO = "is not a regular file (a FIFO)"
LEAF = "{type: action, name: A, drive: {linear: 0.1}}"


def _fifo(folder: Path, name: str = "ff.yaml") -> Path:
    path = folder / name
    os.mkfifo(path)
    return path


@needs_fifo
@pytest.mark.parametrize(
    "command",
    [
        ["validate"],
        ["run"],
        ["trace"],
        ["graph"],
        ["plot"],
        ["compare"],
        ["sweep", "--vary", "X=1,2"],
        ["compile"],
        ["test"],
    ],
)
def test_a_fifo_on_the_command_line_is_a_usage_error(tmp_path, command):
    fifo = _fifo(tmp_path)
    result = cli(command[0], str(fifo), *command[1:], timeout=60)
    assert result.returncode == 2
    what = "Path" if command[0] == "test" else "File"  # test takes folders too
    assert f"{what} '{fifo}' {FIFO}." in result.stderr
    assert result.stderr.startswith("Usage: roombactl ")


@needs_fifo
def test_an_included_fifo_is_a_located_error(tmp_path):
    _fifo(tmp_path)
    top = tmp_path / "incf.yaml"
    top.write_text("kind: bt\nname: f\ntree: {include: ff.yaml}\n")
    result = cli("validate", str(top), timeout=60)
    assert result.returncode == 1
    assert result.stderr == f"{top}:3:17: tree.include: 'ff.yaml' {FIFO}\n"


@needs_fifo
def test_a_fifo_as_a_world_file_is_a_located_error(tmp_path):
    fifo = _fifo(tmp_path)
    behavior = tmp_path / "wf.yaml"
    behavior.write_text(f"kind: bt\nname: f\nworld: ff.yaml\ntree: {LEAF}\n")
    named = cli("run", str(behavior), "--duration", "1", timeout=60)
    assert named.returncode == 1
    assert named.stderr == f"{behavior}:3:8: world: world file 'ff.yaml' {FIFO}\n"
    given = cli("run", FSM, "--world", str(fifo), "--duration", "1", timeout=60)
    assert given.returncode == 2
    assert f"Error: --world: world file '{fifo}' {FIFO}" in given.stderr


@needs_fifo
def test_a_fifo_as_a_specs_behavior_is_a_located_error(tmp_path):
    fifo = _fifo(tmp_path)
    spec = tmp_path / "s.spec.yaml"
    spec.write_text("behavior: ff.yaml\nexpect:\n  - always: v >= 0\n")
    result = cli("test", str(spec), timeout=60)
    assert result.returncode == 2
    assert f"{spec}:1:11: behavior: {os.path.relpath(fifo)} {FIFO}" in result.stderr


@needs_fifo
def test_a_fifo_in_a_folder_of_specs_is_passed_over(tmp_path):
    _fifo(tmp_path, "x.yaml")  # a behavior with an expect: block? Reading it would hang
    (tmp_path / "b.yaml").write_text(
        f"kind: bt\nname: b\ntree: {LEAF}\nexpect:\n  - always: v >= 0\n"
    )
    result = cli("test", str(tmp_path), timeout=60)
    assert result.returncode == 0, result.stderr


@needs_fifo
def test_the_api_refuses_a_fifo_as_a_usage_error(tmp_path):
    """Without reading it (that would hang), as the command line refuses it: a usage
    error naming the parameter (it was a diagnostic at 0:0, which is no location)."""
    fifo = _fifo(tmp_path)
    code = (
        "import roombactl\n"
        "try:\n"
        f"    roombactl.validate({str(fifo)!r})\n"
        "except roombactl.UsageError as exc:\n"
        "    print(exc)\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60
    )
    assert result.stdout == f"paths={str(fifo)!r}: {FIFO}\n"


def test_piped_output_is_not_wrapped_and_has_no_trailing_spaces():
    proc = cli("run", "tests/fixtures/bt_all_sequences.yaml", "--duration", "600")
    lines = proc.stdout.splitlines()
    assert all(line == line.rstrip() for line in lines)
    warnings = [line for line in lines if line.startswith("⚠")]
    assert warnings and all(line.endswith(" s") for line in warnings), warnings
    assert any(len(line) > 120 for line in warnings)  # one line each, however long
    narrow = cli("run", FSM, "--duration", "60", env={"COLUMNS": "50"})
    assert max(len(line) for line in narrow.stdout.splitlines()) <= 50


def test_shell_completion_of_behavior_files_and_worlds():
    def complete(*words: str) -> list[str]:
        proc = cli(
            env={
                "_ROOMBACTL_COMPLETE": "bash_complete",
                "COMP_WORDS": " ".join(["roombactl", *words]),
                "COMP_CWORD": str(len(words)),
            }
        )
        return proc.stdout.splitlines()

    files = complete("run", "behaviors/f")
    assert "plain,behaviors/fsm.yaml" in files and "plain,behaviors/fsm-signed-turn.yaml" in files
    assert "plain,behaviors/" in complete("run", "beh")
    assert complete("run", FSM, "--world", "fur") == ["plain,furnished-lab"]


# -- notebooks: plotting never touches the global backend ------------------------------


def test_plotting_leaves_matplotlibs_backend_alone(tmp_path):
    code = f"""
import sys, matplotlib
matplotlib.use("pdf")
before = matplotlib.get_backend()
from roombactl.sim.api import plot_data, prepare
from roombactl.sim.observe import plot as plotting
data = plot_data(prepare({FSM!r}), duration=3, seed=0, track_first=True)
for kind in plotting.KINDS:
    plotting.draw(kind, data, {str(tmp_path)!r} + "/" + kind + ".png")
plotting.draw_compare({{"a": {{"runs": 1, "mean": [0, 1, 2], "min": [0, 1, 2], "max": [0, 1, 2]}}}},
                      {str(tmp_path)!r} + "/c.svg")
from roombactl.sim.observe.sweep_plot import draw_sweep
draw_sweep(["A"], [{{"A": 1.0}}, {{"A": 2.0}}], [{{"mean": 1, "min": 0, "max": 2}}] * 2,
           {str(tmp_path)!r} + "/s.png", best=0)
assert matplotlib.get_backend() == before, matplotlib.get_backend()
assert "matplotlib.pyplot" not in sys.modules
print("ok")
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.stdout == "ok\n", proc.stderr


def test_a_deferred_ctrl_c_only_asks_the_run_to_stop(monkeypatch):
    """Inside deferred() the first Ctrl-C sets a flag (the run stops between blocks, rows
    whole); outside it raises KeyboardInterrupt; the handler is the CLI's only."""
    from roombactl.sim import interrupts

    previous = signal.getsignal(signal.SIGINT)
    monkeypatch.setattr(interrupts, "_requested", False)
    try:
        interrupts.install()
        with interrupts.deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # let the handler run (it runs between bytecodes)
            assert interrupts.requested() and interrupts.stop_hook()
        monkeypatch.setattr(interrupts, "_requested", False)
        interrupts.install()
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1)
    finally:
        signal.signal(signal.SIGINT, previous)


def test_live_with_the_fast_engine_is_a_usage_error_even_without_a_terminal():
    result = invoke("run", FSM, "--live", "--engine", "fast")
    assert result.exit_code == 2
    assert "--live animates the run as it goes: use --engine python" in result.output


@pytest.mark.parametrize(
    "args",
    [
        ["run", FSM, "--duration", "10", "--coverage-at", "5,30"],
        ["compare", FSM, "--seeds", "0", "--duration", "10", "--coverage-at", "5,30"],
    ],
)
def test_a_coverage_checkpoint_after_the_run_says_it_has_no_figure(args):
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0
    assert "warning: --coverage-at 30: after the run's end (10 s), no figure" in result.stderr
    fine = CliRunner().invoke(main, [*args[:-1], "5"])
    assert "--coverage-at" not in fine.stderr
