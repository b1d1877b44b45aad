"""Regression tests for hostile input (issue 14, engine side): one minimal case per family.
Every input that validates also runs; everything else is one located, printable line."""

from __future__ import annotations

import re
import textwrap
from pathlib import Path

import pytest
from bench_files import big_fsm_text  # tests/ is on sys.path
from roombactl.engine import limits
from roombactl.engine.errors import BehaviorFileError, Diagnostic, SimulationError, UsageError
from roombactl.engine.loader import load_text
from roombactl.engine.validate import parse_overrides, validate_file, validate_text
from roombactl.sim import api

ROOT = Path(__file__).resolve().parent.parent
LOCATED = re.compile(r"^[^\n]+:\d+:\d+: [^\n]+$")

FSM = """\
kind: fsm
name: x
initial: A
states:
  A:
    drive: {linear: LINEAR, angular: 0}
    transitions:
      - {when: bumper, to: A}
"""


def fsm(linear="0.3", extra=""):
    return FSM.replace("LINEAR", linear) + extra


def errors(text: str, file: str = "f.yaml") -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_text(text, file)
    rendered = [d.render() for d in info.value.diagnostics]
    for line in rendered:
        assert LOCATED.match(line) and line.isprintable(), repr(line)
    return rendered


def only(text: str) -> str:
    found = errors(text)
    assert len(found) == 1, found
    return found[0]


# -- 1. numbers that validate, then crash or hang ----------------------------------------


def test_a_constant_complex_power_is_a_located_validation_error():
    text = fsm('"(-8) ** 0.5"')
    column = text.splitlines()[5].index("(-8)") + 1  # at the power, inside the quotes
    assert only(text).startswith(
        f"f.yaml:6:{column}: states.A.drive.linear: (-8.0) ** 0.5 is not a real number"
    )


def test_a_complex_power_at_run_time_is_a_located_runtime_error(write):
    path = write(fsm('"(time - 10) ** 0.5"'))
    with pytest.raises(SimulationError) as info:
        api.run(path, duration=1)
    message = str(info.value)
    assert LOCATED.match(message)
    assert "in A: (-10.0) ** 0.5 is not a real number" in message


def test_real_powers_run_unchanged(write):
    path = write(fsm('"(time + 1) ** 0.5 / 10"'))
    assert api.run(path, duration=1).steps == 60


def test_a_400_digit_integer_is_located():
    assert "(400 digits) is too large" in only(fsm("9" * 400))
    assert "(400 digits) is too large" in only(fsm(f'"{"9" * 400} * 2"'))


@pytest.mark.parametrize("dt", ["1e-300", "5e-324", "1e6", "0", "-1", "nan"])
def test_extreme_dt_is_out_of_range(dt):
    message = only(fsm(extra=f"sim: {{dt: {dt}}}\n"))
    assert "sim.dt" in message


def test_a_step_longer_than_the_run_is_an_error():
    message = only(fsm(extra="sim: {dt: 0.5, duration: 0.2}\n"))
    assert "sim.duration: 0.2 s is shorter than one step (dt = 0.5 s)" in message


@pytest.mark.parametrize("duration", ["1e300", "inf", "0"])
def test_the_files_duration_is_capped(duration):
    assert "sim.duration" in only(fsm(extra=f"sim: {{duration: {duration}}}\n"))


def test_the_number_of_steps_is_bounded():
    message = only(fsm(extra="sim: {dt: 0.0001, duration: 100000}\n"))
    assert "more than 100,000,000" in message


def test_timeout_seconds_has_a_range():
    text = """\
kind: bt
name: b
leaves:
  L: {drive: {linear: 0.2}, success: t > 1}
tree: {type: timeout, seconds: 1e307, child: L}
"""
    assert "tree.seconds: must be greater than 0 and at most 1e+06 s" in only(text)


