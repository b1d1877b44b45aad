"""A run shorter than one step is refused everywhere, with one message: files, --duration,
the API's duration= (half a step and more was rounded to one step and ran, while the
message and format.md said 'shorter than one step' was refused). A run stays
round(duration / dt) steps."""

from __future__ import annotations

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine.limits import short_run_problem

FSM = "behaviors/fsm.yaml"  # dt 1/60
SHORT = "s is shorter than one step (dt = 0.0166667 s)"


@pytest.mark.parametrize("duration", ["0.0083", "0.0084", "0.016", "0.0166666"])
def test_cli_refuses_a_duration_under_one_step(duration):
    result = CliRunner().invoke(main, ["run", FSM, "--duration", duration, "--no-coverage"])
    assert result.exit_code == 2
    assert result.output.splitlines()[-1] == (
        f"Error: Invalid value for --duration: {duration} {SHORT}"
    )


def test_api_refuses_a_duration_under_one_step():
    with pytest.raises(roombactl.UsageError) as info:
        roombactl.run(FSM, duration=0.016, coverage=False)
    assert str(info.value) == f"duration=0.016: 0.016 {SHORT}"


def test_a_file_under_one_step_is_refused_at_its_duration(write):
    path = write("kind: fsm\nname: a\ninitial: A\nstates: {A: {}}\nsim: {duration: 0.016}\n")
    found = [d.render() for d in roombactl.validate([path])]
    assert found == [f"{path}:5:17: sim.duration: 0.016 {SHORT}"]


@pytest.mark.parametrize(
    ("duration", "steps"), [(1 / 60, 1), (0.02, 1), (0.03, 2), (600.0, 36000), (0.1, 6)]
)
def test_one_step_and_more_run_round_duration_over_dt_steps(duration, steps):
    assert short_run_problem(duration, 1 / 60) == ""
    if duration < 1:
        assert roombactl.run(FSM, duration=duration, coverage=False).steps == steps
    else:
        assert round(duration * 60) == steps


def test_float_noise_is_no_short_run():
    assert short_run_problem(0.3, 0.1 + 0.2) == ""  # 0.30000000000000004
    assert short_run_problem(0.1, 0.1) == ""
