"""Fuzzing: hostile variants of the shipped behaviors and worlds never break the promise.

Each case mutates a shipped file (line edits, scalar swaps, extreme numbers, unicode,
shape changes, truncation) and checks that ``roombactl validate`` ends with exit code 0,
1 or 2 and no traceback, that every line it prints is one printable located diagnostic
(or ``FILE: ok``), and that a file that validates also runs 5 simulated seconds cleanly:
to the end, or to one located run-time error.

A few hundred cases run by default (derandomized, so CI is reproducible); ``pytest
--slow tests/test_fuzz.py`` runs 10,000 random ones.
"""

from __future__ import annotations

import itertools
import re
import signal
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from roombactl.cli import main
from roombactl.engine.errors import BehaviorFileError, SimulationError
from roombactl.sim import api
from roombactl.sim import world as world_module

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted([*(ROOT / "behaviors").glob("*.yaml"), *(ROOT / "sim" / "worlds").glob("*.yaml")])
TEXTS = {path.name: path.read_text(encoding="utf-8") for path in SOURCES}
FAST_EXAMPLES, SLOW_EXAMPLES = 300, 10_000
RUN_SECONDS = 5.0
WATCHDOG_SECONDS = 60  # a case that takes longer than this hangs: fail it

# Values an adversary puts where a scalar was (the families of issue 14).
HOSTILE = [
    "1e308",
    "-1e308",
    "1e-300",
    "5e-324",
    "0",
    "-0.0",
    "1e6",
    "1e300",
    "1e307",
    "nan",
    ".inf",
    "-.inf",
    "9" * 400,
    "0x10",
    "1_0",
    "017",
    "1:30",
    "'(-8) ** 0.5'",
    "'(x - 10) ** 0.5'",
    "'(time - 1) ** 0.5'",
    "'9**9**9'",
    "'1 / (t - t)'",
    "'exp(1000 * t)'",
    "ｂｕｍｐｅｒ",
    "'ｂｕｍｐｅｒ'",
    '"a\\nb"',
    '"\\e[31mred"',
    '"\\u202e"',
    '"\\x07"',
    "é",
    "[]",
    "{}",
    "[fsm]",
    "[bumper, 5]",
    "null",
    "~",
    "!foo 1",
    "!!bool maybe",
    "!!timestamp abc",
    "!!int x1",
    "!!float '1.5.2'",
    "!!binary '%%'",
    "!!python/name:os.system ''",
    "'__import__(\"os\")'",
    "'x.__class__'",
    "'[i for i in (1,)]'",
    "'(lambda: 1)()'",
    "'f\"{1}\"'",
    "'(y := 1)'",
    "true",
    "yes",
    "-1",
    "3",
    "1e-9",
    "'(' * 50",
    "'" + "(" * 100 + "1" + ")" * 100 + "'",
]
LOCATED = re.compile(r"^(?P<file>.+?):(?P<line>\d+):(?P<col>\d+): \S")
SCALAR = re.compile(r"(?<=: )[^\s{}\[\],#][^,{}\[\]#]*|(?<=- )[^\s{}\[\],#][^,{}\[\]#]*")


@st.composite
def mutated(draw) -> tuple[str, str]:
    """(source name, mutated text)."""
    name = draw(st.sampled_from(sorted(TEXTS)))
    lines = TEXTS[name].splitlines()
    for _ in range(draw(st.integers(1, 3))):
        if not lines:
            break
        op = draw(
            st.sampled_from(["scalar", "scalar", "swap", "delete", "duplicate", "indent", "char"])
        )
        i = draw(st.integers(0, len(lines) - 1))
        if op == "scalar":
            spots = [(k, m) for k, line in enumerate(lines) for m in SCALAR.finditer(line)]
            if spots:
                k, match = draw(st.sampled_from(spots))
                others = [m.group(0) for _, m in spots]
                value = draw(st.sampled_from(HOSTILE) | st.sampled_from(others))
                line = lines[k]
                lines[k] = line[: match.start()] + value + line[match.end() :]
        elif op == "swap":
            j = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "indent":
            lines[i] = draw(st.sampled_from(["  ", " ", "\t", ""])) + lines[i].lstrip()
        else:
            char = draw(st.sampled_from(list("\x00\x07\x1b\u202e\u2028\ufeff:-[]{}&*!|>'\"#%@`")))
            at = draw(st.integers(0, len(lines[i])))
            lines[i] = lines[i][:at] + char + lines[i][at:]
    text = "\n".join(lines) + "\n"
    if draw(st.integers(0, 9)) == 0:  # truncation, anywhere
        text = text[: draw(st.integers(0, len(text)))]
    return name, text


class _Hang(Exception):
    pass


def _alarm(signum, frame):
    # Raised inside a gc or weakref callback (hypothesis times garbage collection with
    # one), the exception is only "ignored": ask again in a second, until it lands.
    signal.alarm(1)
    raise _Hang("the case did not finish: a hang")


def check_case(path: Path, source: str) -> None:
    result = CliRunner().invoke(main, ["validate", str(path)])
    assert result.exception is None or isinstance(result.exception, SystemExit), (
        result.output + repr(result.exception)
    )
    assert result.exit_code in (0, 1, 2), result.output
    if result.exit_code != 2:
        for line in result.output.splitlines():
            assert line.isprintable(), repr(line)
            if line in (f"{path}: ok",) or re.fullmatch(
                rf"{re.escape(str(path))}: ok \(\d+ warnings?\)", line
            ):
                continue
            found = LOCATED.match(line)
            assert found and found["file"] == str(path), repr(line)
    if result.exit_code != 0:
        return
    if source in ("lab.yaml", "furnished-lab.yaml", "apartment.yaml"):
        target, world = str(ROOT / "behaviors" / "roomba-bt.yaml"), str(path)
    else:
        target, world = str(path), None
    try:
        run = api.run(target, world=world, duration=RUN_SECONDS, coverage=True)
    except SimulationError as exc:  # one located run-time error is a clean end
        message = str(exc)
        assert "\n" not in message and message.isprintable() and LOCATED.match(message), message
        return
    except BehaviorFileError as exc:  # e.g. the robot does not fit this mutated world
        assert world is not None, str(exc)
        return
    assert run.steps == round(RUN_SECONDS / run.dt)


def test_fuzzed_shipped_files(tmp_path, request):
    slow = request.config.getoption("--slow")
    counter = itertools.count()

    @settings(
        max_examples=SLOW_EXAMPLES if slow else FAST_EXAMPLES,
        deadline=None,
        derandomize=not slow,
        database=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(case=mutated())
    def fuzz(case: tuple[str, str]) -> None:
        source, text = case
        path = tmp_path / f"case{next(counter)}-{source}"
        path.write_text(text, encoding="utf-8", errors="surrogatepass")
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.alarm(WATCHDOG_SECONDS)
        try:
            check_case(path, source)
        finally:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
            world_module._FILES.clear()  # every case is a new world file: keep memory flat
            path.unlink()

    fuzz()


@pytest.mark.parametrize("name", sorted(TEXTS))
def test_unmutated_sources_pass_the_case_check(tmp_path, name):
    """The check itself accepts every shipped file as it is (so failures are the mutation's)."""
    path = tmp_path / name
    path.write_text(TEXTS[name], encoding="utf-8")
    check_case(path, name)
