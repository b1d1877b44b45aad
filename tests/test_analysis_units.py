"""Static checks for the new users' classic slips: a child's transition an enclosing
state's always beats (outer states are checked first), a constant command beyond the
robot's limits (cm/s, deg/s), a timer compared with `==`."""

from __future__ import annotations

import pytest
from roombactl.engine.analysis import analyze
from roombactl.engine.validate import validate_file


def rendered(write, text: str) -> list[str]:
    path = write(text)
    return [d.render().removeprefix(f"{path}:") for d in analyze(validate_file(path))]


SHADOW_PARENT = """\
kind: fsm
name: shadow-parent
initial: P
states:
  P:
    initial: C
    transitions:
      - {when: bumper, to: Recover}
    states:
      C:
        drive: {linear: 0.5}
        transitions:
          - {when: bumper, to: Special}
          - {when: t > 2, to: D}
      D:
        drive: {linear: 0.2}
        transitions:
          - {when: t > 2, to: C}
  Special:
    drive: {linear: -0.1}
    transitions: [{when: t > 1, to: P}]
  Recover:
    drive: {linear: -0.1}
    transitions: [{when: t > 1, to: P}]
"""


def test_a_childs_transition_an_enclosing_state_always_takes_first(write):
    assert rendered(write, SHADOW_PARENT) == [
        "13:20: warning: states.P.states.C.transitions[0].when: transition 1 of P/C "
        "(`bumper` → Special) never fires: P's transition 1 (`bumper` → Recover) is checked "
        "first and holds whenever it does (an enclosing state's transitions come first) "
        "[shadowed-transition]",
        "19:3: warning: states.Special: state Special is reached only through transitions "
        "that can never fire [unreachable-state]",
    ]


@pytest.mark.parametrize(
    "outer, inner",
    [
        ("true", "bumper"),  # fires at the parent's first check
        ("bumper", "bumper and n > 1"),  # implied by the parent's
        ("n > 1", "n > 1"),
    ],
)
def test_implied_by_an_enclosing_states_transition(write, outer, inner):
    text = (
        SHADOW_PARENT.replace("{when: bumper, to: Recover}", f"{{when: '{outer}', to: Recover}}")
        .replace("{when: bumper, to: Special}", f"{{when: '{inner}', to: Special}}")
        .replace("initial: P\n", "variables: {n: 0}\ninitial: P\n")
    )
    assert [line for line in rendered(write, text) if "Special" in line] == [
        "14:20: warning: states.P.states.C.transitions[0].when: transition 1 of P/C "
        f"(`{inner}` → Special) never fires: P's transition 1 (`{outer}` → Recover) is "
        "checked first and holds whenever it does (an enclosing state's transitions come "
        "first) [shadowed-transition]",
        "20:3: warning: states.Special: state Special is reached only through transitions "
        "that can never fire [unreachable-state]",
    ]


# Each of P and C sets its own `wait` (not declared under `variables:`): two variables.
OWN_WAITS = {
    "    initial: C\n": "    initial: C\n    on_enter: {wait: 'uniform(0, 10)'}\n",
    "        drive: {linear: 0.5}\n": "        drive: {linear: 0.5}\n        on_enter: {wait: 'uniform(0, 10)'}\n",
}


@pytest.mark.parametrize(
    "outer, inner, hooks",
    [
        ("t > 2", "t > 2", {}),  # each level has its own timer
        ("uniform(0, 1) > 0.5", "uniform(0, 1) > 0.5", {}),  # a new draw at each check
        ("bumper and n > 1", "bumper", {}),  # the child's holds more often
        ("wait > 3", "wait > 3", OWN_WAITS),  # P's wait is not C's
    ],
)
def test_an_enclosing_condition_that_means_something_else_shadows_nothing(
    write, outer, inner, hooks
):
    text = (
        SHADOW_PARENT.replace("{when: bumper, to: Recover}", f"{{when: '{outer}', to: Recover}}")
        .replace("{when: bumper, to: Special}", f"{{when: '{inner}', to: Special}}")
        .replace("initial: P\n", "variables: {n: 0}\ninitial: P\n")
    )
    for old, new in hooks.items():
        text = text.replace(old, new)
    about_special = [
        line
        for line in rendered(write, text)
        if "→ Special) never fires" in line or "state Special" in line
    ]
    assert about_special == []


