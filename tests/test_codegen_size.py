"""The generated code grows with the behavior, not with the ways into its parts: a state's
tree (and so a machine leaf in it, and that machine's trees ...) is emitted once, after
the dispatch on the leaf, not once per transition that can end in its state; so files
chained through `tree: {fsm: next.yaml}` in nested compound states compile to code about
the sum of theirs, where it was their product (69 KB, 2.5 MB, 78 MB for 1, 2, 3 files)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import roombactl
from roombactl.sim import fastpath

# The folder that holds the roombactl package under test (installed or a source tree).
PYTHONPATH = str(Path(roombactl.__file__).absolute().parent.parent)
MEMORY = 2 * 1024**3  # address space of a child that compiles a chain (the old code's
# 4-file chain needed 23 GB)
TIMEOUT = 60


def write_chain(folder: Path, files: int, depth: int = 24) -> Path:
    """``files`` FSMs, each ``depth`` compound states deep, each level with a transition
    that re-enters it; the innermost state of each runs the next file as a machine leaf
    (the last one drives). Returns the first."""
    for k in range(files):
        lines = [f"kind: fsm\nname: m{k}\ninitial: L0\nstates:"]
        pad = "  "
        for d in range(depth):
            lines += [
                f"{pad}L{d}:",
                f"{pad}  transitions: [{{when: t > {d + 1}, to: L{d}}}]",
                f"{pad}  initial: L{d + 1}",
                f"{pad}  states:",
            ]
            pad += "    "
        leaf = f"tree: {{fsm: f{k + 1}.yaml}}" if k + 1 < files else "drive: {linear: 0.1}"
        lines += [f"{pad}L{depth}:", f"{pad}  {leaf}"]
        (folder / f"f{k}.yaml").write_text("\n".join(lines) + "\n", encoding="utf-8")
    return folder / "f0.yaml"


def _limit_memory() -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (MEMORY, MEMORY))


def bounded(*args: str) -> subprocess.CompletedProcess:
    """The command line in a child with a capped address space and a timeout, so that code
    that blows up fails the test instead of taking the machine down."""
    command = [sys.executable, "-m", "roombactl", *args]
    env = {**os.environ, "PYTHONPATH": PYTHONPATH}
    limits = {"timeout": TIMEOUT, "preexec_fn": _limit_memory}
    return subprocess.run(command, capture_output=True, text=True, env=env, **limits)


def compiled_lines(path: Path) -> int:
    done = bounded("compile", str(path))
    assert done.returncode == 0, done.stderr[-2000:]
    return len(done.stdout.splitlines())


@pytest.mark.skipif(os.name != "posix", reason="rlimits")
def test_a_chain_of_machine_leaves_compiles_to_the_sum_of_its_files(tmp_path):
    sizes = []
    for files in (1, 4):
        folder = tmp_path / f"chain{files}"
        folder.mkdir()
        sizes.append(compiled_lines(write_chain(folder, files)))
    one, four = sizes
    assert four < 5 * one, sizes  # it was about 35 times more per file


@pytest.mark.skipif(os.name != "posix", reason="rlimits")
def test_a_chain_of_machine_leaves_runs(tmp_path):
    path = write_chain(tmp_path, 4)
    done = bounded("run", str(path), "--duration", "30", "--no-coverage", "--engine", "python")
    assert done.returncode == 0, done.stderr[-2000:]
    assert "m0" in done.stdout


def test_a_tree_state_drives_on_its_entry_tick_over_its_parent_s_drive(write):
    """Its tree drives, on the tick it is entered too, whatever its parent's drive is; a
    drive that changes with time used to win on the entry tick (it ran after the tree)."""
    rows = {}
    for drive in ("0.1", "0.1 + 0.01 * t"):
        path = write(
            f"""\
            kind: fsm
            name: corner
            sim: {{dt: 0.5, duration: 3}}
            initial: P
            states:
              P:
                drive: {{linear: {drive}, angular: 0}}
                initial: A
                states:
                  A:
                    transitions: [{{when: t > 0.7, to: B}}]
                  B:
                    tree: {{type: action, name: Go, drive: {{linear: 0.3, angular: 0}}}}
            """
        )
        rows[drive] = [(row.active, row.v) for row in roombactl.trace(path)]
    for trace in rows.values():
        entered = next(n for n, (active, _) in enumerate(trace) if active == "P/B/Go")
        assert [v for _, v in trace[entered:]] == [0.3] * (len(trace) - entered), trace


def write_history(folder: Path, children: int) -> Path:
    """A compound state with history and ``children`` children, each with a transition
    that re-enters it: each transition enters each child anew (code ~ children²)."""
    lines = ["kind: fsm\nname: hist\ninitial: H\nstates:\n  H:\n    history: true"]
    lines += ["    initial: C0\n    states:"]
    for i in range(children):
        lines.append(
            f"      C{i}: {{drive: {{linear: 0.1}}, transitions: [{{when: t > 1, to: H}},"
            f" {{when: bumper, to: C{(i + 1) % children}}}]}}"
        )
    path = folder / "hist.yaml"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


LIMIT = "its compiled code is over its limit of 500,000 lines (or 50 MB)"


@pytest.mark.skipif(os.name != "posix", reason="rlimits")
@pytest.mark.parametrize("command", ["validate", "compile", "run"])
def test_code_past_its_limit_is_a_located_error_found_as_it_is_written(tmp_path, command):
    """2,000 children: 16 million lines (the old code ran out of 2 GB building them)."""
    path = write_history(tmp_path, 2000)
    done = bounded(command, str(path))
    assert done.returncode == 1, done.stderr[-2000:]
    assert done.stderr == (
        f"{path}:1:1: (file): the behavior is too big to compile: {LIMIT}: split it into smaller ones\n"
    )


@pytest.mark.skipif(os.name != "posix", reason="rlimits")
def test_code_past_its_limit_is_located_at_the_outermost_machine_leaf(tmp_path):
    write_history(tmp_path, 2000)
    top = tmp_path / "top.yaml"
    top.write_text(
        "kind: fsm\nname: top\ninitial: A\nstates:\n  A:\n    tree: {fsm: hist.yaml}\n",
        encoding="utf-8",
    )
    done = bounded("run", str(top), "--no-coverage")
    assert done.returncode == 1, done.stderr[-2000:]
    assert done.stderr == (
        f"{top}:6:17: states.A.tree.fsm: the behavior is too big to compile: {LIMIT}"
        " (past it in this machine leaf's code): split it into smaller ones\n"
    )


def test_a_behavior_at_its_limit_compiles_and_runs_and_one_line_more_does_not(
    tmp_path, monkeypatch
):
    from roombactl.engine.compile import base, compile_behavior
    from roombactl.engine.errors import BehaviorFileError

    path = write_history(tmp_path, 20)
    compiled = compile_behavior(roombactl.prepare(path).behavior)
    longest = max(len(compiled.init), len(compiled.tick))  # each writer has the limit
    monkeypatch.setattr(base, "MAX_CODE_LINES", longest)
    assert roombactl.run(path, duration=20, coverage=False).steps > 0
    assert len(roombactl.trace(path, duration=20)) > 0  # events on: their lines are free
    monkeypatch.setattr(base, "MAX_CODE_LINES", longest - 1)
    with pytest.raises(BehaviorFileError, match="too big to compile"):
        roombactl.prepare(path)


def test_a_5000_state_machine_is_well_inside_the_limit():
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "benchmarks"))
    try:
        from big_fsm import big_fsm_text
    finally:
        sys.path.pop(0)
    from roombactl.engine.compile import base, compile_behavior
    from roombactl.engine.validate import validate_text

    compiled = compile_behavior(validate_text(big_fsm_text(5000)), events=True)
    assert len(compiled.tick) + len(compiled.init) < base.MAX_CODE_LINES / 3


GO = "{type: action, name: Go, drive: {linear: 0.1}}"


def write_nested(folder: Path, depths: list[int]) -> Path:
    """FSM files each running the next from its one state's tree, ``depths[k]`` sequences
    deep in file k (the last file's innermost leaf drives): each level nests the tick's
    code one level deeper. Returns the first."""
    for k, depth in enumerate(depths):
        last = k + 1 == len(depths)
        tree = GO if last else f"{{fsm: f{k + 1}.yaml}}"
        for _ in range(depth):
            tree = f"{{type: sequence, children: [{tree}]}}"
        text = f"kind: fsm\nname: f{k}\ninitial: A\nstates:\n  A:\n    tree: {tree}\n"
        (folder / f"f{k}.yaml").write_text(text, encoding="utf-8")
    return folder / "f0.yaml"


def test_code_nested_deeper_than_python_compiles_fails_validation_as_it_fails_run(tmp_path):
    """A file that validates runs: a chain of trees 96 levels deep in the tick (CPython
    compiles 99, and sim.runner's loop adds 4) passed validate and failed run."""
    from roombactl.engine.compile.fsm import compile_fsm
    from roombactl.engine.runtime import Controller
    from roombactl.engine.validate import validate_file

    for name, depths in (("at", [22, 22, 23, 23]), ("past", [22, 23, 23, 23])):
        (tmp_path / name).mkdir()
        path = write_nested(tmp_path / name, depths)
        tick = compile_fsm(validate_file(str(path))).tick
        levels = max(len(line) - len(line.lstrip(" ")) for line in tick) // 4
        assert levels == {"at": 95, "past": 96}[name]
        if name == "at":  # it runs in every host
            assert roombactl.run(path, duration=1, coverage=False, engine="python").steps
            if fastpath.available():  # (the floors' environment has no numba)
                assert roombactl.run(path, duration=1, coverage=False, engine="fast").steps
            Controller(validate_file(str(path)))
            continue
        error = (
            f"{path}:1:1: (file): the behavior is too big to compile (too many levels of"
            " indentation): split it into smaller ones\n"
        )
        for command in ("validate", "run"):
            done = bounded(command, str(path))
            assert (done.returncode, done.stderr) == (1, error), command