def test_a_huge_room_is_out_of_range(write):
    path = write(fsm(extra="world: {name: w, room: {width: 1e307, height: 4}}\n"))
    with pytest.raises(BehaviorFileError) as info:
        api.prepare(path)
    message = info.value.diagnostics[0].render()
    assert "9:32: world.room.width: must be from 0.1 to 10000 m, got 1e+307" in message
    world = write("kind: world\nname: w\nroom: {width: 4, height: 1e307}\n")
    assert "3:26: room.height: must be from 0.1 to 10000 m" in api.validate([world])[0].render()


@pytest.mark.parametrize(
    "robot",
    ["{radius: 1e-9}", "{radius: 3}", "{max_linear_speed: 1e300}", "{max_angular_speed: 0}"],
)
def test_robot_numbers_have_ranges(robot):
    assert "robot." in only(fsm(extra=f"robot: {robot}\nworld: furnished-lab\n"))


def test_a_fast_small_robot_is_refused_rather_than_sub_stepped_forever():
    message = only(fsm(extra="robot: {radius: 0.01, max_linear_speed: 10}\nsim: {dt: 0.1}\n"))
    assert "more than 32 times its radius" in message


def test_the_extreme_corner_of_the_ranges_runs_to_the_end(write):
    # The smallest robot at the largest step the ranges allow, among furniture.
    path = write(
        fsm("10", "robot: {radius: 0.01, max_linear_speed: 10}\n")
        + "sim: {dt: 0.032}\nworld: furnished-lab\n"
    )
    result = api.run(path, duration=2.048)
    assert result.steps == 64


def test_an_oversized_robot_is_checked_against_the_world_without_robot_start(write):
    path = write(
        fsm(extra="robot: {radius: 0.9}\n")
        + "world: {name: w, room: {width: 2, height: 1.5}, starts: {default: {x: 1, y: 0.75}}}\n"
    )
    with pytest.raises(BehaviorFileError) as info:
        api.prepare(path)
    message = info.value.diagnostics[0].render()
    assert f"{path}:9:17: robot.radius: in world 'w', start 'default': the robot" in message


def test_every_range_is_documented():
    """The tables of docs/format.md and docs/worlds.md list exactly the catalogue."""
    for doc, table in (("format.md", limits.BEHAVIOR), ("worlds.md", limits.WORLD)):
        text = (ROOT / "docs" / doc).read_text(encoding="utf-8")
        for field, rng in table.items():
            row = f"| `{field}` | {rng.text()} |"
            assert row in text, f"{doc} lacks the row {row}"


# -- 2. text from a file is data -------------------------------------------------------


def test_a_key_with_a_newline_or_escape_sequence_stays_one_escaped_line():
    text = fsm().replace("    drive", '    "dr\\nive\\e[31m": 1\n    drive')
    message = only(text)
    assert "\x1b" not in message and "\n" not in message
    assert "dr\\nive\\x1b[31m" in message


def test_a_control_character_is_located_where_it_is():
    message = only(fsm().replace("name: x", "name: x\x07"))
    assert message == "f.yaml:2:8: (file): invalid YAML: character '\\x07' is not allowed"


def test_an_unknown_tag_is_one_line():
    message = only(fsm().replace("name: x", "name: !foo x"))
    assert (
        message
        == "f.yaml:2:7: name: bad value: could not determine a constructor for the tag '!foo'"
    )


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "name: x",
            "name: !!binary aGVsbG8=",
            "2:7: name: bad value: binary data (!!binary); write text",
        ),
        (
            "states:\n",
            "states: !!set {A}\n_:\n",
            "4:9: states: bad value: a set (!!set); write a mapping or a list",
        ),
        (
            "states:\n",
            "states: !!omap [{A: 1}]\n_:\n",
            "4:9: states: bad value: an ordered mapping (!!omap); write a mapping",
        ),
        (
            "kind: fsm",
            "kind: !!python/object/apply:os.system [true]",
            "1:7: kind: bad value: could not determine a constructor for the tag "
            "'tag:yaml.org,2002:python/object/apply:os.system'",
        ),
        (
            "states:\n",
            "states: !foo\n",
            "4:9: states: bad value: could not determine a constructor for the tag '!foo'",
        ),
    ],
)
def test_a_tag_plain_yaml_does_not_write_is_refused_on_any_node(old, new, message):
    # !!binary passed as text (the behavior was named 'hello'), a tagged collection as a
    # plain one: refused as an unknown tag on a scalar is. The tagged collections leave
    # the file's states under `_`, a mistake of its own, reported with it.
    found = errors(fsm().replace(old, new))
    top = "name, description, constants, variables, robot, world, sim, ignore, expect, kind"
    stray = [f"f.yaml:5:1: _: unknown key '_' (valid keys here: {top}, initial, states)"]
    stray = stray if "_:" in new else []
    assert found == [f"f.yaml:{message}", *stray]


