"""roombactl test: spec validation, runs, quantifiers, reports, exit codes, JUnit, JSON,
early stop, counterexamples that replay exactly, behavior coverage, the pytest plugin."""

from __future__ import annotations

import itertools
import json
import os
import textwrap
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from click.testing import CliRunner
from docs_pages import examples  # tests/ is on sys.path
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.expressions import ExpressionError, Scope, compile_expr
from roombactl.engine.validate import validate_text
from roombactl.sim.api import run, trace_records
from roombactl.sim.specs.runner import RunRecord, RunTask, SeedOutcome, plan, run_tasks, verdicts
from roombactl.sim.specs.session import run_session
from roombactl.sim.specs.validate import discover, load_spec

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parent.parent
FSM = str(ROOT / "behaviors" / "fsm.yaml")
BROKEN = str(ROOT / "tests" / "fixtures" / "bt_all_sequences.spec.yaml")
CLEAN_AND_DOCK = str(ROOT / "behaviors" / "clean-and-dock.yaml")


@pytest.fixture
def spec(tmp_path):
    """Write a spec about the lab FSM (dedented YAML body after `behavior:`)."""

    def _spec(body: str, name: str = "x.spec.yaml", behavior: str = FSM) -> str:
        path = tmp_path / name
        path.write_text(f"behavior: {behavior}\n" + textwrap.dedent(body), encoding="utf-8")
        return str(path)

    return _spec


def errors_of(path: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        load_spec(path)
    return [d.render() for d in info.value.diagnostics]


def column(path: str, line: int, part: str) -> int:
    """The column of ``part``'s first character on ``line`` of the file ``path``."""
    return Path(path).read_text(encoding="utf-8").splitlines()[line - 1].index(part) + 1


# -- validation ---------------------------------------------------------------------------------
def test_an_invalid_behavior_hides_none_of_the_specs_syntax_mistakes(tmp_path):
    """A spec whose behavior file is invalid still reports its own expressions' syntax
    (review 68: they showed only once the behavior was mended), with the same lines a
    spec of a valid behavior gets; names need the behavior, so they wait for it."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: fsm\nname: b\ninitial: A\nstates: {A: {drive: {linear: zz}}}\n")
    good = tmp_path / "good.yaml"
    good.write_text(bad.read_text().replace("zz", "0.1"))
    body = (
        "expect:\n  - {at: 1, expect: coverage >= 0 +}\n  - {always: v <}\n"
        "  - {always: in_state('Nowhere')}\n"
    )
    found = {}
    for name in ("bad", "good"):
        path = tmp_path / f"{name}.spec.yaml"
        path.write_text(f"behavior: {name}.yaml\n" + body)
        found[name] = [e.split(": ", 1)[1] for e in errors_of(str(path)) if str(path) in e]
    syntax = ["expect[0].expect: invalid expression: invalid syntax",
              "expect[1].always: invalid expression: invalid syntax"]  # fmt: skip
    assert found["bad"][0].startswith("behavior: the behavior file ")
    assert found["bad"][0].endswith("bad.yaml is invalid (see its errors)")
    assert found["bad"][1:] == syntax
    assert found["good"][:2] == syntax and "Nowhere" in found["good"][2]


def test_duplicate_keys_and_refused_tags_come_with_the_specs_other_mistakes(spec):
    """A spec's load problems (a duplicate key, a tag it has no use for) are reported in
    the same pass as its other mistakes, in reading order, as a behavior file's are (they
    were reported alone, and the rest only once they were fixed)."""
    path = spec(
        """\
        seeds: 0-1
        seeds: 0-2
        duration: !foo 60
        expect:
          - {at: 30, expect: coverage >= 2 +}
        """
    )
    assert [e.split(": ", 2)[:2] for e in errors_of(path)] == [
        [f"{path}:3:1", "seeds"],
        [f"{path}:4:11", "duration"],
        [f"{path}:6:37", "expect[0].expect"],  # where the missing part goes
    ]
    assert "duplicate key 'seeds' (first at 2:1)" in errors_of(path)[0]
    good = spec("expect:\n  - {at: 30, expect: coverage >= 0}\n", name="dup.spec.yaml")
    Path(good).write_text(Path(good).read_text() + "duration: 60\nduration: 30\n")
    assert [e.split(": ", 2)[1] for e in errors_of(good)] == ["duration"]  # alone: a problem


def test_every_mistake_is_located_with_did_you_mean(spec):
    path = spec(
        """\
        seeds: 0-1
        expect:
          - always: in_state('Rotat')
          - nevr: bumper
          - eventually: turn_tme > 0
          - after: bumper
            then: in_state('GoBack')
          - at: 10
            expect: coverage >= 0.5
            for: meen
          - no_faults: [stuk]
          - always: coverage > 0.1
          - always: wall_distance > 0.1
        """
    )
    got = errors_of(path)
    rotat = column(path, 4, "'Rotat'")  # the unknown state is the name function's argument
    assert (
        f"{path}:4:{rotat}: expect[0].always: unknown state 'Rotat' (did you mean 'Rotate'?)" in got
    )
    assert any(
        e.startswith(f"{path}:5:5: expect[1].nevr: unknown key 'nevr' (did you mean 'never'?)")
        for e in got
    )
    assert (
        f"{path}:6:17: expect[2].eventually: unknown name 'turn_tme' (did you mean 'turn_time'?)"
        in got
    )
    assert f"{path}:7:5: expect[3].within: missing required key 'within' for after" in got
    assert any(e.startswith(f"{path}:11:10: expect[4].for: expected all, mean") for e in got)
    assert any("(did you mean 'mean'?)" in e for e in got)
    assert any(
        e.startswith(
            f"{path}:12:17: expect[5].no_faults[0]: unknown fault 'stuk' (did you mean 'stuck'?)"
        )
        for e in got
    )
    assert (
        f"{path}:13:13: expect[6].always: coverage is known at an instant only: use at: T with expect: coverage >= F"
        in got
    )
    assert (
        f"{path}:14:13: expect[7].always: the behavior never reads wall_distance, so its runs do not compute it; a spec can read the sensors its behavior reads"
        in got
    )


def test_forms_and_their_keys_are_checked(spec):
    got = errors_of(
        spec(
            """\
            expect:
              - always: bumper
                never: bumper
              - always: bumper
                within: 3
              - at: 1000
                expect: x > 0
              - at: 10
                expect: x > 0 and y > 0
                for: mean
              - at: 10
                expect: x
              - eventually: true
                for: {fraction: 1.5}
              - {}
            """
        )
    )
    text = "\n".join(got)
    assert "one form per expectation: always and never" in text
    assert "'within' belongs with eventually or after, not always" in text
    assert "expect[2].at: must be between" in text  # beyond the duration (60 s)
    assert "for: mean needs at: T with expect: <number> <op> <number>" in text
    assert "expect[4].expect: expected a condition (true/false), got a number" in text
    assert "fraction must be a number in (0, 1]" in text
    assert "an expectation needs one of: always, never, eventually, after, at, no_faults" in text


def test_spec_file_keys_and_behavior_are_checked(spec, tmp_path):
    path = tmp_path / "a.spec.yaml"
    path.write_text("behaviour: x.yaml\nexpect: []\n", encoding="utf-8")
    got = errors_of(str(path))
    assert f"{path}:1:1: behaviour: unknown key 'behaviour' (did you mean 'behavior'?)" in got
    assert not any("missing required key 'behavior'" in e for e in got)  # one mistake
    path.write_text("behavior: nowhere.yaml\nexpect: [{always: true}]\n", encoding="utf-8")
    assert any("no such behavior file" in e for e in errors_of(str(path)))
    bad = tmp_path / "bad.yaml"
    bad.write_text("kind: fsm\nname: b\ninitial: A\nstates: {A: {drve: {}}}\n", encoding="utf-8")
    path.write_text("behavior: bad.yaml\nexpect: [{always: true}]\n", encoding="utf-8")
    got = errors_of(str(path))
    assert any("unknown key 'drve'" in e and "bad.yaml" in e for e in got)
    assert any(e.startswith(f"{path}:1:11: behavior: the behavior file") for e in got)


def test_what_needs_no_behavior_is_checked_when_the_behavior_is_missing(tmp_path):
    """Only the missing behavior was reported; the rest appeared once it was fixed."""
    path = tmp_path / "bad.spec.yaml"
    path.write_text(
        "behavior: nothere.yaml\nseeds: 5-1\nduration: -3\nexpect:\n"
        "  - always: v > 0\n    within: 3\n  - no_faults: [stuk]\n    for: meen\n",
        encoding="utf-8",
    )
    result = CliRunner().invoke(main, ["test", str(path)])
    assert result.exit_code == 2
    nothere = os.path.relpath(tmp_path / "nothere.yaml")
    assert result.output.splitlines() == [
        f"{path}:1:11: behavior: no such behavior file: {nothere}",
        f"{path}:2:8: seeds: bad seed range '5-1': need 0 <= first <= last",
        f"{path}:3:11: duration: must be between 0.001 and 86400, got -3",
        f"{path}:6:5: expect[0].within: 'within' belongs with eventually or after, not always",
        f"{path}:7:17: expect[1].no_faults[0]: unknown fault 'stuk' (did you mean 'stuck'?);"
        " known: stuck, chattering, restart-loop, never-entered",
        f"{path}:8:10: expect[1].for: expected all, mean or {{fraction: F}}, got 'meen'"
        " (did you mean 'mean'?)",
    ]


def test_an_invalid_behavior_and_the_specs_own_mistakes_are_reported_together(tmp_path):
    (tmp_path / "b.yaml").write_text(
        "kind: fsm\nname: b\ninitial: A\nstates: {A: {drive: {linear: nope}}}\n"
        "expect:\n  - always: v > 0\n    within: 2\n",
        encoding="utf-8",
    )
    (tmp_path / "b.spec.yaml").write_text(
        "behavior: b.yaml\nseeds: [a]\nexpect: 3\n", encoding="utf-8"
    )
    behavior, spec_file = str(tmp_path / "b.yaml"), str(tmp_path / "b.spec.yaml")
    wrong = "4:30: states.A.drive.linear: unknown name 'nope'"
    assert errors_of(behavior) == [  # its own expect: block
        f"{behavior}:{wrong}",
        f"{behavior}:7:5: expect[0].within: 'within' belongs with eventually or after, not always",
    ]
    relative = os.path.relpath(behavior)  # (as the spec names it: its lines sort first)
    assert errors_of(spec_file) == [
        f"{relative}:{wrong}",
        f"{spec_file}:1:11: behavior: the behavior file {relative} is invalid (see its errors)",
        f"{spec_file}:2:8: seeds: expected a list of whole numbers >= 0",
        f"{spec_file}:3:9: expect: expected a non-empty list of expectations",
    ]


@pytest.mark.parametrize(
    ("spec_file", "behavior", "behavior_first"),
    [("z.spec.yaml", "a.yaml", True), ("a.spec.yaml", "z.yaml", False)],
)
def test_an_invalid_behaviors_line_in_a_spec_points_no_direction(
    tmp_path, monkeypatch, spec_file, behavior, behavior_first
):
    """It said "(see above)", though the behavior's errors come below it when the spec's
    name sorts first: diagnostics are sorted by file, then line (in_reading_order)."""
    monkeypatch.chdir(tmp_path)
    Path(behavior).write_text(
        "kind: fsm\nname: b\ninitial: A\nstates: {A: {drive: {linear: nope}}}\n"
    )
    Path(spec_file).write_text(f"behavior: {behavior}\nexpect: [{{always: true}}]\n")
    own = f"{behavior}:4:30: states.A.drive.linear: unknown name 'nope'"
    blame = f"{spec_file}:1:11: behavior: the behavior file {behavior} is invalid (see its errors)"
    assert errors_of(spec_file) == ([own, blame] if behavior_first else [blame, own])


@pytest.mark.parametrize("seeds", ["18446744073709551616", "[0, 18446744073709551616]", "-1"])
def test_seeds_have_the_range_of_sim_seed_in_every_form(spec, seeds):
    """A seed as a number or a list was only checked >= 0: one past 2**63 - 1 validated,
    ran, and crashed the counterexample's replay (which the CLI would refuse too)."""
    path = spec(f"seeds: {seeds}\nexpect: [{{always: true}}]\n")
    (error,) = errors_of(path)
    assert error.startswith(f"{path}:2:8: seeds: must be from 0 to 9223372036854775807, got ")


