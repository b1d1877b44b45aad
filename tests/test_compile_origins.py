"""The generated code names what it runs: every branch of an FSM's dispatch on its state
(``if s == k:``, in a chain or in the binary tree of a big machine) opens with the
``# yaml LINE:COL states.NAME`` comment of that state, as a tree's nodes do; a line of an
included file says which file in spaces, not tabs (README, "roombactl compile")."""

from __future__ import annotations

import re
from pathlib import Path

from click.testing import CliRunner
from roombactl.cli import main

ROOT = Path(__file__).resolve().parent.parent


def compiled(path: str) -> list[str]:
    result = CliRunner().invoke(main, ["compile", path])
    assert result.exit_code == 0, result.output
    return result.output.splitlines()


def branch_comments(lines: list[str], local: str = "s") -> dict[int, str]:
    """The comment on the first line of each ``if/elif <local> == k:`` branch of the tick,
    by k (the tick: the init before the loop, which enters the initial state, has none)."""
    out: dict[int, str] = {}
    tick = next(n for n, line in enumerate(lines) if line.strip().startswith("for k in range("))
    for n, line in enumerate(lines[tick:], start=tick):
        if m := re.fullmatch(rf" *(?:el)?if {local} == (\d+):", line):
            out.setdefault(int(m.group(1)), lines[n + 1].strip())
    return out


# Ten states, one a line from line 5 (S0) to line 14 (S9): past the 8 one if/elif chain
# holds, so dispatch is a binary tree of `s < k` tests over short chains.
TEN = "kind: fsm\nname: ten\ninitial: S0\nstates:\n" + "".join(
    f"  S{k}: {{drive: {{linear: 0.1}}, transitions: [{{when: 't > 1', to: S{(k + 1) % 10}}}]}}\n"
    for k in range(10)
)


def test_every_state_of_a_big_flat_machine_is_named_at_its_branch(write):
    lines = compiled(write(TEN))
    assert any(re.fullmatch(r" *if s < \d+:", line) for line in lines)  # the binary tree
    # S3 is on line 8; its mapping `{drive: ...}` starts after "  S3: ", at column 7.
    assert branch_comments(lines) == {k: f"# yaml {5 + k}:7 states.S{k}" for k in range(10)}


def test_every_state_of_the_lab_machine_is_named_at_its_branch():
    lines = compiled(str(ROOT / "behaviors" / "fsm.yaml"))
    assert branch_comments(lines) == {
        0: "# yaml 22:5 states.MoveForward",  # the line below `MoveForward:`, line 21
        1: "# yaml 28:5 states.MoveInSpiral",
        2: "# yaml 36:5 states.GoBack",
        3: "# yaml 41:5 states.Rotate",
    }


NESTED = """\
kind: fsm
name: nested
initial: Work
states:
  Work:
    initial: Forward
    history: true
    transitions:
      - {when: 't > 30', to: Rest}
    states:
      Forward:
        drive: {linear: 0.2}
        transitions:
          - {when: bumper, to: Turn}
      Turn:
        drive: {angular: 1}
        transitions:
          - {when: 't > 1', to: Forward}
  Rest:
    drive: {linear: 0}
    transitions:
      - {when: 't > 5', to: Work}
"""


def test_every_leaf_of_a_hierarchical_machine_is_named_at_its_branch(write):
    lines = compiled(write(NESTED))
    # States are numbered parents first: Work 0, Forward 1, Turn 2, Rest 3.
    assert branch_comments(lines) == {
        1: "# yaml 12:9 states.Work.states.Forward",
        2: "# yaml 16:9 states.Work.states.Turn",
        3: "# yaml 20:5 states.Rest",
    }
    # Re-entering Work with history: a branch per child it may resume, each named.
    history = branch_comments(lines, r"h_\w+")
    assert history == {
        1: "# yaml 12:9 states.Work.states.Forward",
        2: "# yaml 16:9 states.Work.states.Turn",
    }


def test_an_included_file_is_named_with_spaces(monkeypatch):
    monkeypatch.chdir(ROOT)
    lines = compiled("behaviors/clean-and-dock.yaml")
    assert not any("\t" in line for line in lines)
    assert "# yaml 17:5 leaves.MoveForward @ behaviors/parts/cleaning.yaml @ " + (
        "behaviors/clean-and-dock.yaml:36:25"
    ) in [line.strip() for line in lines]
    assert branch_comments(lines)[1] == "# yaml 36:9 states.Work.states.Clean"


def test_a_machine_leaf_names_its_states_in_its_file(tmp_path, monkeypatch):
    (tmp_path / "behaviors").mkdir()
    (tmp_path / "behaviors" / "fsm.yaml").write_bytes(
        (ROOT / "behaviors" / "fsm.yaml").read_bytes()
    )
    (tmp_path / "lab-leaf.yaml").write_text(
        "kind: bt\nname: leaf\ntree: {fsm: behaviors/fsm.yaml, name: lab}\n", encoding="utf-8"
    )
    monkeypatch.chdir(tmp_path)
    got = branch_comments(compiled("lab-leaf.yaml"), "s_lab")
    at = " @ behaviors/fsm.yaml @ lab-leaf.yaml:3:13"  # the `fsm:` value that names the file
    assert got == {
        0: "# yaml 22:5 states.MoveForward" + at,
        1: "# yaml 28:5 states.MoveInSpiral" + at,
        2: "# yaml 36:5 states.GoBack" + at,
        3: "# yaml 41:5 states.Rotate" + at,
    }


def test_an_origin_comment_reads_back_files_whose_names_hold_its_separator():
    from roombactl.engine.compile.base import ORIGIN, ORIGIN_FILE, origin_in, origin_part

    files = ["a @ b/parts/escape.yaml", '"quoted".yaml', "plain/x.yaml:3:4"]
    line = f"{ORIGIN}20:48 leaves.GoBack" + "".join(ORIGIN_FILE + origin_part(f) for f in files)
    assert origin_part("plain/x.yaml") == "plain/x.yaml"  # (the common case reads as is)
    found = origin_in([line, "x = 1"], 2)
    assert (found.file, found.line, found.col, found.text) == (files[0], 20, 48, "leaves.GoBack")
    assert found.chain == tuple(files[1:])


def test_a_run_time_error_in_an_included_file_under_a_folder_named_with_at(tmp_path):
    import shutil

    from roombactl.engine.errors import SimulationError
    from roombactl.sim.api import run

    folder = tmp_path / "a @ b"
    shutil.copytree(ROOT / "behaviors" / "parts", folder / "parts")
    shutil.copy(ROOT / "behaviors" / "clean-and-dock.yaml", folder)
    escape = folder / "parts" / "escape.yaml"
    text = escape.read_text()
    old = "drive: {linear: BACKWARD_SPEED, angular: 0}"
    assert old in text
    escape.write_text(text.replace(old, 'drive: {linear: BACKWARD_SPEED, angular: "sqrt(t - 1)"}'))
    from roombactl.sim import fastpath

    for engine in ("python", "fast") if fastpath.available() else ("python",):
        try:
            run(str(folder / "clean-and-dock.yaml"), duration=120, engine=engine)
        except SimulationError as exc:
            message = str(exc)
        else:
            raise AssertionError("the run should fail at GoBack's drive")
        assert message.startswith(f"{escape}:20:48: leaves.GoBack.on_enter.drive.angular: ")
        assert message.endswith(
            f"(included from {folder}/parts/cleaning.yaml:33:17, "
            f"from {folder}/clean-and-dock.yaml:36:25)"
        )
