"""Defects from trial 105: --coverage-at's help in compare and sweep, the did-you-mean of an
unknown constant (--set, --vary), and executor='dask' from a script without a __main__
guard."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from roombactl.cli import main

ROOT = Path(__file__).resolve().parent.parent
FSM_CONSTANTS = (
    "MOVE_FORWARD_TIME, MOVE_IN_SPIRAL_TIME, GO_BACK_TIME, FORWARD_SPEED, BACKWARD_SPEED, "
    "INITIAL_RADIUS_SPIRAL, SPIRAL_FACTOR, ANGULAR_SPEED"
)


def invoke(*args: str):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _help_line(command: str) -> str:
    """--coverage-at's help of ``command``, as one line of words."""
    text = invoke(command, "--help").output
    start = text.index("--coverage-at")
    end = text.index("\n  -", start + 1)
    return " ".join(text[start:end].split())


# -- 6: --coverage-at replaces compare's and sweep's default checkpoints ------------------


@pytest.mark.parametrize("command", ["compare", "sweep"])
def test_coverage_at_help_says_it_replaces_60_and_300(command):
    assert _help_line(command) == (
        "--coverage-at S,S,... Report coverage at these times in seconds (each from 0 to "
        "1e6) instead of the default 60,300; the run's end is always reported. E.g. 120,600."
    )


def test_coverage_at_help_of_run_and_plot_says_what_they_do():
    assert "Also report coverage at these times" in _help_line("run")
    assert "Mark the coverage at these times on the curve (--kind coverage only)" in (
        _help_line("plot")
    )


def test_compare_with_coverage_at_has_no_60_or_300_column():
    """What the help says: the given times and the end, no default checkpoint."""
    result = invoke(
        "compare", "behaviors/fsm.yaml", "--seeds", "0", "--duration", "400",
        "--coverage-at", "120", "--engine", "python", "--json",
    )  # fmt: skip
    assert result.exit_code == 0
    figures = json.loads(result.output)
    assert sorted(figures["behaviors"][0]["coverage"]) == ["120", "400"]


# -- 10: did-you-mean for a constant ------------------------------------------------------

ROOMBA = ["SPEED", "TURN_SPEED", "BACK_SPEED", "BACK_TIME", "SPIRAL_TIME"] + [
    f"C{i}" for i in range(10)
]


@pytest.mark.parametrize(
    ("name", "constants", "expected"),
    [
        # a part of the name beats a merely alike name (TURN_SPEED); many: no list
        ("FORWARD_SPEED", ROOMBA, " (did you mean 'SPEED'?)"),
        # the name a part of a constant
        ("SPEED", ["MOVE_TIME", "FORWARD_SPEED"],
         " (did you mean 'FORWARD_SPEED'? constants: MOVE_TIME, FORWARD_SPEED)"),
        ("MAX_BACK_SPEED", ROOMBA, " (did you mean 'BACK_SPEED'?)"),
        # a typo still beats a part
        ("BACK_TIEM", ["BACK", "BACK_TIME"],
         " (did you mean 'BACK_TIME'? constants: BACK, BACK_TIME)"),
        # but for case: certain, no list
        ("speed", ["SPEED", "TURN_SPEED"], " (did you mean 'SPEED'?)"),
        ("NOPE", ["A", "B"], " (constants: A, B)"),
        ("NOPE", [], " (this file has no constants)"),
    ],
)  # fmt: skip
def test_constant_hint(name, constants, expected):
    from roombactl.engine.expressions import constant_hint

    assert constant_hint(name, constants) == expected


def test_set_and_vary_suggest_speed_for_forward_speed():
    """roomba-bt's forward speed is SPEED; TURN_SPEED is only alike by edit distance."""
    expected = "FORWARD_SPEED: unknown constant (did you mean 'SPEED'?)"
    varied = invoke(
        "sweep", "behaviors/roomba-bt.yaml", "--vary", "FORWARD_SPEED=0.3,0.5", "--seeds", "0"
    )
    fixed = invoke("compare", "behaviors/roomba-bt.yaml", "--set", "FORWARD_SPEED=0.4")
    assert varied.exit_code == fixed.exit_code == 2
    assert varied.stderr.splitlines()[-1] == f"Error: behaviors/roomba-bt.yaml: --vary {expected}"
    assert fixed.stderr.splitlines()[-1] == f"Error: behaviors/roomba-bt.yaml: --set {expected}"


def test_a_guess_among_few_constants_lists_them_for_set_and_vary():
    expected = f"SPEED: unknown constant (did you mean 'FORWARD_SPEED'? constants: {FSM_CONSTANTS})"
    varied = invoke("sweep", "behaviors/fsm.yaml", "--vary", "SPEED=0.3,0.5", "--seeds", "0")
    fixed = invoke("compare", "behaviors/fsm.yaml", "--set", "SPEED=0.4")
    assert varied.stderr.splitlines()[-1] == f"Error: behaviors/fsm.yaml: --vary {expected}"
    assert fixed.stderr.splitlines()[-1] == f"Error: behaviors/fsm.yaml: --set {expected}"


# -- 9: executor='dask' from a script without `if __name__ == "__main__":` ----------------

GUARDED = 'import x\n\nif __name__ == "__main__":\n    x.run()\n'


def test_unguarded_line():
    from roombactl.sim.executors import unguarded_line

    assert unguarded_line("import x\nx.run()\n", 2)
    assert not unguarded_line(GUARDED, 4)
    assert not unguarded_line(
        GUARDED.replace('__name__ == "__main__"', "'__main__' == __name__"), 4
    )
    assert unguarded_line(GUARDED.replace("__main__", "other"), 4)
    assert not unguarded_line("def (:\n", 1)  # no claim about what does not parse


def test_dask_from_a_script_without_a_main_guard_is_one_clear_error(tmp_path):
    pytest.importorskip("distributed")
    script = tmp_path / "noguard.py"
    script.write_text(
        textwrap.dedent(
            """\
            import roombactl

            def go():
                return roombactl.sweep("behaviors/fsm.yaml", vary={"MOVE_FORWARD_TIME": "1,2"},
                                       seeds="0-1", duration=10, executor="dask", jobs=1)

            go()
            """
        ),
        encoding="utf-8",
    )
    done = subprocess.run(
        [sys.executable, str(script)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )
    assert done.returncode != 0
    assert "Nanny failed" not in done.stderr
    assert done.stderr.splitlines()[-1] == (
        "roombactl.engine.errors.UsageError: executor='dask': the LocalCluster's workers could "
        f"not start: each one imports {script} again, which calls roombactl again; put the "
        "call under if __name__ == '__main__':"
    )