def test_a_specs_duration_is_at_most_max_steps_at_the_behaviors_dt(spec, tmp_path):
    small = tmp_path / "small.yaml"
    small.write_text("kind: fsm\nname: s\nsim: {dt: 0.0001}\nrobot: {max_linear_speed: 0.3}\n"
                     "initial: A\nstates: {A: {drive: {linear: 0.1}}}\n")  # fmt: skip
    path = spec("duration: 86400\nexpect: [{always: true}]\n", behavior=str(small))
    assert errors_of(path) == [
        f"{path}:2:11: duration: 86400 s at dt = 0.0001 s is 8.64e+08 steps, more than 100,000,000"
    ]


def test_set_overrides_are_checked_against_the_behavior(spec):
    path = spec("set: {MOVE_FORWRD_TIME: 2}\nexpect: [{always: true}]\n")
    assert errors_of(path) == [
        f"{path}:2:7: set.MOVE_FORWRD_TIME: unknown constant (did you mean 'MOVE_FORWARD_TIME'? "
        "constants: MOVE_FORWARD_TIME, MOVE_IN_SPIRAL_TIME, GO_BACK_TIME, FORWARD_SPEED, "
        "BACKWARD_SPEED, INITIAL_RADIUS_SPIRAL, SPIRAL_FACTOR, ANGULAR_SPEED)"
    ]


def test_top_level_world_and_set_errors_are_located_once_and_hide_nothing(spec):
    path = spec(
        """\
        seeds: 0-1
        duration: 10
        world: nowhere
        set: {NOPE: 2}
        expect:
          - always: v > -1
          - always: v > -1
            world: nowhere2
          - always: v > -1
            set: {FORWARD_SPEED: -1e400}
          - always: bogus > 1
        """
    )
    shipped = "; shipped worlds: apartment, furnished-lab, lab"
    assert errors_of(path) == [
        f"{path}:4:8: world: unknown world 'nowhere'{shipped}",
        f"{path}:5:7: set.NOPE: unknown constant (constants: MOVE_FORWARD_TIME, "
        "MOVE_IN_SPIRAL_TIME, GO_BACK_TIME, FORWARD_SPEED, BACKWARD_SPEED, "
        "INITIAL_RADIUS_SPIRAL, SPIRAL_FACTOR, ANGULAR_SPEED)",
        f"{path}:9:12: expect[1].world: unknown world 'nowhere2'{shipped}",
        f"{path}:11:26: expect[2].set.FORWARD_SPEED: must be a finite number, got -inf",
        f"{path}:12:13: expect[3].always: unknown name 'bogus' (did you mean 'bumps'?)",
    ]


def test_overrides_wrong_only_together_are_each_said_at_their_key_without_cli_words(spec):
    """Each fine alone, a cycle together: it was one error at set:, worded for the CLI
    ("--set GO_BACK_TIME=FORWARD_SPEED: constants form a cycle ...; --set ...")."""
    path = spec("set: {FORWARD_SPEED: GO_BACK_TIME, GO_BACK_TIME: FORWARD_SPEED}\n"
                "expect: [{always: true}]\n")  # fmt: skip
    assert errors_of(path) == [
        f"{path}:2:22: set.FORWARD_SPEED: depends on constant 'GO_BACK_TIME', which is invalid",
        f"{path}:2:50: set.GO_BACK_TIME: constants form a cycle: GO_BACK_TIME -> FORWARD_SPEED"
        " -> GO_BACK_TIME",
    ]


def test_every_bad_world_in_a_list_and_every_bad_override_is_reported(spec):
    path = spec(
        """\
        world: [lab, nowhere]
        set: {FORWARD_SPEED: nan, GO_BACK_TIME: "1e400", ANGULAR_SPEED: [1]}
        expect: [{always: v > -1}]
        """
    )
    got = errors_of(path)
    assert got[0].startswith(f"{path}:2:14: world[1]: unknown world 'nowhere'; shipped")
    assert got[1:] == [
        f"{path}:3:22: set.FORWARD_SPEED: nan is not a number: a value must be finite",
        f"{path}:3:41: set.GO_BACK_TIME: must be a finite number, got inf",
        f"{path}:3:65: set.ANGULAR_SPEED: expected a number or an expression over constants",
    ]


def test_a_missing_path_is_a_usage_error_not_a_location():
    got = CliRunner().invoke(main, ["test", "nothere"])
    assert got.exit_code == 2
    assert "Error: Invalid value for '[PATHS]...': Path 'nothere' does not exist." in got.output
    assert "nothere:0:0" not in got.output


def test_a_behavior_variable_named_like_a_spec_builtin_is_an_error_where_read(tmp_path):
    (tmp_path / "b.yaml").write_text(
        "kind: fsm\nname: b\nvariables: {bumps: 0, distance: 0, coverage: 0}\ninitial: A\n"
        "states:\n  A:\n    on_enter: {bumps: 100, distance: 5, coverage: 7}\n"
        "    drive: {linear: 0.1}\n    transitions: [{when: t > 100, to: A}]\n",
        encoding="utf-8",
    )
    path = tmp_path / "b.spec.yaml"
    path.write_text(
        "behavior: b.yaml\nduration: 5\nexpect:\n  - {at: 4, expect: bumps == 100}\n"
        "  - {at: 4, expect: coverage == 7}\n  - always: distance >= 0\n  - always: x > 0\n",
        encoding="utf-8",
    )
    clash = "is a spec's own name ({}) and a variable of {} too: a spec cannot tell which it "
    clash += "reads; rename the variable"
    file = os.path.relpath(tmp_path / "b.yaml")
    assert errors_of(str(path)) == [
        f"{path}:4:21: expect[0].expect: 'bumps' " + clash.format("the bump count", file),
        f"{path}:5:21: expect[1].expect: 'coverage' " + clash.format("the floor coverage", file),
        f"{path}:6:13: expect[2].always: 'distance' " + clash.format("the metres travelled", file),
    ]