def test_every_refused_tag_is_reported_with_the_files_other_mistakes():
    """The load stopped at the first refused tag: one line, whatever else was wrong. What
    is found about a refused node's stand-in (its text, the collection untagged: `initial`
    naming no state, a state that is a set's null) is not said again."""
    text = textwrap.dedent(
        """\
        kind: fsm
        name: !!binary aGVsbG8=
        initial: !foo A
        constants: {SPEED: 0.3, SLOW: !!python/object:os.system 1}
        states:
          A:
            drive: {linear: SPED, angular: 0}
            transitions:
              - {when: bumper, to: !!set {B}}
        """
    )
    assert errors(text) == [
        "f.yaml:2:7: name: bad value: binary data (!!binary); write text",
        "f.yaml:3:10: initial: bad value: could not determine a constructor for the tag '!foo'",
        "f.yaml:4:31: constants.SLOW: bad value: could not determine a constructor for the tag "
        "'tag:yaml.org,2002:python/object:os.system'",
        "f.yaml:7:21: states.A.drive.linear: unknown name 'SPED' (did you mean 'SPEED'?)",
        "f.yaml:9:28: states.A.transitions[0].to: bad value: a set (!!set); write a mapping or a list",
    ]


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "initial: A",
            "initial: 2024-01-01",
            "3:10: initial: expected text, got a date 2024-01-01",
        ),
        (
            "linear: 0.3",
            "linear: 2024-01-01 10:30:00",
            "6:21: states.A.drive.linear: expected a number or an expression, "
            "got a date and time 2024-01-01 10:30:00",
        ),
        (
            "to: A}\n",
            "to: A}\n  B: null\n",
            "9:6: states.B: expected a mapping, got nothing (null)",
        ),
        ("kind: fsm", "kind: [fsm]", "1:7: kind: kind must be 'fsm' or 'bt', got a list"),
        (
            "initial: A",
            "initial: A\nsim: {seed: true}",
            "4:13: sim.seed: must be a whole number, got true",
        ),
    ],
)
def test_a_value_is_described_as_yaml_writes_it_not_as_python_shows_it(old, new, message):
    assert only(fsm().replace(old, new)) == f"f.yaml:{message}"


def test_diagnostics_escape_whatever_they_are_given():
    d = Diagnostic("a\nb.yaml", 1, 2, "k\x1b[2J", "bad\u202e\r\nthing")
    assert d.render() == "a\\nb.yaml:1:2: k\\x1b[2J: bad\\u202e\\r\\nthing"
    assert Diagnostic(d.file, 1, 2, d.path, d.message) == d  # idempotent
    assert str(UsageError("--set x\ny")) == "--set x\\ny"


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("kind: [fsm]\n", "1:7: kind: kind must be 'fsm' or 'bt', got a list"),
        (fsm(extra="robot: {sensors: [bumper, 5]}\n"), "9:27: robot.sensors[1]:"),
        (fsm(extra="sim: {seed: 1.5}\n"), "9:13: sim.seed: must be a whole number"),
    ],
)
def test_odd_shapes_are_reported_not_crashed_on(text, where):
    assert where in only(text)


def test_unicode_lookalike_names_are_rejected():
    message = only(fsm().replace("when: bumper", "when: ｂｕｍｐｅｒ"))
    assert "states.A.transitions[0].when: name 'ｂｕｍｐｅｒ' is not plain ASCII" in message


