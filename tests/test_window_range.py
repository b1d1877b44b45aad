"""--window's END has --duration's range, with --duration given or not, in the CLI and
the API's window= (0:1e7 and 0:inf were accepted); an END left out is the run's end."""

from __future__ import annotations

import math

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.observe.plot import parse_window, window_problem

FSM = "behaviors/fsm.yaml"
RANGE = "END must be greater than 0 and at most 1e+06 s"


@pytest.mark.parametrize(
    ("window", "message"),
    [
        ("0:1e7", f"{RANGE}, got 1e+07"),
        ("0:1000001", f"{RANGE}, got 1000001"),
        (
            "0:inf",
            "END must be a finite number of seconds, got inf; leave END out for the run's end",
        ),
    ],
)
@pytest.mark.parametrize("duration", [[], ["--duration", "10"]])
def test_cli_window_end_out_of_range(tmp_path, window, message, duration):
    out = str(tmp_path / "w.png")
    result = CliRunner().invoke(main, ["plot", FSM, *duration, "--window", window, "-o", out])
    assert result.exit_code == 2
    assert result.output.splitlines()[-1] == f"Error: Invalid value for --window: {message}"


def test_the_window_rule():
    assert window_problem(0, 1e7) == f"{RANGE}, got 1e+07"
    assert window_problem(0, 1e6) == window_problem(0, math.inf) == ""
    assert parse_window("3:") == (3.0, math.inf) and parse_window(":1e6") == (0.0, 1e6)


def test_api_window_end_out_of_range():
    with pytest.raises(roombactl.UsageError) as info:
        roombactl.plot(FSM, duration=10, window=(0, 1e7))
    assert str(info.value) == f"window=(0, 10000000.0): {RANGE}, got 1e+07"
