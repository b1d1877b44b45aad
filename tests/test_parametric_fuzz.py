"""Differential fuzzing of parametric loops (codegen.parametrize): generated behaviors
whose expressions stress a literal against a variable (powers of constant bases and
exponents, divisions by powers of two, the library's functions of constants, -0.0 and
0.0, inf-producing and subnormal constants, timers, draws with constant bounds, integer
node fields) run on the literal loop, on its parametric template and on CPython: the same
outcome, coverage and trace, bit for bit.

Each example compiles two loops (seconds each): few examples, short runs. Skipped when
numba is not installed.
"""

from __future__ import annotations

import math
import re
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

numba = pytest.importorskip("numba")

from own_loops import own_variable  # noqa: E402  (tests/ is on sys.path)
from roombactl.sim.api import prepare, run  # noqa: E402
from roombactl.sim.fastpath.engine import Loop  # noqa: E402
from roombactl.sim.observe.records import Sink  # noqa: E402

STEPS = 900  # 15 s at the default dt
FUZZ = settings(
    max_examples=3,
    deadline=None,
    derandomize=True,
    phases=[Phase.explicit, Phase.generate],  # (shrinking a case costs minutes)
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@pytest.fixture(scope="module", autouse=True)
def _private_jit_cache(tmp_path_factory):
    """Loops compiled into this module's own cache, by numba in the process (an
    extension build per example would take minutes; test_aot_template builds one)."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
        mp.setenv("ROOMBACTL_NO_AOT", "1")
        yield


# -- generated behaviors -----------------------------------------------------------------
# Constants whose literal a compiler could fold or rewrite: powers of two, signed zeros,
# the extremes of the doubles.
VALUES = [
    "0.5", "2.0", "8.0", "4", "0.25", "-0.0", "0.0", "3.0", "0.1", "-2.5", "1e308",
    "5e-324", "1e-300", "0.75", "1.5", "-1.0", "10.0", "pi",
]  # fmt: skip

# Expressions of a bounded clock ``c`` (time % ..., t % ...) and the constants A, B, C.
# Each stays a finite number (a command is clamped, a domain kept positive).
TERMS = [
    "(2 * A) ** c",
    "c ** (abs(B) / 2 + 0.5)",
    "(c + 0.1) ** 2",
    "2 ** c",
    "8 ** c",
    "0.5 ** c",
    "c ** 0.5",
    "(c + 1) ** -1",
    "(c + 1) ** -2",
    "c ** 3",
    "hold ** c",
    "c / 4",
    "c / 3",
    "c / 0.1",
    "c / 1024",
    "c * 5e-324 * 1e300",
    "min(A, c, -0.0)",
    "max(B, c, 0.0)",
    "clamp(c - 1, -abs(A), abs(B))",
    "abs(-0.0 * c)",
    "sqrt(c + abs(A))",
    "exp(-c)",
    "log(c + 1)",
    "log(c + 1, 2)",
    "sin(A * c)",
    "cos(B + c)",
    "atan2(A, -0.0) + atan2(c, B)",
    "hypot(A, c)",
    "wrap_angle(A * 7 + c)",
    "uniform(-abs(A), abs(A))",
    "sign(c - 0.5)",
    "floor(c * 3) / 3",
    "(1 if 1e308 * c > 1e308 else 0)",
    "(0.5 if c * 1e308 * 10 > 1e308 else -0.0)",
    "(c if -0.0 == 0.0 else 0)",
    "(1 if c * -0.0 < 0.0 else -0.0) + (1 if A == -0.0 else 0)",
    "lerp(A, B, c / 2) % 1",
]
CLOCKS = ["time % 1.37", "t % 1.1", "time % 0.7", "(time * 3) % 2"]


def _expr(draw) -> str:
    """A sum of a few terms of one clock (``c``, token by token), clamped to what a
    command takes."""
    clock = draw(st.sampled_from(CLOCKS))
    terms = draw(st.lists(st.sampled_from(TERMS), min_size=2, max_size=4, unique=True))
    body = " + ".join(f"({term})" for term in terms)
    body = re.sub(r"\bc\b", f"({clock})", body)
    return f"clamp({body}, -1, 1)"


@st.composite
def constants(draw) -> dict[str, str]:
    return {name: draw(st.sampled_from(VALUES)) for name in ("A", "B", "C")}


def _block(mapping: dict[str, str], indent: int) -> str:
    pad = " " * indent
    return "\n".join(f'{pad}{key}: "{value}"' for key, value in mapping.items())


@st.composite
def fsm(draw) -> str:
    consts = draw(constants())
    names = ["S0", "S1", "S2"]
    states = []
    for i, name in enumerate(names):
        nxt = names[(i + 1) % len(names)]
        timer = draw(st.sampled_from(["t > A", "t >= abs(B) % 2", "t > 0.5", "t > C % 1.3"]))
        guard = draw(st.sampled_from(["hold == -0.0", "hold < 0.0", "hold > 0.5", "bumper"]))
        states.append(
            f"  {name}:\n"
            f"    on_enter:\n{_block({'hold': _expr(draw)}, 6)}\n"
            f"    drive:\n{_block({'linear': _expr(draw), 'angular': _expr(draw)}, 6)}\n"
            "    transitions:\n"
            f'      - {{when: "{guard}", to: {names[(i + 2) % len(names)]}}}\n'
            f'      - {{when: "{timer}", to: {nxt}}}\n'
        )
    return (
        "kind: fsm\nname: fuzz-fsm\n"
        f"constants:\n{_block(consts, 2)}\n"
        "variables:\n  hold: 2.0\n"
        "initial: S0\n"
        "states:\n" + "".join(states)
    )


@st.composite
def bt(draw) -> str:
    consts = draw(constants())
    leaves = []
    for i in range(3):
        done = draw(st.sampled_from(["t >= 0.4", "t > abs(A) % 1.5", "hold == -0.0", "t > C % 1"]))
        leaves.append(
            f"  L{i}:\n"
            f"    on_enter:\n{_block({'hold': _expr(draw)}, 6)}\n"
            f"    drive:\n{_block({'linear': _expr(draw), 'angular': _expr(draw)}, 6)}\n"
            f'    success: "{done}"\n'
        )
    seconds = draw(st.sampled_from(["0.5", "abs(A) % 2 + 0.1", "1.25", "C % 3 + 0.2"]))
    n = draw(st.integers(1, 3))
    wrap = draw(st.sampled_from(["timeout", "delay", "cooldown"]))
    tree = textwrap.dedent(
        f"""\
        tree:
          type: {draw(st.sampled_from(["sequence", "selector", "reactive_sequence"]))}
          children:
            - {{type: {wrap}, seconds: "{seconds}", child: L0}}
            - {{type: repeat, n: {n}, child: L1}}
            - {{type: retry, n: {n}, child: {{type: inverter, child: L2}}}}
        """
    )
    return (
        "kind: bt\nname: fuzz-bt\n"
        f"constants:\n{_block(consts, 2)}\n"
        "variables:\n  hold: 2.0\n"
        "leaves:\n" + "".join(leaves) + tree
    )


POWERS = """\
kind: fsm
name: powers
variables:
  b: 2.0
initial: A
states:
  A:
    drive:
      linear: "clamp((time % 1.7) ** 2 - 1 + 8 ** (time % 0.3) / 10, -1, 1)"
      angular: "clamp(2 ** (time % 1.37) - b ** (t % 1.1) + (time % 1.3 + 1) ** -1, -2, 2)"
"""


def test_powers_of_constant_operands_are_cpython_s_on_every_loop(tmp_path):
    """x ** 2.0 and 2.0 ** x, with the constant in the literal or in a variable set once:
    LLVM rewrote them (x * x, exp2), a last bit off libm's pow (CPython's) one step in a
    few hundred; the template and the literal loop disagreed with CPython and each other."""
    path = tmp_path / "powers.yaml"
    path.write_text(POWERS, encoding="utf-8")
    _same_everywhere(str(path))


# -- running them ------------------------------------------------------------------------
class Steps(Sink):
    def __init__(self) -> None:
        self.rows: list[tuple] = []

    def step(self, k, x, y, theta, v, w, bumper, active, events) -> None:
        self.rows.append((k, x, y, theta, v, w, bumper, active, tuple(events)))


def _loop_run(loop: Loop, seed: int):
    """(outcome, coverage, trace) of a run, or the error's type for a failing one."""
    try:
        out, summary, _ = loop.run(steps=STEPS, seed=seed, cell=0.05, checkpoints=(5,))
    except (ArithmeticError, ValueError) as exc:
        return type(exc).__name__
    tr_f, tr_i = loop._last[:2]
    # (bits, not values: -0.0 and 0.0 differ)
    return repr(out), summary, tr_f[: int(out[0])].view(np.int64).tolist(), tr_i.tolist()