@pytest.mark.parametrize("value", ["0x10", "1_0", "0o17", "0b1", "017"])
def test_only_decimal_numbers_in_files_and_set(write, value):
    assert "C" in only(fsm(extra=f"constants: {{C: {value}}}\n"))
    path = write(fsm(extra="constants: {C: 1}\n"))
    with pytest.raises(UsageError, match="--set C="):
        validate_file(path, parse_overrides([f"C={value}"]))


def test_decimal_numbers_are_accepted_everywhere(write):
    path = write(fsm("C", "constants: {C: 0.5}\n"))
    for value in ["16", "0.5", "-2.5e-1", ".5", "1e3"]:
        validate_file(path, parse_overrides([f"C={value}"]))
    assert load_text("a: -1.5e+3\nb: 10\n").data == {"a": -1500.0, "b": 10}


# -- 3. recursion and quadratic time ----------------------------------------------------


def test_thousands_of_states_and_transitions_compile_and_run(write):
    path = write(big_fsm_text(3000, transitions=3))
    assert api.run(path, duration=1).steps == 60


def test_thousands_of_references_to_one_leaf_validate():
    children = ", ".join(["L"] * 10_000)
    text = (
        "kind: bt\nname: b\nleaves:\n  L: {drive: {linear: 0.2}, success: t > 1}\n"
        f"tree: {{type: sequence, children: [{children}]}}\n"
    )
    behavior = validate_text(text)
    assert behavior.leaves()[-1].path == "sequence0/L#10000"


def _constants(definitions: list[str]) -> str:
    """A machine whose constants are ``definitions`` (``NAME: expression``), C0 used."""
    lines = "".join(f"  {d}\n" for d in definitions)
    return f"kind: fsm\nname: x\nconstants:\n{lines}initial: S\nstates: {{S: {{drive: {{linear: C0 * 0}}}}}}\n"


def _chain(n: int) -> str:
    """C0: C1 + 1, ..., C(n-1): Cn + 1, Cn: 1; so C0 is n + 1."""
    return _constants([*(f"C{i}: C{i + 1} + 1" for i in range(n)), f"C{n}: 1"])


def _cycle(n: int) -> str:
    """C0: C1 + 1, ..., C(n-1): C0 + 1."""
    return _constants([f"C{i}: C{(i + 1) % n} + 1" for i in range(n)])


# 1000 was the first length past Python's recursion limit; 60,000 (1.2 MB) is near the
# 2 MB limit, and takes some 20 s.
@pytest.mark.parametrize("n", [1, 2, 999, 1000, 3000, 10_000, 60_000])
def test_a_chain_of_constants_resolves_whatever_its_length(n, request):
    if n > 10_000 and not request.config.getoption("--slow"):
        pytest.skip("long: run with --slow")
    assert validate_text(_chain(n)).constants["C0"] == n + 1


def test_a_3000_constant_chain_validates_and_runs(write):
    path = write(_chain(3000))
    assert api.validate(path, warnings=False) == []
    assert api.run(path, duration=1).steps == 60


def test_a_2000_constant_cycle_is_one_located_line():
    found = errors(_cycle(2000))
    cycle = [line for line in found if "cycle" in line]
    assert cycle == [
        "f.yaml:4:7: constants.C0: constants form a cycle: C0 -> C1 -> C2 -> C3 -> C4 -> C5"
        " -> ... (1988 more) ... -> C1994 -> C1995 -> C1996 -> C1997 -> C1998 -> C1999 -> C0"
    ]
    # The others depend on an invalid constant: each says so, once.
    assert len(found) == 2000
    assert found[1] == "f.yaml:5:7: constants.C1: depends on constant 'C2', which is invalid"


def test_a_cycle_of_twelve_constants_is_named_whole():
    names = " -> ".join(f"C{i}" for i in [*range(12), 0])
    assert errors(_cycle(12))[0] == f"f.yaml:4:7: constants.C0: constants form a cycle: {names}"


def test_the_api_reports_a_long_cycle_as_diagnostics(write):
    found = api.validate(write(_cycle(2000)))
    assert "constants form a cycle: C0 -> C1" in found[0].render()