LAB = """\
kind: fsm
name: lab
constants: {FORWARD_SPEED: 50, ANGULAR_SPEED: 30, BACK_TIME: 0.5}
initial: Forward
states:
  Forward:
    drive: {linear: FORWARD_SPEED, angular: 0}
    transitions: [{when: bumper, to: Back}]
  Back:
    drive: {linear: -FORWARD_SPEED, angular: 'ANGULAR_SPEED * sin(t)'}
    transitions: [{when: t > BACK_TIME, to: Turn}]
  Turn:
    on_enter: {drive: {linear: 0, angular: ANGULAR_SPEED}}
    transitions: [{when: t > 1, to: Forward}]
"""


def test_a_constant_command_beyond_the_robots_limits(write):
    end = "on every tick (wrong units? speeds are m/s, angular speeds rad/s) [command-beyond-limit]"
    assert rendered(write, LAB) == [
        "7:21: warning: states.Forward.drive.linear: commands 50 m/s, beyond "
        f"robot.max_linear_speed 1 m/s: clamped to 1 m/s {end}",
        "10:21: warning: states.Back.drive.linear: commands -50 m/s, beyond "
        f"robot.max_linear_speed 1 m/s: clamped to -1 m/s {end}",
        "13:44: warning: states.Turn.on_enter.drive.angular: commands 30 rad/s, beyond "
        f"robot.max_angular_speed 2 rad/s: clamped to 2 rad/s {end}",
    ]


def test_commands_within_the_limits_or_not_constant_are_fine(write):
    text = LAB.replace(
        "{FORWARD_SPEED: 50, ANGULAR_SPEED: 30,", "{FORWARD_SPEED: 1, ANGULAR_SPEED: 2,"
    )
    assert rendered(write, text) == []
    faster = LAB.replace(
        "initial: Forward", "robot: {max_linear_speed: 60, max_angular_speed: 40}\ninitial: Forward"
    )
    assert rendered(write, faster) == []


def test_a_leaf_commands_beyond_the_limit_once_for_all_its_uses(write):
    text = """\
    kind: bt
    name: x
    leaves:
      Spin: {drive: {angular: 90}, success: t > 1}
    tree: {type: sequence, children: [Spin, Spin]}
    """
    assert rendered(write, text) == [
        "4:27: warning: leaves.Spin.drive.angular: commands 90 rad/s, beyond "
        "robot.max_angular_speed 2 rad/s: clamped to 2 rad/s on every tick (wrong units? "
        "speeds are m/s, angular speeds rad/s) [command-beyond-limit]",
    ]


def timer_text(when: str, dt: str = "1/60") -> str:
    return f"""\
kind: fsm
name: x
sim: {{dt: {dt}}}
constants: {{BACK_TIME: 0.5}}
initial: A
states:
  A:
    drive: {{linear: 0.5}}
    transitions: [{{when: '{when}', to: B}}]
  B:
    drive: {{linear: -0.1}}
    transitions: [{{when: t > 1, to: A}}]
"""


def test_a_timer_compared_with_equals_to_a_time_it_never_lands_on(write):
    # 30 steps of 1/60 summed in floating point give 0.49999..., then 0.5166...
    assert rendered(write, timer_text("t == BACK_TIME")) == [
        "9:26: warning: states.A.transitions[0].when: `t == BACK_TIME`: the timer t never "
        "equals 0.5 exactly (it takes the values 0, dt, 2dt, … with dt = 0.0166667, as a "
        "running sum in floating point), so `==` never holds; compare with `>=` or `>` [timer-equality]",
    ]
    (different,) = rendered(write, timer_text("bumper or BACK_TIME != t"))
    assert "so `!=` always holds; compare with `<` or `<=` [timer-equality]" in different
    (sim_time,) = rendered(write, timer_text("time == BACK_TIME + 0.01"))
    assert "`time == BACK_TIME + 0.01`: time never equals 0.51 exactly" in sim_time


@pytest.mark.parametrize(
    "when, dt",
    [
        ("t == 1", "0.5"),  # the sum lands on it
        ("t == 0", "1/60"),  # the first check sees 0
        ("time == 0.5", "1/60"),  # 30 * (1/60) is 0.5 exactly
        ("t >= BACK_TIME", "1/60"),
        ("t == n", "1/60"),  # not a constant: not judged
    ],
)
def test_a_timer_equality_that_can_hold_is_fine(write, when, dt):
    text = timer_text(when, dt).replace("initial: A", "variables: {n: 0}\ninitial: A")
    assert [line for line in rendered(write, text) if "timer-equality" in line] == []