def test_a_short_state_name_several_paths_end_with_is_ambiguous_in_a_machine(spec):
    """It said "unknown state 'GoBack' (did you mean 'Dock'?)", and nothing for 'Rotat':
    the ambiguous short names were dropped, never offered."""
    path = spec(
        """\
        expect:
          - never: in_state('GoBack')
          - always: not entered('Rotat')
          - never: left('Work/Clean/cleaning/escape/GoBak')
        """,
        behavior=CLEAN_AND_DOCK,
    )
    clean, home = "Work/Clean/cleaning/escape/", "GoHome/Escape/escape_home/"
    # Each at the state's name, the argument of in_state(), entered() or left().
    at = [column(path, 3, "'GoBack'"), column(path, 4, "'Rotat'"), column(path, 5, "'Work")]
    assert errors_of(path) == [
        f"{path}:3:{at[0]}: expect[0].never: 'GoBack' is ambiguous here: {clean}GoBack, "
        f"{home}GoBack; give the path",
        f"{path}:4:{at[1]}: expect[1].always: unknown state 'Rotat' (did you mean "
        f"'{clean}Rotate' or '{home}Rotate'?)",
        f"{path}:5:{at[2]}: expect[2].never: unknown state '{clean}GoBak' (did you mean "
        f"'{clean}GoBack'?)",
    ]


def test_a_variable_private_to_several_instances_is_ambiguous_in_a_spec(tmp_path):
    (tmp_path / "escape.yaml").write_text(
        "kind: bt\nname: escape\nvariables: {escapes: 0, once: 0}\nleaves:\n  GoBack:\n"
        "    on_enter: {escapes: escapes + 1, drive: {linear: -0.1}}\n    success: t > 0.5\n"
        "tree: {type: sequence, name: escape, children: [GoBack]}\n",
        encoding="utf-8",
    )
    (tmp_path / "two.yaml").write_text(
        "kind: bt\nname: two\nvariables: {once: 0}\ntree:\n  type: sequence\n  name: root\n"
        "  children:\n    - {include: escape.yaml, name: first}\n"
        "    - {include: escape.yaml, name: second}\n",
        encoding="utf-8",
    )
    path = tmp_path / "two.spec.yaml"
    path.write_text(
        "behavior: two.yaml\nduration: 2\nexpect:\n  - {at: 1, expect: escapes == 1}\n"
        "  - always: once == 0\n",  # its own variable: the instances' are private
        encoding="utf-8",
    )
    assert errors_of(str(path)) == [
        f"{path}:4:21: expect[0].expect: 'escapes' is private to each of 2 instances "
        "(root/first, root/second), so the name alone is ambiguous; to read one, remap: it "
        f"to a variable of {os.path.relpath(tmp_path / 'two.yaml')}"
    ]


def test_a_spec_given_as_a_behavior_is_told_how_to_run(spec, tmp_path, monkeypatch):
    spec("expect:\n  - always: v > 0\n", name="my.spec.yaml")
    (tmp_path / "my.yaml").write_text(f"behavior: {FSM}\nexpect: []\n", encoding="utf-8")
    monkeypatch.chdir(tmp_path)
    runner = CliRunner()
    named = runner.invoke(main, ["run", "my.spec.yaml"])
    assert named.exit_code == 1
    # Named like a spec: it is one, so the hint is the command that runs it.
    assert named.output.splitlines() == [
        "my.spec.yaml:1:1: kind: missing required key 'kind' (fsm or bt); this is a spec: "
        "run it with roombactl test my.spec.yaml"
    ]
    # Shaped like one but not named so: what makes a spec.
    other = runner.invoke(main, ["run", "my.yaml"])
    assert other.output.splitlines() == [
        "my.yaml:1:1: kind: missing required key 'kind' (fsm or bt); this looks like a spec "
        "(behavior: and expect:): specs are files named *.spec.yaml, read by name, since their "
        "behavior: path is relative to them"
    ]


def test_name_functions_exist_only_in_specs():
    # A behavior file cannot call in_state: it is not a library function.
    with pytest.raises(BehaviorFileError, match="unknown function 'in_state'"):
        validate_text(
            "kind: fsm\nname: a\ninitial: A\nstates:\n  A:\n    transitions: [{when: \"in_state('A')\", to: A}]\n"
        )
    with pytest.raises(ExpressionError, match="only numbers and true/false"):
        compile_expr("'A' == 'A'", Scope())


def test_name_functions_compile_inline(spec):
    s = load_spec(spec("expect:\n  - always: in_state('Rotate') or not entered('GoBack')\n"))
    source = s.expectations[0].condition.source
    assert "fn_" not in source  # no call per step: a comparison of the active code
    assert "s == 3" in source and "pa == 2" in source


def _held(folder: Path, behavior: str, body: str) -> list[bool]:
    """Whether each expectation of a spec (``body`` after ``behavior:``) held."""
    path = folder / f"{Path(behavior).stem}.spec.yaml"
    path.write_text(f"behavior: {behavior}\n{textwrap.dedent(body)}", encoding="utf-8")
    session = run_session([str(path)], jobs=1)
    assert not session.errors, [d.render() for d in session.errors]
    return [v.passed for v in session.verdicts]


def test_in_state_names_an_instance_whose_root_is_a_leaf_as_the_trace_does(tmp_path):
    """wander.yaml (docs/format.md) runs the action Forward as two subtree instances, which
    its trace names root/patrol/Cruise (0 to 5.017 s) and root/patrol/cruise_again (10.55 to
    15.567 s); an include whose tree is one leaf is named after the include (esc2)."""
    files = dict(examples("format.md")[0])
    for name in ("wander.yaml", "escape.yaml"):
        (tmp_path / name).write_text(files[name], encoding="utf-8")
    (tmp_path / "esc2.yaml").write_text(
        "kind: bt\nname: esc2\nleaves:\n  GoBack: {drive: {linear: -0.1}, success: t > 0.5}\n"
        "tree: GoBack\n",
        encoding="utf-8",
    )
    (tmp_path / "inc.yaml").write_text(
        "kind: bt\nname: inc\ntree:\n  type: sequence\n  name: seq\n"
        "  children: [{include: esc2.yaml}, {include: esc2.yaml}]\n",
        encoding="utf-8",
    )
    wander = """\
        duration: 16
        expect:
          - {at: 3, expect: in_state('Cruise') and not in_state('cruise_again')}
          - {at: 3, expect: in_state('root/patrol/Cruise') and in_state('Forward')}
          - {at: 12, expect: in_state('cruise_again') and not in_state('Cruise')}
          - {at: 12, expect: in_state('root/patrol/cruise_again') and in_state('Forward')}
          - {at: 7, expect: not in_state('Forward')}
        """
    assert _held(tmp_path, "wander.yaml", wander) == [True] * 5
    inc = """\
        duration: 1.5
        expect:
          - {at: 0.2, expect: in_state('esc2') and not in_state('esc2#2')}
          - {at: 0.8, expect: in_state('seq/esc2#2') and not in_state('seq/esc2')}
          - {at: 0.8, expect: in_state('GoBack')}
        """
    assert _held(tmp_path, "inc.yaml", inc) == [True] * 3
    # A state's tree: the trace shows A/esc2 for 1 s, then B; the leaf is GoBack.
    (tmp_path / "m.yaml").write_text(
        "kind: fsm\nname: m\ninitial: A\nstates:\n  A:\n    tree: {include: esc2.yaml}\n"
        "    transitions: [{when: t > 1, to: B}]\n  B: {drive: {linear: 0}}\n",
        encoding="utf-8",
    )
    machine = """\
        duration: 2
        expect:
          - {at: 0.2, expect: in_state('A/esc2') and in_state('esc2') and in_state('GoBack')}
          - {at: 1.5, expect: in_state('B') and not in_state('GoBack') and not in_state('A')}
        """
    assert _held(tmp_path, "m.yaml", machine) == [True] * 2


def test_unknown_node_names_get_a_did_you_mean_among_the_names_shown(spec):
    files = dict(examples("format.md")[0])
    folder = Path(spec("", name="unused.spec.yaml")).parent
    for name in ("wander.yaml", "escape.yaml"):
        (folder / name).write_text(files[name], encoding="utf-8")
    path = spec(
        "expect:\n  - eventually: in_state('Crusie')\n  - eventually: entered('cruise_agian')\n",
        behavior="wander.yaml",
    )
    crusie, agian = column(path, 3, "'Crusie'"), column(path, 4, "'cruise_agian'")
    assert errors_of(path) == [
        f"{path}:3:{crusie}: expect[0].eventually: unknown node 'Crusie' (did you mean 'Cruise'?)",
        f"{path}:4:{agian}: expect[1].eventually: unknown node 'cruise_agian' "
        "(did you mean 'cruise_again'?)",
    ]


def test_in_state_of_a_machine_leaf_holds_while_its_states_run(tmp_path):
    """docking.yaml (docs/format.md): the machine leaf seek runs its state Search from 0 to
    4.017 s, then the action Settle runs; seek's name covers its states, as a path does."""
    (tmp_path / "docking.yaml").write_text(
        dict(examples("format.md")[0])["docking.yaml"], encoding="utf-8"
    )
    expect = """\
        duration: 6
        expect:
          - always: in_state('seek') or in_state('Settle')
          - {at: 2, expect: in_state('seek') and in_state('root/seek') and in_state('Search')}
          - {at: 2, expect: in_state('root/seek/Search') and not in_state('Settle')}
          - {at: 4.5, expect: in_state('Settle') and not in_state('seek')}
        """
    assert _held(tmp_path, "docking.yaml", expect) == [True] * 4