def test_plain_nodes_and_alias_expansions_have_separate_limits():
    from roombactl.engine.loader import MAX_ALIAS_VALUES

    many = "items:\n" + "".join(f"  - {{a: {i}, b: {i}}}\n" for i in range(30_000))
    assert len(load_text(many).data["items"]) == 30_000  # 150,000 values, no alias
    bomb = "a: &a [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]\n" + "".join(
        f"b{i}: *a\n" for i in range(MAX_ALIAS_VALUES // 10 + 1)
    )
    with pytest.raises(BehaviorFileError, match="alias bomb"):
        load_text(bomb)


# -- big machines: tree dispatch and chunked transitions, against a plain interpreter ---


class _Robot:
    def __init__(self) -> None:
        self.bumper, self.x, self.y, self.theta = False, 0.0, 0.0, 0.0
        self.commands: list[tuple[float, float]] = []

    def set_velocity(self, linear: float, angular: float) -> None:
        self.commands.append((linear, angular))


def _reference(states, transitions, drives, ticks, bumps, dt):
    """The FSM rule, written plainly: the first holding transition fires and enters its
    target (t = 0); if none fires, t += dt; then the current state's drive.
    ``transitions[s]`` is a list of (kind, threshold, target), kind 'bump' or 'after'."""
    s, t, out = 0, 0.0, []
    for k in range(ticks):
        bumper = k in bumps
        for kind, threshold, target in transitions[s]:
            if (kind == "bump" and bumper) or (kind == "after" and t > threshold):
                s, t = target, 0.0
                break
        else:
            t += dt
        out.append((s, drives[s]))
    return out


@pytest.mark.parametrize(("n_states", "n_transitions"), [(3, 2), (9, 2), (37, 3), (5, 150)])
def test_dispatch_matches_a_plain_interpreter(n_states, n_transitions):
    from roombactl.engine.runtime import Controller

    dt, ticks, bumps = 0.05, 400, {7, 8, 50, 51, 52, 201}
    transitions, lines = [], ["kind: fsm", "name: big", "initial: S0", "states:"]
    drives = [(0.1 + i / 1000, (i % 5) / 10) for i in range(n_states)]
    for i in range(n_states):
        own = [("bump", 0.0, (i * 7 + 3) % n_states)]
        # never-true transitions pad the chain past the chunk boundary (64) ...
        own += [("after", 1e6 + j, (i + j) % n_states) for j in range(n_transitions - 2)]
        own.append(("after", 0.12 + (i % 4) * 0.05, (i + 1) % n_states))  # ... then this
        transitions.append(own)
        lines += [
            f"  S{i}:",
            f"    drive: {{linear: {drives[i][0]}, angular: {drives[i][1]}}}",
            "    transitions:",
        ]
        for kind, threshold, target in own:
            when = "bumper" if kind == "bump" else f"t > {threshold!r}"
            lines.append(f"      - {{when: '{when}', to: S{target}}}")
    lines.append(f"sim: {{dt: {dt}}}")
    controller = Controller(validate_text("\n".join(lines) + "\n"))
    robot, got = _Robot(), []
    for k in range(ticks):
        robot.bumper = k in bumps
        active = controller.tick(robot)
        got.append((int(active[1:]), robot.commands[-1]))
    assert got == _reference(n_states, transitions, drives, ticks, bumps, dt)


def test_one_state_with_thousands_of_transitions_compiles_and_runs(write):
    path = write(big_fsm_text(2, transitions=3000))
    assert api.run(path, duration=1).steps == 60


def test_code_too_big_for_python_is_a_located_error(monkeypatch, write):
    import builtins

    from roombactl.engine.compile import base

    def refuse(*args, **kwargs):
        raise RecursionError("maximum recursion depth exceeded during compilation")

    path = write(fsm())
    monkeypatch.setattr(base, "compile", refuse, raising=False)
    with pytest.raises(SimulationError) as info:
        api.run(path, duration=1)
    assert str(info.value) == (
        f"{path}:1:1: (file): the behavior is too big to compile (maximum recursion depth exceeded "
        "during compilation): split it into smaller ones"
    )
    assert builtins.compile is not refuse