# The new checks look inside a behavior's parts: a state's tree, a machine leaf's machine
# (inline or a file), and an included tree, each located in its own file.
FAST_MACHINE = """\
kind: fsm
name: m
initial: A
states:
  A:
    drive: {linear: 20}
    transitions: [{when: t == 0.7, to: B}]
  B:
    final: success
"""
TIMER_END = (
    "the timer t never equals 0.7 exactly (it takes the values 0, dt, 2dt, … with dt = "
    "0.0166667, as a running sum in floating point), so `==` never holds; compare with "
    "`>=` or `>` [timer-equality]"
)
LIMIT_END = (
    "beyond robot.max_linear_speed 1 m/s: clamped to 1 m/s on every tick (wrong units? "
    "speeds are m/s, angular speeds rad/s) [command-beyond-limit]"
)


def in_folder(write, tmp_path, monkeypatch, files: dict[str, str]) -> list[str]:
    """The warnings of the first file, with the others beside it (names as written)."""
    monkeypatch.chdir(tmp_path)
    for name, text in files.items():
        write(text, name)
    return [d.render() for d in analyze(validate_file(next(iter(files))))]


def test_the_new_checks_inside_a_states_tree(write, tmp_path, monkeypatch):
    top = """\
    kind: fsm
    name: top
    initial: A
    states:
      A:
        tree:
          type: sequence
          children:
            - {type: action, name: Go, drive: {linear: 20}, success: t == 0.7}
        transitions: [{when: tree_status == success, to: B}]
      B:
        final: success
    """
    lines = in_folder(write, tmp_path, monkeypatch, {"top.yaml": top})
    assert [line for line in lines if "[never" not in line] == [
        "top.yaml:9:52: warning: states.A.tree.children[0].drive.linear: commands 20 m/s, "
        + LIMIT_END,
        "top.yaml:9:66: warning: states.A.tree.children[0].success: `t == 0.7`: " + TIMER_END,
    ]


def test_the_new_checks_inside_a_machine_file_say_where_it_is_included(
    write, tmp_path, monkeypatch
):
    top = "kind: bt\nname: top\ntree:\n  type: sequence\n  children:\n    - {fsm: m.yaml}\n"
    lines = in_folder(write, tmp_path, monkeypatch, {"top.yaml": top, "m.yaml": FAST_MACHINE})
    assert lines == [
        f"m.yaml:6:21: warning: states.A.drive.linear: commands 20 m/s, {LIMIT_END} "
        "(included from top.yaml:6:13)",
        f"m.yaml:7:26: warning: states.A.transitions[0].when: `t == 0.7`: {TIMER_END} "
        "(included from top.yaml:6:13)",
    ]


def test_a_machine_files_own_ignore_silences_its_findings(write, tmp_path, monkeypatch):
    silenced = FAST_MACHINE.replace(
        "initial: A", "ignore: {timer-equality: intended, command-beyond-limit: fast}\ninitial: A"
    )
    top = "kind: bt\nname: top\ntree: {fsm: m.yaml}\n"
    assert in_folder(write, tmp_path, monkeypatch, {"top.yaml": top, "m.yaml": silenced}) == []
    # The includer's ignore silences them too (as it does everything it holds).
    top = "kind: bt\nname: top\nignore: {timer-equality: intended}\ntree: {fsm: m.yaml}\n"
    (left,) = in_folder(write, tmp_path, monkeypatch, {"top.yaml": top, "m.yaml": FAST_MACHINE})
    assert "[command-beyond-limit] (included from top.yaml:4:13)" in left


def test_the_new_checks_inside_an_included_tree_with_its_constants(write, tmp_path, monkeypatch):
    top = """\
    kind: bt
    name: top
    tree:
      type: sequence
      children:
        - {include: go.yaml, with: {SPEED: 50}}
    """
    go = """\
    kind: bt
    name: go
    constants: {SPEED: 0.5, BACK_TIME: 0.7}
    leaves:
      Go: {drive: {linear: SPEED}, success: t == BACK_TIME}
    tree: Go
    """
    lines = in_folder(write, tmp_path, monkeypatch, {"top.yaml": top, "go.yaml": go})
    assert lines == [
        f"go.yaml:5:24: warning: leaves.Go.drive.linear: commands 50 m/s, {LIMIT_END} "
        "(included from top.yaml:6:17)",
        "go.yaml:5:41: warning: leaves.Go.success: `t == BACK_TIME`: "
        f"{TIMER_END} (included from top.yaml:6:17)",
    ]