# -- discovery ----------------------------------------------------------------------------------
def test_discovery_finds_spec_files_and_expect_blocks(tmp_path):
    (tmp_path / "a.spec.yaml").write_text("x", encoding="utf-8")
    (tmp_path / "b.yaml").write_text("kind: fsm\nexpect: []\n", encoding="utf-8")
    (tmp_path / "c.yaml").write_text("kind: fsm\n", encoding="utf-8")
    (tmp_path / ".hidden").mkdir()
    (tmp_path / ".hidden" / "d.spec.yaml").write_text("x", encoding="utf-8")
    found, missing = discover([str(tmp_path), str(tmp_path / "nope")])
    assert [Path(f).name for f in found] == ["a.spec.yaml", "b.yaml"]
    assert missing == [str(tmp_path / "nope")]


def test_inline_expect_block_in_a_behavior_file(tmp_path):
    text = (ROOT / "behaviors" / "fsm.yaml").read_text(encoding="utf-8")
    path = tmp_path / "fsm.yaml"
    path.write_text(
        text + "\nexpect:\n  - name: spirals within 4 s\n    eventually: in_state('MoveInSpiral')\n"
        "    within: 4\n    duration: 10\n    seeds: [0, 1]\n",
        encoding="utf-8",
    )
    session = run_session([str(tmp_path)], jobs=1)
    assert not session.errors
    (v,) = session.verdicts
    assert v.passed and [o.seed for o in v.outcomes] == [0, 1]
    assert v.outcomes[0].step == 181  # t > 3 s holds on the 181st tick


# -- runs ---------------------------------------------------------------------------------------
def test_one_run_serves_every_expectation_sharing_its_settings(spec):
    s = load_spec(
        spec(
            """\
            seeds: 0-2
            duration: 20
            expect:
              - always: true
              - never: false
              - always: true
                duration: 10
              - always: true
                seeds: 5
            """
        )
    )
    tasks = plan([s])
    assert len(tasks) == 3 + 3 + 1
    shared = [t for t in tasks if t.settings.duration == 20 and t.seed in (0, 1, 2)]
    assert all(t.indices == (0, 1) for t in shared)


@pytest.mark.parametrize("at", [5, 5.05, 10], ids=["block-end", "mid-block", "run-end"])
def test_at_reads_the_instant_T(spec, at):
    s = load_spec(
        spec(
            f"duration: 10\nexpect:\n  - at: {at}\n    expect: x > 0\n  - at: {at}\n    expect: time >= 0\n"
        )
    )
    (record,) = run_tasks(plan([s]), jobs=1)
    rows = trace_records(FSM, duration=10.1, seed=0)
    k = round(at * 60)  # the pose at t = T is the start of row K
    assert record.outcomes[0].value == rows[k][2]
    assert record.outcomes[1].value == rows[k][1]


def test_early_stop_of_a_failed_always_and_full(spec):
    path = spec("duration: 60\nexpect:\n  - always: time < 2\n")
    (stopped,) = run_tasks(plan([load_spec(path)]), jobs=1)
    assert stopped.stopped_early and stopped.steps < 3600
    assert stopped.outcomes[0].step == 120  # t = 2.0 s: the first row where time < 2 fails
    (full,) = run_tasks(plan([load_spec(path)], full=True), jobs=1)
    assert not full.stopped_early and full.steps == 3600
    assert full.outcomes[0].step == 120
    # An expectation still undecided keeps the run going.
    path = spec(
        "duration: 60\nexpect:\n  - always: time < 2\n  - eventually: time > 59\n", "y.spec.yaml"
    )
    (both,) = run_tasks(plan([load_spec(path)]), jobs=1)
    assert both.outcomes[1].held and both.outcomes[1].step == 3541
    assert both.steps == 3555  # the end of the block (15 steps) in which both were decided


def _record(outcomes: dict[int, SeedOutcome], seed: int, spec_file: str) -> RunRecord:
    return RunRecord(
        RunTask(spec_file, None, seed, tuple(outcomes)), 1, False, outcomes, [], [], []
    )


def test_quantifiers_over_seeds(spec):
    s = load_spec(
        spec(
            """\
            seeds: 0-3
            expect:
              - always: true
              - always: true
                for: {fraction: 0.75}
              - always: true
                for: {fraction: 0.8}
              - at: 1
                expect: x >= 0.5
                for: mean
              - at: 1
                expect: x >= 0.6
                for: mean
            """
        )
    )
    held = [True, True, False, True]  # 3 of 4 seeds
    xs = [0.2, 0.4, 0.6, 0.8]  # mean 0.5
    records = [
        _record(
            {
                0: SeedOutcome(seed, held[seed]),
                1: SeedOutcome(seed, held[seed]),
                2: SeedOutcome(seed, held[seed]),
                3: SeedOutcome(seed, xs[seed] >= 0.5, value=xs[seed]),
                4: SeedOutcome(seed, xs[seed] >= 0.6, value=xs[seed]),
            },
            seed,
            s.file,
        )
        for seed in range(4)
    ]
    got = [v.passed for v in verdicts([s], records)]
    assert got == [False, True, False, True, False]


def test_results_do_not_depend_on_the_job_count(spec):
    path = spec(
        "seeds: 0-3\nduration: 30\nexpect:\n  - at: 30\n    expect: coverage >= 0.1\n  - always: bumps < 2\n"
    )
    one = CliRunner().invoke(main, ["test", path, "--json", "-j", "1"])
    two = CliRunner().invoke(main, ["test", path, "--json", "-j", "2"])
    assert one.output == two.output


# A behavior (an include and a world file of its own) and a spec on it that holds; each
# rewrite makes the spec fail, whichever of the four files it is in.
REWRITTEN = {
    "main.yaml": ("kind: bt\nname: main\nworld: room.yaml\ntree: {include: part.yaml}\n",
                  "kind: bt\nname: main\nworld: room.yaml\n"
                  "tree: {include: part.yaml, with: {SPEED: 0.5}}\n"),
    "part.yaml": ("kind: bt\nname: part\nconstants: {SPEED: 0.3}\n"
                  "tree: {type: action, name: Go, drive: {linear: SPEED}}\n",
                  "kind: bt\nname: part\nconstants: {SPEED: 0.5}\n"
                  "tree: {type: action, name: Go, drive: {linear: SPEED}}\n"),
    "room.yaml": ("kind: world\nname: room\nroom: {width: 6, height: 4}\n"
                  "starts: {default: {x: 1, y: 2, theta: 0}}\n",
                  "kind: world\nname: room\nroom: {width: 6, height: 4}\n"
                  "starts: {default: {x: 3, y: 2, theta: 0}}\n"),
    "main.spec.yaml": ("behavior: main.yaml\nseeds: [0]\nduration: 1\n"
                       "expect:\n  - always: v < 0.4 and x < 2\n",
                       "behavior: main.yaml\nseeds: [0]\nduration: 1\n"
                       "expect:\n  - always: v < 0.2 and x < 2\n"),
}  # fmt: skip


def _rewrite(path: Path, text: str) -> None:
    """New text, and a later modification time (a rewrite within the file system's clock
    tick would keep the old one; the size may be the same)."""
    before = path.stat().st_mtime_ns
    path.write_text(text, encoding="utf-8")
    later = before + 10**9
    os.utime(path, ns=(later, later))


@pytest.mark.parametrize("changed", sorted(REWRITTEN))
def test_a_file_rewritten_between_two_api_tests_is_read_anew(tmp_path, changed):
    """The spec and the prepared behavior were cached by path for the process: the second
    roombactl.test ran the first's behavior, world or expectations."""
    import roombactl

    for name, (text, _) in REWRITTEN.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    spec_file = str(tmp_path / "main.spec.yaml")
    assert roombactl.test(spec_file, jobs=1).passed
    _rewrite(tmp_path / changed, REWRITTEN[changed][1])
    assert not roombactl.test(spec_file, jobs=1).passed


def test_a_session_loads_each_spec_once(tmp_path, monkeypatch):
    """roombactl test checks every spec before it runs any, then runs them: in one process
    the runs use the specs checked (each was loaded a second time), and a rewritten spec
    is still read anew."""
    import roombactl
    from roombactl.sim.specs import validate

    for name, (text, _) in REWRITTEN.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    spec_file = str(tmp_path / "main.spec.yaml")
    loads = []
    real = validate.load_spec
    monkeypatch.setattr(validate, "load_spec", lambda p, **k: loads.append(p) or real(p, **k))
    assert roombactl.test(spec_file, jobs=1).passed
    assert loads == [spec_file]
    assert roombactl.test(spec_file, jobs=1).passed and loads == [spec_file]
    _rewrite(tmp_path / "main.spec.yaml", REWRITTEN["main.spec.yaml"][1])
    assert not roombactl.test(spec_file, jobs=1).passed and loads == [spec_file] * 2


def test_an_unchanged_behavior_is_prepared_once(tmp_path, monkeypatch):
    from roombactl.sim import api
    from roombactl.sim.specs import runner
    from roombactl.sim.specs.model import RunSettings

    for name, (text, _) in REWRITTEN.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    made = []
    real = api.prepare
    monkeypatch.setattr(api, "prepare", lambda *a, **k: made.append(a) or real(*a, **k))
    behavior, settings = str(tmp_path / "main.yaml"), RunSettings(None, 1.0)
    first = runner._prepare(behavior, settings)
    assert runner._prepare(behavior, settings) is first and len(made) == 1
    _rewrite(tmp_path / "part.yaml", REWRITTEN["part.yaml"][1])
    second = runner._prepare(behavior, settings)
    assert second is not first and len(made) == 2
    assert runner._prepare(behavior, settings) is second and len(made) == 2


