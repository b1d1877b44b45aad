"""The API's sweep, graph, test and compile give what the commands print: each is
compared with the command's own output (its --json parsed, or its text)."""

from __future__ import annotations

import json

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main

FSM = "behaviors/fsm.yaml"
BT = "behaviors/bt.yaml"
FAILING_SPEC = "tests/fixtures/bt_all_sequences.spec.yaml"  # fails on purpose, runs in ~1 s


def cli(*args: str, code: int = 0) -> str:
    result = CliRunner().invoke(main, list(args))
    assert result.exit_code == code, result.output
    return result.stdout


def api_error(call, *args, **options) -> str:
    with pytest.raises(roombactl.UsageError) as raised:
        call(*args, **options)
    return str(raised.value)


def test_the_commands_are_in_the_api():
    for name in ("sweep", "graph", "test", "compile", "Sweep", "Graph", "TestReport"):
        assert name in roombactl.__all__
        assert getattr(roombactl, name) is not None


# -- sweep ----------------------------------------------------------------------------------


def test_sweep_gives_the_figures_of_sweep_json():
    """Compared as text: as dicts, the API's "duration": 20 equalled the command's 20.0 (and
    "cell": 1 its 1.0), which json.dumps writes differently. The numbers are given as ints."""
    found = roombactl.sweep(
        FSM, vary={"MOVE_FORWARD_TIME": "1:3:2", "GO_BACK_TIME": [0.5, 1]},
        seeds="0-1", duration=20, overrides={"FORWARD_SPEED": 0.4}, cell=1, checkpoints=[10],
    )  # fmt: skip
    args = ["sweep", FSM, "--vary", "MOVE_FORWARD_TIME=1:3:2", "--vary", "GO_BACK_TIME=0.5,1",
            "--set", "FORWARD_SPEED=0.4", "--seeds", "0-1", "--duration", "20", "--cell", "1",
            "--coverage-at", "10", "--json", "-j", "1"]  # fmt: skip
    text = cli(*args)
    assert json.dumps(found.to_json(), indent=2) + "\n" == text
    want = json.loads(text)
    assert '"duration": 20.0,' in text and '"cell": 1.0,' in text
    assert [p.to_json() for p in found.points] == want["points"]
    assert [p.values for p in found.points] == [
        {"MOVE_FORWARD_TIME": 1.0, "GO_BACK_TIME": 0.5},
        {"MOVE_FORWARD_TIME": 1.0, "GO_BACK_TIME": 1.0},
        {"MOVE_FORWARD_TIME": 3.0, "GO_BACK_TIME": 0.5},
        {"MOVE_FORWARD_TIME": 3.0, "GO_BACK_TIME": 1.0},
    ]
    assert found.best == want["best"] and found.points[found.best].best
    assert repr(found) == (
        "<Sweep of roomba-lab-fsm over MOVE_FORWARD_TIME, GO_BACK_TIME: 4 points x 2 seeds, "
        f"20 s each, best {want['best']}>"
    )


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"vary": {"NOPE": "1:2:2"}}, "vary['NOPE']: unknown constant (constants: "),
        ({"vary": {"GO_BACK_TIME": "1:2:0"}},
         "vary['GO_BACK_TIME']='1:2:0': COUNT must be between 1 and 1000, got 0"),
        ({"vary": {"GO_BACK_TIME": [1, 1]}},
         "vary['GO_BACK_TIME']=[1, 1]: value '1' given twice in '1,1'"),
        ({"vary": {}}, "vary={}: give the constants to vary, e.g. {'NAME': '1:5:5'}"),
        ({"overrides": {"GO_BACK_TIME": 1}}, "vary['GO_BACK_TIME']: overrides also fixes it"),
        ({"executor": "ray"}, "executor='ray': unknown executor; choose from local, dask"),
        ({"jobs": 300}, "jobs=300: must be from 1 to 256, got 300"),
        ({"chunk": 0}, "chunk=0: must be from 1 to 100000, got 0"),
        ({"cell": 2}, "cell=2: must be from 0.001 to 1 m, got 2"),
        ({"seeds": "9-1"}, "seeds='9-1': bad seed range '9-1': need 0 <= first <= last"),
    ],
)  # fmt: skip
def test_sweep_names_a_bad_parameter(options, message):
    given = {"vary": {"GO_BACK_TIME": "1:2:2"}, "seeds": "0", "duration": 1, **options}
    assert api_error(roombactl.sweep, FSM, **given).startswith(message)


