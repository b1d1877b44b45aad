"""Variables: typed by their initial value, set by hooks (on_enter, each_tick, on_exit,
on_halt), by FSM transitions' `do:`, shared only when declared, and shown in traces with
--vars."""

from __future__ import annotations

import json

import pytest
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_text
from roombactl.sim.api import trace_records

DT = 1 / 60

COUNTER = """\
kind: fsm
name: counter
variables: {bumps: 0, on_wall: false, left: 0}
initial: Go
states:
  Go:
    drive: {linear: 1}
    on_exit: {left: t}
    transitions:
      - {when: t > 0.04, to: Back, do: {bumps: bumps + 1, on_wall: true}}
  Back:
    on_enter: {drive: {linear: -1}}
    on_exit: {on_wall: false}
    transitions:
      - {when: "t > 0.02 and on_wall", to: Go, do: {bumps: bumps + 10}}
"""


def test_fsm_on_exit_then_do_then_on_enter_and_bools(write):
    rows = trace_records(write(COUNTER), duration=12 * DT, variables=["bumps", "on_wall", "left"])
    got = [(r[8], r[9], r[10]) for r in rows]
    # Go runs until t > 0.04 (its 3rd check after entry); the transition adds 1 and sets
    # on_wall; Back leaves after t > 0.02, its on_exit clears on_wall, then do adds 10.
    fired = [i for i in range(1, len(got)) if got[i][0] != got[i - 1][0]]
    assert fired, got
    first = fired[0]
    assert got[first] == ("Back", 1.0, True)
    assert rows[first][11] > 0.04  # left: Go's timer when it was left
    back_to_go = fired[1]
    assert got[back_to_go] == ("Go", 11.0, False)
    assert all(isinstance(r[10], bool) for r in rows)


def test_boolean_variables_are_checked_in_every_expression():
    bad = COUNTER.replace("drive: {linear: 1}", "drive: {linear: on_wall}")
    with pytest.raises(BehaviorFileError) as exc:
        validate_text(bad, "c.yaml")
    assert "states.Go.drive.linear: expected a number, got a condition" in str(exc.value)
    bad = COUNTER.replace("do: {bumps: bumps + 10}", "do: {on_wall: 3}")
    with pytest.raises(BehaviorFileError) as exc:
        validate_text(bad, "c.yaml")
    assert "transitions[0].do.on_wall: expected a condition (true/false), got a number" in str(
        exc.value
    )


def test_a_variable_set_in_one_state_and_read_in_another_must_be_declared():
    text = """\
kind: fsm
name: s
initial: A
states:
  A:
    on_enter: {turn: 2}
    transitions: [{when: t > turn, to: B}]
  B:
    transitions: [{when: t > turn, to: A}]
"""
    with pytest.raises(BehaviorFileError) as exc:
        validate_text(text, "s.yaml")
    (diag,) = exc.value.diagnostics
    assert diag.path == "states.B.transitions[0].when"
    assert "'turn' is not declared under `variables:`, so it is local to A" in diag.message


def test_locals_have_readable_names():
    from roombactl.engine.compile import compile_behavior

    compiled = compile_behavior(
        validate_text(
            """\
kind: bt
name: r
variables: {turns: 0}
leaves:
  Rotate: {on_enter: {turn_time: 1, turns: turns + 1}, drive: {angular: 1}, success: t > turn_time}
tree: {type: sequence, name: Main, children: [Rotate]}
"""
        )
    )
    code = "\n".join(compiled.init + compiled.tick)
    for local in ("t_Rotate", "var_turns", "var_turn_time_Rotate", "pos_Main", "in_Rotate"):
        assert local in code


def test_vars_columns_in_csv_jsonl_and_table(write, tmp_path):
    path = write(COUNTER)
    runner = CliRunner()
    csv = runner.invoke(
        main, ["trace", path, "--vars", "bumps,on_wall", "--format", "csv", "--duration", "0.1"]
    )
    assert csv.exit_code == 0, csv.output
    lines = csv.output.splitlines()
    assert lines[0] == "step,t,x,y,theta,v,w,bumper,active,bumps,on_wall"
    assert lines[1].endswith(",Go,0.0,false")
    saved = tmp_path / "t.jsonl"
    out = runner.invoke(
        main,
        ["trace", path, "--vars", "on_wall", "--format", "jsonl", "-o", str(saved)],
    )
    assert out.exit_code == 0, out.output
    header, first = (json.loads(x) for x in saved.read_text().splitlines()[:2])
    assert header["variables"] == ["on_wall"] and first["on_wall"] is False
    table = runner.invoke(main, ["trace", str(saved)])
    assert table.exit_code == 0 and "on_wall" in table.output and "true" in table.output
    bad = runner.invoke(main, ["trace", path, "--vars", "bump"])
    assert bad.exit_code == 2 and "did you mean 'bumps'?" in bad.output