def test_a_rewrite_that_keeps_size_and_time_or_repoints_a_link_is_read_anew(tmp_path):
    """review63 #2: the stamp lacked the change time (same size, modification time put
    back: stale), and an include through a link was stamped at its target only (the link
    pointed elsewhere: stale)."""
    import roombactl

    for name, (text, _) in REWRITTEN.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    spec_file = str(tmp_path / "main.spec.yaml")
    assert roombactl.test(spec_file, jobs=1).passed
    part = tmp_path / "part.yaml"
    was = part.stat()
    new = REWRITTEN["part.yaml"][1]
    assert len(new) == was.st_size  # 0.3 -> 0.5: the same size
    part.write_text(new, encoding="utf-8")
    os.utime(part, ns=(was.st_atime_ns, was.st_mtime_ns))
    assert part.stat().st_mtime_ns == was.st_mtime_ns
    assert not roombactl.test(spec_file, jobs=1).passed

    (tmp_path / "slow.yaml").write_text(REWRITTEN["part.yaml"][0], encoding="utf-8")
    (tmp_path / "fast.yaml").write_text(new, encoding="utf-8")
    link = tmp_path / "link.yaml"
    link.symlink_to("slow.yaml")
    main_text = REWRITTEN["main.yaml"][0].replace("part.yaml", "link.yaml")
    (tmp_path / "main.yaml").write_text(main_text, encoding="utf-8")
    assert roombactl.test(spec_file, jobs=1).passed
    link.unlink()
    link.symlink_to("fast.yaml")
    assert not roombactl.test(spec_file, jobs=1).passed


# -- the broken tree: counterexamples that replay exactly ---------------------------------------
@pytest.fixture(scope="module")
def broken():
    return run_session([BROKEN], jobs=1)


def test_the_all_sequence_tree_fails_both_expectations(broken):
    names = {v.exp.name: v.passed for v in broken.verdicts}
    assert names == {"GoBack follows every bump": False, "never stuck against a wall": False}


def test_counterexample_replay_command_reproduces_it(broken):
    for v in broken.verdicts:
        (cx,) = broken.counterexamples[id(v)]
        args = cx.trace_command.split()[1:]
        assert args[:2] == ["trace", "tests/fixtures/bt_all_sequences.yaml"] or args[1].endswith(
            "bt_all_sequences.yaml"
        )
        out = CliRunner().invoke(main, [*args, "--format", "csv"])
        assert out.exit_code == 0, out.output
        lines = [line for line in out.output.splitlines() if line[:1].isdigit()]
        by_step = {int(line.split(",")[0]): line.split(",") for line in lines}
        assert cx.step in by_step
        for row in cx.rows:
            replayed = by_step[row[0]]
            assert float(replayed[2]) == row[2] and float(replayed[3]) == row[3]
            assert replayed[7] == ("true" if row[7] else "false") and replayed[8] == row[8]
        assert by_step[cx.step][8] == cx.active
    response = next(v for v in broken.verdicts if v.exp.form == "after")
    (cx,) = broken.counterexamples[id(response)]
    at = {r[0]: r for r in cx.rows}
    assert at[cx.step][7] is True  # bumper seen ...
    assert "GoBack" not in at[cx.step + 1][8]  # ... and no GoBack on the next tick


def test_stuck_counterexample_replay_shows_the_fault(broken):
    v = next(v for v in broken.verdicts if v.exp.form == "no_faults")
    (cx,) = broken.counterexamples[id(v)]
    out = CliRunner().invoke(main, cx.trace_command.split()[1:])
    assert out.exit_code == 0
    assert "⚠ stuck in root/node1/MoveForward: bumper pressed" in out.output


def test_a_fault_of_the_whole_run_is_reported_over_the_whole_run(spec):
    """never-entered has no instant: it was "first failure: seed 0 at t = 0.000 s", rows
    around 6 s (the replay's end, 6 s after t = 0) and a replay of 6.07 s, without it."""
    path = spec("seeds: 0\nduration: 20\nexpect:\n  - no_faults: [never-entered]\n")
    result = CliRunner().invoke(main, ["test", path])
    assert result.exit_code == 1
    fsm = os.path.relpath(FSM)
    assert result.output.splitlines() == [
        f"{path} · roomba-lab-fsm ({fsm})",
        "  ✘ no never-entered: held on 0/1 seeds (first failure: seed 0 over the whole run (20 s))",
        "",
        f"✘ no never-entered · {path} · seed 0",
        "  never entered: state GoBack (in 20 s); never entered: state Rotate (in 20 s)",
        f"  replay: roombactl trace {fsm} --seed 0 --duration 20",
        f"  see it: roombactl plot {fsm} --seed 0 --duration 20 -o counterexample.png",
        "",
        "0 passed, 1 failed",
    ]
    data = json.loads(CliRunner().invoke(main, ["test", path, "--json"]).output)
    (item,) = data["expectations"]
    (cx,) = item["counterexamples"]
    assert (cx["whole_run"], cx["step"], cx["time"], cx["rows"]) == (True, None, None, [])
    (seed,) = item["seeds"]
    assert (seed["held"], seed["whole_run"], seed["step"], seed["steps"]) == (
        False,
        True,
        None,
        1200,
    )
    assert list(seed) == [
        "seed",
        "held",
        "whole_run",
        "ended_before_at",
        "step",
        "value",
        "steps",
        "stopped_early",
        "error",
    ]
    keys = ["seed", "whole_run", "ended_before_at", "step", "time", "active", "message"]
    keys += ["rows", "replay", "plot"]
    assert list(cx) == keys
    out = CliRunner().invoke(main, cx["replay"].split()[1:])
    assert out.exit_code == 0
    assert "never entered: state GoBack (in 20 s)" in out.output  # the replay shows it


def test_a_figures_remarks_are_one_parenthetical(spec):
    path = spec(
        """\
        seeds: 0-3
        duration: 120
        expect:
          - name: two bumps
            eventually: bumps >= 2
            within: 60
          - name: mostly two bumps
            eventually: bumps >= 2
            within: 60
            for: {fraction: 0.75}
        """
    )
    lines = CliRunner().invoke(main, ["test", path]).output.splitlines()
    assert lines[1:3] == [
        "  ✘ two bumps: held on 2/4 seeds (first failure: seed 0 at t = 60.000 s;"
        " latest first at t = 37.600 s)",
        "  ✘ mostly two bumps: held on 2/4 seeds (need 3, 75 %; first failure: seed 0 at"
        " t = 60.000 s; latest first at t = 37.600 s)",
    ]


NUMBERS = """\
kind: fsm
name: numbers
sim: {dt: 0.5, duration: 4}
variables: {seq: 0, sum: 0}
initial: A
states:
  A:
    on_enter: {seq: 13495, sum: 0.1 + 0.2}
expect:
  - {at: 2, expect: seq == 13496}
  - {at: 2, expect: seq == 13495}
  - {at: 2, expect: sum == 0.3}
  - {at: 2, expect: seq >= 13495.5, for: mean}
"""


def test_a_reports_numbers_tell_the_value_from_the_threshold(tmp_path):
    """Whole numbers in full, and a float with the digits that put it on its side of the
    threshold: 13495 was 1.35e+04 next to a need of 1.35e+04 (13496), in the figure and in
    the counterexample."""
    path = tmp_path / "numbers.yaml"
    path.write_text(NUMBERS)
    lines = CliRunner().invoke(main, ["test", str(path)]).output.splitlines()
    sum_ = "0.30000000000000004"
    assert lines[1:5] == [
        "  ✘ at 2 s: seq == 13496: min 13495, mean 13495, max 13495 (need = 13496); "
        "held on 0/1 seeds",
        "  ✔ at 2 s: seq == 13495: min 13495, mean 13495, max 13495 (need = 13495); "
        "held on 1/1 seeds",
        f"  ✘ at 2 s: sum == 0.3: min {sum_}, mean {sum_}, max {sum_} (need = 0.3); "
        "held on 0/1 seeds",
        "  ✘ at 2 s: seq >= 13495.5: mean 13495 (need ≥ 13495.5) over 1 seeds",
    ]
    said = [line for line in lines if line.startswith("  at t = ")]
    assert said == [
        "  at t = 2.000 s: `seq == 13496` is false (seq = 13495)",
        f"  at t = 2.000 s: `sum == 0.3` is false (sum = {sum_})",
        "  at t = 2.000 s: `seq >= 13495.5` is false (seq = 13495)",
    ]