# An address is checked as --address is, and named as the parameter.
ADDRESS_CASES = [
    ({"address": "tcp://127.0.0.1:8786"}, "address='tcp://127.0.0.1:8786': is for executor='dask'"),
    ({"executor": "dask", "address": "127.0.0.1:8786"},
     "address='127.0.0.1:8786': must look like tcp://HOST:PORT"),
    ({"executor": "dask", "address": "tcp://h:0"}, "address='tcp://h:0': the port must be 1-65535"),
]  # fmt: skip


@pytest.mark.parametrize(("options", "message"), ADDRESS_CASES)
def test_sweep_names_a_bad_address(options, message):
    """It said --address, an option a Python caller never gave."""
    given = {"vary": {"GO_BACK_TIME": "1:2:2"}, "seeds": "0", "duration": 1, **options}
    assert api_error(roombactl.sweep, FSM, **given) == message


def test_the_cli_still_names_vary():
    result = CliRunner().invoke(main, ["sweep", FSM, "--vary", "GO_BACK_TIME=1,2",
                                       "--set", "GO_BACK_TIME=1"])  # fmt: skip
    assert result.exit_code == 2
    assert f"Error: {FSM}: --vary GO_BACK_TIME: --set also fixes it" in result.output


# -- graph ----------------------------------------------------------------------------------


@pytest.mark.parametrize("fmt", ["mermaid", "dot", "text", "btcpp"])
def test_graph_is_the_text_graph_prints(fmt):
    drawn = roombactl.graph(BT, format=fmt)
    assert drawn.text == str(drawn) == cli("graph", BT, "--format", fmt)
    assert drawn.format == fmt and drawn.warnings == []


def test_graph_names_its_format():
    assert api_error(roombactl.graph, FSM, format="svg") == (
        "format='svg': unknown format; choose from mermaid, dot, text, btcpp"
    )
    assert api_error(roombactl.graph, FSM, format="btcpp") == (
        f"format='btcpp': writes behavior trees (kind: bt); {FSM} is an fsm"
    )
    with pytest.raises(roombactl.BehaviorFileError):
        roombactl.graph("tests/fixtures/broken_fsm.yaml")


# -- compile --------------------------------------------------------------------------------


def test_compile_is_the_loop_compile_prints():
    source = roombactl.compile(BT, world="apartment", overrides={"FORWARD_SPEED": 0.3})
    assert source == cli("compile", BT, "--world", "apartment", "--set", "FORWARD_SPEED=0.3")
    assert source.startswith(f"# Generated by roombactl from {BT} (bt 'roomba-lab-bt') for ")
    assert api_error(roombactl.compile, BT, world="nowhere").startswith("world='nowhere': ")


# -- test -----------------------------------------------------------------------------------


def test_test_gives_the_report_of_test_json(tmp_path):
    out = tmp_path / "api.xml"
    report = roombactl.test(FAILING_SPEC, jobs=1, junit=out)
    want = json.loads(cli("test", FAILING_SPEC, "--json", "-j", "1", code=1))
    assert report.to_json() == want
    assert not report.passed and (want["passed"], want["failed"]) == (0, 2)
    assert [v.exp.name for v in report.verdicts] == [
        "GoBack follows every bump",
        "never stuck against a wall",
    ]
    assert repr(report) == "<TestReport: 0 of 2 expectations held>"
    cli_xml = tmp_path / "cli.xml"
    cli("test", FAILING_SPEC, "-j", "1", "--junit", str(cli_xml), code=1)
    assert out.read_text(encoding="utf-8") == cli_xml.read_text(encoding="utf-8")
    assert report.junit() == cli_xml.read_text(encoding="utf-8")