def test_the_table_shows_a_column_of_whole_numbers_without_decimals(write):
    # bumps counts (0, 1, 11, 12): no decimals; left holds a time (0, then 0.05): three
    # decimals on every row, its 0 too; a true/false stays a word.
    got = CliRunner().invoke(
        main, ["trace", write(COUNTER), "--vars", "bumps,left,on_wall", "--duration", "0.2"]
    )
    assert got.exit_code == 0, got.output
    rows = [line.split()[-3:] for line in got.output.splitlines() if line.startswith("  0.")]
    assert rows == [
        ["0", "0.000", "false"],
        ["1", "0.050", "true"],
        ["11", "0.050", "false"],
        ["12", "0.050", "true"],
        ["12", "0.050", "true"],
    ]


def test_compile_prints_the_loop_with_yaml_line_comments(tmp_path):
    runner = CliRunner()
    out = runner.invoke(main, ["compile", "behaviors/bt.yaml", "--world", "apartment"])
    assert out.exit_code == 0, out.output
    text = out.output
    assert "for world 'apartment'" in text.splitlines()[0]
    assert "# yaml 26:14 leaves.MoveForward.failure" in text
    assert "t_MoveForward" in text and "def run(steps, emit, hook):" in text
    compile(text, "loop.py", "exec")  # it is the real, complete source
    target = tmp_path / "loop.py"
    assert runner.invoke(main, ["compile", "behaviors/fsm.yaml", "-o", str(target)]).exit_code == 0
    assert "# yaml " in target.read_text()


ESCAPE = """\
kind: bt
name: escape
variables: {escapes: 0}
leaves:
  GoBack:
    on_enter: {escapes: escapes + 1, drive: {linear: -0.1}}
    success: t > 0.05
tree: {type: sequence, name: escape, children: [GoBack]}
"""


def test_vars_of_a_name_private_to_several_instances_is_an_error_naming_them(write):
    write(ESCAPE, "escape.yaml")
    path = write(
        """\
        kind: bt
        name: two
        tree:
          type: sequence
          name: root
          children:
            - {include: escape.yaml, name: first}
            - {include: escape.yaml, name: second}
        """
    )
    got = CliRunner().invoke(main, ["trace", path, "--vars", "escapes", "--duration", "0.2"])
    assert got.exit_code == 2
    assert (
        "Error: --vars escapes: 'escapes' is private to each of 2 instances (root/first, "
        "root/second), so the name alone is ambiguous; to read one, remap: it to a variable of"
    ) in got.output


def test_an_ambiguous_name_of_machine_leaves_names_the_leaves(write):
    """A machine leaf has no tree node inside it: its instances were 'an included instance'."""
    machine = (
        "{variables: {k: 0.0}, initial: A, states: {A: {on_enter: {k: 1}, drive: {linear: k}}}}"
    )
    write(
        "kind: fsm\nname: m\nvariables: {z: 0.0}\ninitial: A\nstates: {A: {on_enter: {z: 1}}}\n",
        "m.yaml",
    )
    path = write(
        f"""\
        kind: bt
        name: two
        tree:
          type: parallel
          name: root
          children:
            - {{fsm: {machine}}}
            - {{fsm: {machine}}}
            - {{fsm: m.yaml, name: one}}
            - {{fsm: m.yaml, name: other}}
        """
    )
    for name, paths in (("k", "root/fsm1, root/fsm2"), ("z", "root/one, root/other")):
        got = CliRunner().invoke(main, ["trace", path, "--vars", name, "--duration", "0.2"])
        assert got.exit_code == 2, got.output
        assert f"'{name}' is private to each of 2 instances ({paths}), so" in got.output


def test_vars_reads_the_files_own_variable_before_an_instances_private_one(write):
    write(ESCAPE, "escape.yaml")
    own = write(
        """\
        kind: bt
        name: own
        variables: {escapes: 0}
        tree:
          type: sequence
          name: root
          children: [{include: escape.yaml, name: first}]
        """
    )
    rows = trace_records(own, duration=0.2, variables=["escapes"])
    assert {r[9] for r in rows} == {0.0}  # the instance counts in its own, private copy
    alone = write(
        """\
        kind: bt
        name: alone
        tree: {include: escape.yaml, name: first}
        """
    )
    rows = trace_records(alone, duration=0.2, variables=["escapes"])
    assert rows[-1][9] >= 1.0  # one instance: its private variable, by name