@pytest.mark.parametrize(
    ("lhs", "value", "need", "shown"),
    [
        ("x", 0.62649, 0.5, "0.6265"),  # 4 significant digits where they suffice
        ("x", 13495.4, 13495.5, "13495.4"),  # as many digits as the threshold takes
        ("x", 13495.45, 13495.4, "13495.5"),
        ("x", 2 / 3, 0.123456789, "0.666666667"),
        ("x", 0.1, 0.1, "0.1"),
        ("x", 1e-9, 0.0, "1e-09"),
        ("x", 123456789012.0, 1.0, "123456789012"),
        ("x", -7.0, 0.0, "-7"),
        ("coverage", 0.626, 0.6, "62.6 %"),
        ("coverage", 0.62, 0.62, "62.0 %"),
        ("coverage", 0.59996, 0.6, "59.996 %"),  # (60.0 % would read as holding)
        ("x", -0.0, 0.0, "0"),  # (was -0)
        ("coverage", -0.0, 0.0, "0.0 %"),
        ("coverage", 1e-320, 0.0, "1e-318 %"),  # (was 0.00000000000000000 %)
        ("coverage", 2e-320, 1e-320, "2e-318 %"),
        ("x", 1e17, 1.0, "100000000000000000"),  # (was 1e+17)
        ("x", -(2.0**63), 0.0, "-9223372036854775808"),  # (was -9.223e+18)
        ("x", 2.0**64, 1.0, "1.845e+19"),  # past MAX_WHOLE: significant digits
    ],
)
def test_a_reports_number_has_the_digits_its_comparison_needs(lhs, value, need, shown):
    from types import SimpleNamespace

    from roombactl.sim.specs.report import number

    exp = SimpleNamespace(comparison=SimpleNamespace(lhs=SimpleNamespace(text=lhs)))
    assert number(exp, value, need) == shown


# -- the command ---------------------------------------------------------------------------------
def test_exit_codes(spec, tmp_path):
    ok = spec("duration: 5\nexpect:\n  - always: true\n", "ok.spec.yaml")
    bad = spec("duration: 5\nexpect:\n  - always: false\n", "bad.spec.yaml")
    invalid = spec("expect:\n  - always: nope\n", "invalid.spec.yaml")
    runner = CliRunner()
    assert runner.invoke(main, ["test", ok]).exit_code == 0
    result = runner.invoke(main, ["test", ok, bad])
    assert result.exit_code == 1
    assert "✔ always true" in result.output and "✘ always false" in result.output
    assert "1 passed, 1 failed" in result.output
    result = runner.invoke(main, ["test", invalid])
    assert result.exit_code == 2
    assert f"{invalid}:3:13: expect[0].always: unknown name 'nope'" in result.output
    empty = tmp_path / "empty"
    empty.mkdir()
    assert runner.invoke(main, ["test", str(empty)]).exit_code == 2
    assert runner.invoke(main, ["test", str(tmp_path / "missing")]).exit_code == 2
    missing = str(tmp_path / "no/dir/r.xml")
    result = runner.invoke(main, ["test", ok, "--junit", missing])
    assert result.exit_code == 2
    # Worded as every command's unwritable output is (run --trace-out, trace -o ...).
    assert "Usage: main test" in result.output  # (CliRunner names the program main)
    assert f"Error: Invalid value for --junit: {missing}: cannot write: no such folder" in (
        result.output
    )


def test_report_line_and_counterexample_text(spec):
    path = spec("duration: 60\nexpect:\n  - name: fast enough\n    always: time < 2\n")
    result = CliRunner().invoke(main, ["test", path])
    assert result.exit_code == 1
    assert (
        "✘ fast enough: held on 0/1 seeds (first failure: seed 0 at t = 2.000 s)" in result.output
    )
    assert "`time < 2` is false at t = 2.000 s (step 120) in MoveInSpiral" not in result.output
    assert "`time < 2` is false at t = 2.000 s (step 120) in MoveForward" in result.output
    fsm = os.path.relpath(FSM)
    assert f"replay: roombactl trace {fsm} --seed 0 --duration 2.066667" in result.output
    assert f"roombactl plot {fsm} --seed 0 --window 0:4 -o counterexample.png" in result.output


def test_junit_xml(spec, tmp_path):
    ok = spec("duration: 5\nexpect:\n  - always: true\n", "ok.spec.yaml")
    bad = spec("duration: 5\nexpect:\n  - name: never\n    always: false\n", "bad.spec.yaml")
    report = tmp_path / "report.xml"
    result = CliRunner().invoke(main, ["test", ok, bad, "--junit", str(report)])
    assert result.exit_code == 1
    root = ET.parse(report).getroot()
    assert (root.tag, root.get("tests"), root.get("failures")) == ("testsuites", "2", "1")
    suites = {s.get("name"): s for s in root.iter("testsuite")}
    assert suites[bad].get("failures") == "1" and suites[ok].get("failures") == "0"
    (case,) = suites[bad].iter("testcase")
    failure = case.find("failure")
    assert case.get("name") == "never" and failure is not None
    assert "replay: roombactl trace" in failure.text
    assert suites[ok].find("testcase").find("failure") is None


def test_json_results(spec):
    path = spec(
        "seeds: 0-1\nduration: 30\nexpect:\n  - at: 30\n    expect: coverage >= 0.05\n    for: mean\n"
    )
    result = CliRunner().invoke(main, ["test", path, "--json"])
    data = json.loads(result.output)
    (item,) = data["expectations"]
    assert (data["passed"], data["failed"], item["passed"], item["for"]) == (1, 0, True, "mean")
    reference = [  # (the percent's 4 decimals: the fraction's 6, with no float noise)
        round(
            run(FSM, duration=30, seed=s, coverage=True, checkpoints=[30]).extras["coverage"][
                "percent"
            ]
            / 100,
            6,
        )
        for s in (0, 1)
    ]
    assert [s["value"] for s in item["seeds"]] == reference
    assert [s["whole_run"] for s in item["seeds"]] == [False, False]  # (at an instant)
    assert item["mean"] == pytest.approx(sum(reference) / 2)


def test_behavior_coverage_counts_against_plain_runs(spec):
    path = spec("seeds: 0-1\nduration: 120\nexpect:\n  - always: true\n")
    result = CliRunner().invoke(main, ["test", path, "--json", "--coverage"])
    (cov,) = json.loads(result.output)["coverage"]
    counts = {(i["kind"], i["name"]): i["count"] for i in cov["items"]}
    entries = [0, 0, 0, 0]
    edges: dict[tuple[str, str], int] = {}
    for seed in (0, 1):
        plain = run(FSM, duration=120, seed=seed)
        entries = [a + b for a, b in zip(entries, plain.entries, strict=True)]
        rows = trace_records(FSM, duration=120, seed=seed)
        for a, b in itertools.pairwise(rows):
            if a[8] != b[8]:
                edges[(a[8], b[8])] = edges.get((a[8], b[8]), 0) + 1
    for name, n in zip(["MoveForward", "MoveInSpiral", "GoBack", "Rotate"], entries, strict=True):
        assert counts[("state", name)] == n
    assert (
        counts[("transition", "Rotate → MoveForward (t > turn_time)")]
        == edges[("Rotate", "MoveForward")]
    )
    assert (
        counts[("transition", "MoveForward → GoBack (bumper)")] == edges[("MoveForward", "GoBack")]
    )
    table = CliRunner().invoke(main, ["test", path, "--coverage"]).output
    assert "behavior coverage" in table and "transition" in table


def test_behavior_coverage_reports_what_never_ran(spec):
    path = spec("duration: 2\nexpect:\n  - always: true\n")
    result = CliRunner().invoke(main, ["test", path, "--coverage"])
    assert "GoBack → Rotate (t > GO_BACK_TIME)" in result.output
    assert "never" in result.output


def test_behavior_coverage_names_outcomes_by_their_instance_path(tmp_path):
    """wander.yaml (docs/format.md) runs one action as two instances, Cruise and
    cruise_again: their labels are the same (`Forward: SUCCESS (t > 5)`, the trace's event
    column), so coverage names each outcome by its node's path, as it names leaves."""
    files = dict(examples("format.md")[0])
    for name in ("wander.yaml", "escape.yaml"):
        (tmp_path / name).write_text(files[name], encoding="utf-8")
    behavior = str(tmp_path / "wander.yaml")
    path = tmp_path / "wander.spec.yaml"
    path.write_text("behavior: wander.yaml\nseeds: 0-2\nduration: 60\nexpect:\n  - always: true\n")
    result = CliRunner().invoke(main, ["test", str(path), "--json", "--coverage"])
    (cov,) = json.loads(result.output)["coverage"]
    outcomes = {i["name"]: i["count"] for i in cov["items"] if i["kind"] == "outcome"}
    cruises = ["root/patrol/Cruise", "root/patrol/cruise_again"]
    escapes = ["root/patrol/turn", "root/escape"]
    assert sorted(outcomes) == sorted(
        [f"{c}: {o}" for c in cruises for o in ("FAILURE (bumper)", "SUCCESS (t > 5)")]
        + [f"{e}/GoBack: SUCCESS (t > BACK_TIME)" for e in escapes]
        + [f"{e}/Rotate: SUCCESS (t > turn_time)" for e in escapes]
    )
    for cruise in cruises:  # every entry ends in one outcome, but one still running
        finished = 0
        for seed in (0, 1, 2):
            plain = run(behavior, duration=60, seed=seed)
            last = trace_records(behavior, duration=60, seed=seed)[-1].active
            finished += plain.entries[plain.names.index(cruise)] - (last == cruise)
        fired = outcomes[f"{cruise}: FAILURE (bumper)"] + outcomes[f"{cruise}: SUCCESS (t > 5)"]
        assert fired == finished