def _same_everywhere(path: str) -> None:
    prepared = prepare(path)
    compiled = prepared.compiled(events=True)
    robot = prepared.behavior.robot
    literal = Loop(compiled, prepared.world, robot, trace=True, coverage=True, parametric=False)
    template = Loop(compiled, prepared.world, robot, trace=True, coverage=True)
    assert len(template.values) > 0
    for seed in (0, 7):
        assert _loop_run(literal, seed) == _loop_run(template, seed), seed
    duration = STEPS * prepared.behavior.dt
    for seed in (0,):
        got = []
        for engine in ("python", "fast"):
            sink = Steps()
            try:
                result = run(prepared, seed=seed, duration=duration, engine=engine, sinks=[sink])
            except Exception as exc:  # a failing run fails alike (located, on CPython)
                got.append(str(exc))
                continue
            rows = [tuple(_bits(v) for v in row) for row in sink.rows]
            got.append((result.final_pose, result.entries, result.occupancy, rows))
        assert got[0] == got[1]


def _bits(value):
    return ("f", math.copysign(1.0, value), value) if isinstance(value, float) else value


def _written(factory, text: str) -> str:
    path = factory.mktemp("fuzz") / "fuzz.yaml"
    path.write_text(text, encoding="utf-8")
    return str(path)


