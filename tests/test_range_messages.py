"""Range messages show the value given, told apart from the limit (%g printed 1000001 as
1e+06, the limit it passes), in the CLI, the API and files alike."""

from __future__ import annotations

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.limits import BEHAVIOR, Range, number_text

FSM = "behaviors/fsm.yaml"
LIMIT = "must be greater than 0 and at most 1e+06 s"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (1000001.0, "1000001"),
        (1e6 + 0.5, "1000000.5"),
        (1e6, "1e+06"),  # as short as %g where that is exact
        (1e-300, "1e-300"),
        (0.0009, "0.0009"),
        (1 / 3, "0.3333333333333333"),
        (float("inf"), "inf"),
        (float("nan"), "nan"),
        (10**400, "1.000e+400"),
    ],
)
def test_a_number_is_shown_with_the_digits_that_tell_it_apart(value, text):
    assert number_text(value) == text


def test_a_range_message_shows_the_value_given():
    assert BEHAVIOR["sim.duration"].problem(1000001.0) == f"{LIMIT}, got 1000001"
    assert Range(0.001, 1.0, "m").problem(1.0000001) == "must be from 0.001 to 1 m, got 1.0000001"


def test_cli_duration_just_past_the_limit():
    result = CliRunner().invoke(main, ["run", FSM, "--duration", "1000001"])
    assert result.exit_code == 2
    assert f"Invalid value for --duration: {LIMIT}, got 1000001\n" in result.output


def test_api_duration_just_past_the_limit():
    with pytest.raises(roombactl.UsageError) as info:
        roombactl.run(FSM, duration=1000001.0)
    assert str(info.value) == f"duration=1000001.0: {LIMIT}, got 1000001"


def test_a_files_duration_just_past_the_limit(write):
    path = write("kind: fsm\nname: a\ninitial: A\nstates: {A: {}}\nsim: {duration: 1000001}\n")
    found = [d.render() for d in roombactl.validate([path])]
    assert found == [f"{path}:5:17: sim.duration: {LIMIT}, got 1000001"]


@pytest.mark.parametrize("command", [["run"], ["plot", "-o", "x.png"], ["compare", "--seeds", "0"]])
def test_cli_cell_nan_is_a_range_message(command):
    # click's FloatRange let NaN through: "cannot convert float NaN to integer".
    args = [command[0], FSM, *command[1:], "--cell", "nan", "--duration", "1"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2
    assert result.output.splitlines()[-1] == (
        "Error: Invalid value for --cell: must be from 0.001 to 1 m, got nan"
    )


@pytest.mark.parametrize("value", ["nan", "0.001", "2e6"])
def test_cli_speed_out_of_range_is_a_range_message(value):
    # --speed nan reached the live view (click's FloatRange lets NaN through).
    args = ["run", FSM, "--live", "--speed", value, "--duration", "1"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 2 and "--speed" in result.output.splitlines()[-1]
    if value == "nan":
        assert result.output.splitlines()[-1] == (
            "Error: Invalid value for --speed: must be from 0.01 to 1e+06 times real time, got nan"
        )


def test_a_range_refuses_nan():
    assert Range(0.001, 1.0, "m").problem(float("nan")) == "must be from 0.001 to 1 m, got nan"