def test_behavior_coverage_of_a_machine_with_trees_shows_its_transitions(spec):
    """clean-and-dock's states run trees: its transitions are still transitions, named by
    their states' paths (two are `bumper → Escape`), its trees' outcomes by leaf paths."""
    path = spec("duration: 2\nexpect:\n  - always: true\n", behavior=CLEAN_AND_DOCK)
    result = CliRunner().invoke(main, ["test", path, "--json", "--coverage"])
    (cov,) = json.loads(result.output)["coverage"]
    kinds = {i["name"]: i["kind"] for i in cov["items"]}
    assert kinds["GoHome/Approach → GoHome/Escape (bumper)"] == "transition"
    assert kinds["GoHome/Sidestep → GoHome/Escape (bumper)"] == "transition"
    assert kinds["Work → GoHome (t > CLEAN_TIME)"] == "transition"
    assert kinds["Work/Clean/cleaning/escape/GoBack: SUCCESS (t > GO_BACK_TIME)"] == "outcome"
    assert kinds["GoHome/Escape/escape_home/GoBack: SUCCESS (t > GO_BACK_TIME)"] == "outcome"


def test_behavior_coverage_tells_two_machine_leaves_apart(tmp_path):
    """The lab's machine as two leaves: each transition is a transition, named after its
    states' paths as the top machine's are."""
    (tmp_path / "fsm.yaml").write_text(Path(FSM).read_text(encoding="utf-8"), encoding="utf-8")
    (tmp_path / "two.yaml").write_text(
        "kind: bt\nname: two\ntree:\n  type: parallel\n  name: both\n  children:\n"
        "    - {fsm: fsm.yaml, name: lab}\n    - {fsm: fsm.yaml, name: again}\n"
        "ignore: {never-finishes: the lab's machine runs until the run ends}\n",
        encoding="utf-8",
    )
    path = tmp_path / "two.spec.yaml"
    path.write_text("behavior: two.yaml\nduration: 5\nexpect:\n  - always: true\n")
    result = CliRunner().invoke(main, ["test", str(path), "--json", "--coverage"])
    (cov,) = json.loads(result.output)["coverage"]
    counts = {i["name"]: i["count"] for i in cov["items"] if i["kind"] == "transition"}
    for leaf in ("both/lab", "both/again"):  # it spirals at 3 s (docs/format.md's trace)
        spirals = f"{leaf}/MoveForward → {leaf}/MoveInSpiral (t > MOVE_FORWARD_TIME)"
        assert counts[spirals] == 1
        assert counts[f"{leaf}/Rotate → {leaf}/MoveForward (t > turn_time)"] == 0


# -- the pytest plugin ---------------------------------------------------------------------------
def test_pytest_plugin_collects_one_item_per_expectation(pytester):
    behavior = pytester.path / "fsm.yaml"
    behavior.write_text(Path(FSM).read_text(encoding="utf-8"), encoding="utf-8")
    pytester.makefile(
        ".spec.yaml",
        lab="behavior: fsm.yaml\nduration: 10\nexpect:\n  - name: spirals\n    eventually: in_state('MoveInSpiral')\n"
        "  - name: never backs up\n    never: v < 0\n",
    )
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "-v")
    result.assert_outcomes(passed=2)
    result.stdout.fnmatch_lines(
        ["*lab.spec.yaml::spirals PASSED*", "*lab.spec.yaml::never backs up PASSED*"]
    )


def test_pytest_plugin_reports_a_failure_with_its_replay(pytester):
    behavior = pytester.path / "fsm.yaml"
    behavior.write_text(Path(FSM).read_text(encoding="utf-8"), encoding="utf-8")
    pytester.makefile(
        ".spec.yaml",
        lab="behavior: fsm.yaml\nduration: 10\nexpect:\n  - name: early\n    always: time < 1\n",
    )
    pytester.makefile(".spec.yaml", invalid="behavior: fsm.yaml\nexpect:\n  - always: nope\n")
    result = pytester.runpytest(
        "-p", "roombactl.sim.specs.pytest_plugin", "--continue-on-collection-errors"
    )
    result.assert_outcomes(failed=1, errors=1)
    result.stdout.fnmatch_lines(
        [
            "*invalid.spec.yaml:3:13: expect?0?.always: unknown name 'nope'*",
            "*early: held on 0/1 seeds*",
            "*replay: roombactl trace fsm.yaml --seed 0 --duration 1.066667*",
        ]
    )


# docs/testing.md's square.yaml, with an expectation that fails.
SQUARE = (
    dict(examples("testing.md")[0])["square.yaml"] + "  - name: it never turns\n    never: w > 0\n"
)


def test_pytest_plugin_collects_a_behavior_files_expect_block_given_with_a_spec(pytester):
    """`pytest square.yaml other.spec.yaml` stopped the session: "ERROR: not found:
    square.yaml", the spec file not run either."""
    (pytester.path / "square.yaml").write_text(SQUARE, encoding="utf-8")
    (pytester.path / "fsm.yaml").write_text(Path(FSM).read_text(encoding="utf-8"))
    pytester.makefile(
        ".spec.yaml", other="behavior: fsm.yaml\nduration: 10\nexpect:\n  - always: v >= 0\n"
    )
    result = pytester.runpytest(
        "-p", "roombactl.sim.specs.pytest_plugin", "-v", "square.yaml", "other.spec.yaml"
    )
    result.assert_outcomes(passed=3, failed=1)
    result.stdout.fnmatch_lines(
        [
            "square.yaml::it turns left, never right PASSED*",
            "square.yaml::each side takes 2 s PASSED*",
            "square.yaml::it never turns FAILED*",
            "other.spec.yaml::always v >= 0 PASSED*",
            "it never turns: held on 0/1 seeds (first failure: seed 0 at t = 2.017 s)",
            # (by its path from here, as `roombactl test square.yaml` names it)
            "replay: roombactl trace square.yaml --seed 0 --duration 2.083333",
        ]
    )


def test_pytest_plugin_collects_behavior_files_with_expect_in_folders_only(pytester):
    """In a folder: a behavior file (kind: fsm or bt) with an expect: block, not another
    YAML file with an expect: key, nor a behavior without one; on the command line, any
    YAML file with an expect: block, as `roombactl test FILE` takes it."""
    sub = pytester.mkdir("sub")
    (sub / "square.yaml").write_text(SQUARE.replace("kind: fsm", 'kind: "fsm"  # a machine'))
    (sub / "plain.yaml").write_text(SQUARE.split("expect:")[0], encoding="utf-8")
    (sub / "other-tool.yaml").write_text("expect: [200]\nurl: /\n", encoding="utf-8")
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "--co", "-q")
    result.stdout.fnmatch_lines(
        [
            "sub/square.yaml::it turns left, never right",
            "sub/square.yaml::each side takes 2 s",
            "sub/square.yaml::it never turns",
            "3 *",
        ]
    )
    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "sub/other-tool.yaml")
    result.stdout.fnmatch_lines(["*sub/other-tool.yaml:1:1: behavior: missing required key*"])


def test_roombactl_test_and_pytest_collect_the_same_files_of_a_folder(pytester):
    """`roombactl test DIR` took another tool's YAML with an `expect:` key (exit 2, its
    keys unknown) where pytest left it alone, and a `*.spec.yml` only if it had an
    `expect:` line, pytest never: one rule now (sim.specs.collect)."""
    square = dict(examples("testing.md")[0])["square.yaml"]
    sub = pytester.mkdir("sub")
    (sub / "square.yaml").write_text(square, encoding="utf-8")
    (sub / "fsm.yaml").write_text(Path(FSM).read_text(encoding="utf-8"), encoding="utf-8")
    lab = "behavior: fsm.yaml\nduration: 2\nseeds: 0\nexpect:\n  - always: v >= 0\n"
    (sub / "lab.spec.yaml").write_text(lab, encoding="utf-8")
    (sub / "short.spec.yml").write_text(lab, encoding="utf-8")
    (sub / "other-tool.yaml").write_text("job: build\nexpect: {status: 0}\n", encoding="utf-8")
    (sub / "other-tool.yml").write_text("expect: [200]\nurl: /\n", encoding="utf-8")
    expected = ["sub/lab.spec.yaml", "sub/short.spec.yml", "sub/square.yaml"]

    result = CliRunner().invoke(main, ["test", str(sub), "--json", "-j", "1"])
    assert result.exit_code == 0, result.output
    specs = {e["spec"] for e in json.loads(result.output)["expectations"]}
    assert sorted(os.path.relpath(s, pytester.path) for s in specs) == expected

    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "--co", "-q", "sub")
    items = [line.split("::")[0] for line in result.outlines if "::" in line]
    assert sorted(set(items)) == expected


