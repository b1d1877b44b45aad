"""Static checks and floating-point rounding: a command past the robot's limit by rounding
only, and arithmetic on the timer that rounds at run time, draw no warning; the messages
say what is true of each case."""

from __future__ import annotations

import ast

from roombactl.engine.analysis import analyze, intervals
from roombactl.engine.validate import validate_file


def rendered(write, text: str) -> list[str]:
    path = write(text)
    return [d.render().removeprefix(f"{path}:") for d in analyze(validate_file(path))]


def cond(text: str) -> intervals.Dnf:
    return intervals.dnf(ast.parse(text, mode="eval").body)


def commands(speed: str, rate: str) -> str:
    return f"""\
    kind: fsm
    name: edge
    constants:
      SPEED: {speed}
      TURN_RATE: {rate}
    initial: Forward
    states:
      Forward:
        drive: {{linear: SPEED}}
        transitions: [{{when: bumper, to: Turn}}]
      Turn:
        drive: {{angular: TURN_RATE}}
        transitions: [{{when: t > 1, to: Forward}}]
    """


def test_a_command_at_the_limit_but_for_rounding_is_not_beyond_it(write):
    # 0.1 * 3 / 0.3 is 1.0000000000000002, (0.1 + 0.2) / 0.15 is 2.0000000000000004.
    assert rendered(write, commands("0.1 * 3 / 0.3", "(0.1 + 0.2) / 0.15")) == []


def test_a_command_just_beyond_the_limit_never_reads_as_the_limit(write):
    end = "on every tick (wrong units? speeds are m/s, angular speeds rad/s) [command-beyond-limit]"
    assert rendered(write, commands("1.0000001", "-2.00000001")) == [
        "9:21: warning: states.Forward.drive.linear: commands 1.0000001 m/s, beyond "
        f"robot.max_linear_speed 1 m/s: clamped to 1 m/s {end}",
        "12:22: warning: states.Turn.drive.angular: commands -2.00000001 rad/s, beyond "
        f"robot.max_angular_speed 2 rad/s: clamped to -2 rad/s {end}",
    ]


SCALED = """\
kind: fsm
name: scaled
sim: {dt: 0.1, duration: 3}
initial: A
states:
  A:
    drive: {linear: 0.0}
    transitions:
      - {when: t >= 0.9, to: B}
      - {when: 'LATER', to: C}
  B: {final: success}
  C: {final: failure}
"""


def test_arithmetic_on_the_timer_that_rounds_is_not_called_shadowed(write):
    # After nine steps of 0.1, t is 0.8999999999999999 and 10 * t is 9.0: C is taken.
    assert rendered(write, SCALED.replace("LATER", "10 * t >= 9")) == []
    assert rendered(write, SCALED.replace("LATER", "t - 0.9 >= 0 and bumper")) == []


def test_arithmetic_on_the_timer_well_past_the_bound_is_still_shadowed(write):
    (shadow, unreachable) = rendered(write, SCALED.replace("LATER", "10 * t >= 20"))
    assert "transition 2 (`10 * t >= 20` → C) never fires" in shadow
    assert "[unreachable-state]" in unreachable


def test_rounded_bounds_in_the_interval_analysis():
    dt = 0.1
    assert intervals.pre_empted(cond("10 * t >= 9"), [cond("t >= 0.9")], dt) is None
    assert intervals.pre_empted(cond("t >= 0.9"), [cond("10 * t >= 9")], dt) is None
    assert intervals.pre_empted(cond("t == 0.3"), [cond("2 * t == 0.6")], dt) is None
    assert intervals.pre_empted(cond("2 * t > 3"), [cond("t > 1")], dt) == 0
    assert intervals.pre_empted(cond("t > 3 and bumper"), [cond("t / 2 > 1")], dt) == 0
    # The bare timer against a constant is exact, whatever the constant's own arithmetic.
    assert intervals.pre_empted(cond("t >= 0.3 * 3"), [cond("t >= 0.3 * 3 - 0")], dt) == 0
    assert intervals.always_true(cond("t >= 0 or bumper"))


MIXED = """\
kind: fsm
name: s5
initial: Patrol
states:
  Patrol:
    initial: Forward
    transitions:
      - {when: bumper and x > 1, to: Back}
    states:
      Forward:
        drive: {linear: 0.5}
        transitions:
          - {when: y > 1, to: Dodge}
          - {when: bumper and (x > 1 or y > 1), to: Back2}
  Back:
    transitions: [{when: t > 0.5, to: Patrol}]
  Back2:
    transitions: [{when: t > 0.5, to: Patrol}]
  Dodge:
    transitions: [{when: t > 1, to: Patrol}]
"""


def test_a_shadow_by_an_enclosing_and_an_own_transition_together_says_so(write):
    shadow, _ = rendered(write, MIXED)
    assert shadow == (
        "14:20: warning: states.Patrol.states.Forward.transitions[1].when: transition 2 of "
        "Patrol/Forward (`bumper and (x > 1 or y > 1)` → Back2) never fires: whenever it "
        "could, one of Patrol's transition 1 (`bumper and x > 1` → Back) and Patrol/Forward's "
        "transition 1 (`y > 1` → Dodge), checked before it, fires first (an enclosing "
        "state's transitions come first) [shadowed-transition]"
    )


EQUALS = """\
kind: fsm
name: te
sim: {dt: 0.1}
initial: A
states:
  A:
    drive: {linear: 0.0}
    transitions:
      - {when: 0.3 == t, to: B}
      - {when: t == 0.3 and not bumper, to: B}
      - {when: not (t != 0.3), to: B}
      - {when: t > 5 and t < 5.5, to: B}
      - {when: t > 6, to: B}
  B: {final: success}
"""


def test_a_shadow_by_an_implying_transition_does_not_say_it_fires(write):
    found = rendered(write, EQUALS)
    shadows = [d.split("never fires: ")[1] for d in found if "[shadowed-transition]" in d]
    assert shadows == [
        "transition 1 (`0.3 == t` → B) is checked first and holds whenever it does "
        "[shadowed-transition]",
        "transition 1 (`0.3 == t` → B) is checked first and holds whenever it does "
        "[shadowed-transition]",
        "transition 4 (`t > 5 and t < 5.5` → B) always fires first [shadowed-transition]",
    ]


def test_a_negated_inequality_of_the_timer_is_told_to_compare_with_at_least(write):
    (negated,) = [d for d in rendered(write, EQUALS) if "`not (t != 0.3)`:" in d]
    assert negated.endswith(
        "so `!=` always holds, and its `not` never does; compare with `>=` or `>` [timer-equality]"
    )