def test_what_test_returns_reads_as_its_figures():
    """A verdict's repr was its dataclass dump: the whole spec, each expectation with its
    compiled expressions, every seed's outcome (2,600 characters for this one)."""
    report = roombactl.test(FAILING_SPEC, jobs=1, coverage=True)
    first = "first failure: seed 0 at t = 70.017 s"
    assert [repr(v) for v in report.verdicts] == [
        f"<Verdict 'GoBack follows every bump' failed: held on 0/4 seeds ({first})>",
        f"<Verdict 'never stuck against a wall' failed: held on 0/4 seeds ({first})>",
    ]
    verdict = report.verdicts[0]
    assert repr(verdict.spec) == (
        f"<Spec {FAILING_SPEC} on roomba-lab-bt-all-sequences (bt, "
        "tests/fixtures/bt_all_sequences.yaml): 2 expectations>"
    )
    assert repr(verdict.exp) == "<Expectation 0 'GoBack follows every bump' (after), line 8>"
    assert repr(report.coverage) == (
        "[<BehaviorCoverage of tests/fixtures/bt_all_sequences.yaml: 10 of 10 items "
        "exercised over 4 runs>]"
    )


def test_test_names_its_paths_and_jobs(tmp_path):
    assert api_error(roombactl.test, "-") == (
        "paths[0]='-': test reads spec and behavior files, not standard input: give a path"
    )
    assert api_error(roombactl.test, [str(tmp_path)]) == (
        f"paths=[{str(tmp_path)!r}]: no specs found under {tmp_path} (*.spec.yaml files, or "
        "behavior files with an expect: block)"
    )
    assert api_error(roombactl.test, FAILING_SPEC, jobs=0) == "jobs=0: must be from 1 to 256, got 0"
    assert api_error(roombactl.test, [42]) == (
        "paths[0]=42: expected a path (str or pathlib.Path), got int"
    )


# -- what compare returns reads as what it holds ---------------------------------------------


def test_compare_takes_the_executor_options_of_the_command():
    """compare() had no executor=, address= or chunk=, which the command and sweep() have;
    the figures are the same whatever they are."""
    given = {"seeds": "0-3", "duration": 10}
    default = json.dumps(roombactl.compare([FSM, BT], **given).to_json())
    for executor in (
        {"executor": "local", "chunk": 1},
        {"executor": "local", "jobs": 2, "chunk": 3},
    ):
        assert json.dumps(roombactl.compare([FSM, BT], **given, **executor).to_json()) == default


@pytest.mark.parametrize(
    ("options", "message"),
    [({"executor": "ray"}, "executor='ray': unknown executor; choose from local, dask"),
     ({"chunk": 0}, "chunk=0: must be from 1 to 100000, got 0"),
     *ADDRESS_CASES],
)  # fmt: skip
def test_compare_names_a_bad_executor_option(options, message):
    assert api_error(roombactl.compare, FSM, seeds="0", duration=1, **options) == message


def test_a_stat_reads_as_its_figures():
    from roombactl.sim.compare import Stat

    stat = Stat()
    assert repr(stat) == "Stat(n=0)"
    for x in (1, 2, 4):
        stat.add(x)
    assert repr(stat) == f"Stat(mean={round(7 / 3, 4)!r}, min=1, max=4, n=3)"


def test_a_comparisons_rows_read_as_their_figures():
    """rows[0].bumps printed as <roombactl.sim.compare.Stat object at 0x...>."""
    row = roombactl.compare(FSM, seeds="0-1", duration=20).rows[0]
    b = row.bumps.to_json()
    assert repr(row.bumps) == f"Stat(mean={b['mean']!r}, min={b['min']!r}, max={b['max']!r}, n=2)"
    assert repr(row.checkpoints) == "{'20': " + repr(row.checkpoints["20"]) + "}"
    assert repr(row.shares["MoveForward"]).startswith("_Sum(total=")
    assert repr(row.curve) == "Curve(runs=2, seconds=21)"
    assert " object at 0x" not in repr(row)