def test_roombactl_test_skips_the_folders_pytest_skips(pytester):
    """`roombactl test DIR` searched build/, venv/, dist/ ... (only .* and node_modules
    were skipped), which pytest's norecursedirs leaves alone: the same DIR ran more specs
    than `pytest DIR` collected."""
    square = dict(examples("testing.md")[0])["square.yaml"]
    skipped = ["build", ".hidden", "venv", "dist", "x.egg", "node_modules", "_darcs", "CVS",
               "{arch}", "__pycache__", "env", "sub/build"]  # fmt: skip
    for name in ["sub", "sub/deeper", "builds", *skipped]:
        folder = pytester.path / "top" / name
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "square.yaml").write_text(square, encoding="utf-8")
    # A virtual environment as venv makes it: pytest 8.0 (the floor) tells one by its
    # bin/activate, 8.1 on (and roombactl test) by its pyvenv.cfg.
    (pytester.path / "top" / "env" / "pyvenv.cfg").write_text("home = /usr\n", encoding="utf-8")
    (pytester.path / "top" / "env" / "bin").mkdir()
    (pytester.path / "top" / "env" / "bin" / "activate").write_text("", encoding="utf-8")
    expected = ["top/builds/square.yaml", "top/sub/deeper/square.yaml", "top/sub/square.yaml"]

    found, _ = discover([str(pytester.path / "top")])
    assert sorted(os.path.relpath(f, pytester.path) for f in found) == expected

    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "--co", "-q", "top")
    items = [line.split("::")[0] for line in result.outlines if "::" in line]
    assert sorted(set(items)) == expected


def test_roombactl_test_and_pytest_take_a_linked_folder_under_each_name(pytester):
    """With lk/alink -> zreal, `pytest lk` took both alink/ and zreal/ and `roombactl
    test lk` one of them, which one by the order the system listed the folder. A link
    back to a folder above is not followed (pytest goes round it 40 links deep)."""
    square = dict(examples("testing.md")[0])["square.yaml"]
    real = pytester.path / "lk" / "zreal"
    real.mkdir(parents=True)
    (real / "square.yaml").write_text(square, encoding="utf-8")
    (pytester.path / "lk" / "alink").symlink_to("zreal", target_is_directory=True)
    expected = ["lk/alink/square.yaml", "lk/zreal/square.yaml"]

    result = pytester.runpytest("-p", "roombactl.sim.specs.pytest_plugin", "--co", "-q", "lk")
    items = [line.split("::")[0] for line in result.outlines if "::" in line]
    assert sorted(set(items)) == expected
    found, _ = discover([str(pytester.path / "lk")])
    assert [os.path.relpath(f, pytester.path) for f in found] == expected

    (real / "up").symlink_to("..", target_is_directory=True)  # a loop: lk/zreal/up/zreal/...
    (real / "self").symlink_to(".", target_is_directory=True)
    found, _ = discover([str(pytester.path / "lk")])
    assert [os.path.relpath(f, pytester.path) for f in found] == expected


def test_a_folder_named_is_searched_whatever_its_name(tmp_path):
    """The rule is about the folders below the one named, as pytest's is."""
    (tmp_path / "build").mkdir()
    (tmp_path / "build" / "a.spec.yaml").write_text("x", encoding="utf-8")
    found, _ = discover([str(tmp_path / "build")])
    assert found == [str(tmp_path / "build" / "a.spec.yaml")]


def test_shipped_behaviors_each_have_a_spec():
    behaviors = sorted(p.stem for p in (ROOT / "behaviors").glob("*.yaml"))
    folder = ROOT / "behaviors" / "specs"
    specs = sorted(p.name.removesuffix(".spec.yaml") for p in folder.glob("*.spec.yaml"))
    assert specs == behaviors
    for path in folder.glob("*.spec.yaml"):
        load_spec(str(path))  # valid


def test_worlds_and_overrides_reach_the_replay_command(spec):
    path = spec(
        "duration: 20\nset: {FORWARD_SPEED: 0.4}\nexpect:\n  - name: early\n"
        "    world: [lab, furnished-lab]\n    always: time < 1.5\n"
    )
    session = run_session([path], jobs=1)
    assert [v.exp.name for v in session.verdicts] == ["early [lab]", "early [furnished-lab]"]
    v = session.verdicts[1]
    (cx,) = session.counterexamples[id(v)]
    assert "--world furnished-lab --set FORWARD_SPEED=0.4" in cx.trace_command
    out = CliRunner().invoke(main, [*cx.trace_command.split()[1:], "--format", "csv"])
    rows = {int(r.split(",")[0]): r.split(",") for r in out.output.splitlines() if r[:1].isdigit()}
    assert float(rows[cx.step][5]) == 0.4 == cx.rows[3][5]  # the overridden speed, replayed
    assert float(rows[cx.step][2]) == cx.rows[3][2]


def test_an_expectations_set_adds_to_the_specs_per_constant(spec):
    """b's set names GO_BACK_TIME only: it used to replace the spec's set, so b ran at the
    default FORWARD_SPEED (its first bump at 36.933 s, v = -0.1 in GoBack) and failed."""
    path = spec(
        """\
        seeds: 0
        duration: 100
        set: {FORWARD_SPEED: 0.3}
        expect:
          - name: a
            always: v > 0
          - name: b
            always: v > 0
            set: {GO_BACK_TIME: 0.5}
          - name: c
            always: v > 0
            set: {FORWARD_SPEED: 0.3, GO_BACK_TIME: 0.5}
          - name: d
            always: time < 1
            set: {GO_BACK_TIME: 0.5, FORWARD_SPEED: 0.2}
        """
    )
    out = json.loads(CliRunner().invoke(main, ["test", path, "--json"]).output)
    a, b, c, d = out["expectations"]
    assert a["settings"]["set"] == {"FORWARD_SPEED": "0.3"}
    assert b["settings"]["set"] == c["settings"]["set"]
    assert b["settings"]["set"] == {"FORWARD_SPEED": "0.3", "GO_BACK_TIME": "0.5"}
    assert d["settings"]["set"] == {"FORWARD_SPEED": "0.2", "GO_BACK_TIME": "0.5"}
    assert b["passed"] and b["seeds"] == c["seeds"]  # one run, the same outcome
    (cx,) = d["counterexamples"]
    assert cx["replay"] == (
        f"roombactl trace {os.path.relpath(FSM)} --seed 0 --set FORWARD_SPEED=0.2"
        " --set GO_BACK_TIME=0.5"
        " --duration 1.066667"
    )
    assert cx["rows"][0][5] == 0.2  # the run itself drove at the expectation's speed


def test_an_inherited_constant_wrong_with_an_expectations_set_is_named_at_its_set(spec):
    path = spec(
        """\
        set: {FORWARD_SPEED: GO_BACK_TIME}
        expect:
          - always: v > 0
            set: {GO_BACK_TIME: FORWARD_SPEED}
        """
    )
    assert errors_of(path) == [
        f"{path}:5:10: expect[0].set: FORWARD_SPEED (from the spec's set): depends on "
        "constant 'GO_BACK_TIME', which is invalid",
        f"{path}:5:25: expect[0].set.GO_BACK_TIME: constants form a cycle: GO_BACK_TIME"
        " -> FORWARD_SPEED -> GO_BACK_TIME",
    ]


def test_full_runs_every_run_to_its_end(spec):
    path = spec("duration: 30\nexpect:\n  - always: time < 1\n")
    early = json.loads(CliRunner().invoke(main, ["test", path, "--json"]).output)
    full = json.loads(CliRunner().invoke(main, ["test", path, "--json", "--full"]).output)
    (e,) = early["expectations"][0]["seeds"]
    (f,) = full["expectations"][0]["seeds"]
    assert e["stopped_early"] and e["steps"] < 1800
    assert not f["stopped_early"] and f["steps"] == 1800
    assert e["step"] == f["step"] == 60


def test_a_spec_expression_mistake_is_at_its_part_with_the_specs_own_message(spec):
    """The spec's messages about coverage replace the expression's own: at the name too."""
    path = spec(
        """\
        expect:
          - never: bumper and covrage > 0.5
          - never: bumper or coverage > 0.5
        """
    )
    assert errors_of(path) == [
        f"{path}:3:{column(path, 3, 'covrage')}: expect[0].never: unknown name 'covrage' "
        "(did you mean 'coverage'? it is known at an instant only: at: T)",
        f"{path}:4:{column(path, 4, 'coverage')}: expect[1].never: coverage is known at an "
        "instant only: use at: T with expect: coverage >= F",
    ]


def test_an_unknown_key_meaning_a_missing_required_key_is_one_line_in_a_spec(spec, tmp_path):
    path = spec(
        """\
        expect:
          - {after: bumper, thn: "in_state('Rotate')", within: 2}
          - {after: bumper, then: "in_state('Rotate')", withn: 2}
          - {at: 3, expct: coverage > 0}
          - {nevr: bumper}
          - {name: x}
        """
    )
    forms = "always, never, eventually, after, at, no_faults"
    assert errors_of(path) == [
        f"{path}:3:21: expect[0].thn: unknown key 'thn' (did you mean 'then'?)",
        f"{path}:4:49: expect[1].withn: unknown key 'withn' (did you mean 'within'?)",
        f"{path}:5:13: expect[2].expct: unknown key 'expct' (did you mean 'expect'?)",
        f"{path}:6:6: expect[3].nevr: unknown key 'nevr' (did you mean 'never'?)",
        f"{path}:7:5: expect[4]: an expectation needs one of: {forms} (e.g. always: ...)",
    ]
    top = tmp_path / "top.spec.yaml"
    top.write_text(f"behavor: {FSM}\nexpct:\n  - never: bumper\n", encoding="utf-8")
    assert errors_of(str(top)) == [
        f"{top}:1:1: behavor: unknown key 'behavor' (did you mean 'behavior'?)",
        f"{top}:2:1: expct: unknown key 'expct' (did you mean 'expect'?)",
    ]