@FUZZ
@given(text=fsm())
def test_generated_state_machines_run_alike_on_every_loop(tmp_path_factory, text):
    _same_everywhere(_written(tmp_path_factory, text))


@FUZZ
@given(text=bt())
def test_generated_trees_run_alike_on_every_loop(tmp_path_factory, text):
    _same_everywhere(_written(tmp_path_factory, text))


def test_a_template_built_ahead_of_time_gives_cpython_s_results(tmp_path, monkeypatch):
    """The template as a C extension (numba's pycc; fn_pow's inline asm included): the
    same outcome and trace as numba's in-process loop and as CPython."""
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.delenv("ROOMBACTL_NO_AOT")
    path = tmp_path / "powers.yaml"
    linear = "(time % 1.7) ** 2 - 1 + 8 ** (time % 0.3) / 10"
    path.write_text(own_variable(POWERS, linear, 106), encoding="utf-8")  # a loop of its own
    prepared = prepare(str(path))
    compiled = prepared.compiled(events=True)
    robot = prepared.behavior.robot
    built = Loop(compiled, prepared.world, robot, trace=True, coverage=True)
    assert built.functions.ahead_of_time
    monkeypatch.setenv("ROOMBACTL_NO_AOT", "1")
    monkeypatch.setenv("ROOMBACTL_CACHE_DIR", str(tmp_path / "jit"))
    literal = Loop(compiled, prepared.world, robot, trace=True, coverage=True, parametric=False)
    assert not literal.functions.ahead_of_time
    assert _loop_run(built, 3) == _loop_run(literal, 3)
    _same_everywhere(str(path))
