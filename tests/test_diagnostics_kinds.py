"""never-entered calls each item what it is (trial 72, #9): in a behavior that mixes
FSMs and trees, an FSM's state (a machine leaf's too) is a ``state`` and a tree's leaf
(a state's tree's too) a ``leaf``, in ``run``'s and ``trace``'s output, --json and the
API, on both engines."""

from __future__ import annotations

import importlib.util
import json

import pytest
import roombactl
from click.testing import CliRunner
from composed_files import write_composed  # tests/ is on sys.path
from roombactl.cli import main

NEVER = [
    "never entered: state Session/Pause (in 20.0167 s)",
    "never entered: leaf Session/Cleaning/clean/escape/GoBack (in 20.0167 s)",
    "never entered: leaf Session/Cleaning/clean/escape/Rotate (in 20.0167 s)",
    "never entered: state Session/Cleaning/clean/work/spot/Fail (in 20.0167 s)",
]
ENGINES = ["python"] + (["fast"] if importlib.util.find_spec("numba") else [])


@pytest.fixture
def composed(tmp_path, monkeypatch):
    write_composed(tmp_path)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def never_entered(diagnostics: list[dict]) -> list[str]:
    return [d["message"] for d in diagnostics if d["check"] == "never-entered"]


@pytest.mark.parametrize("engine", ENGINES)
def test_the_api_names_states_and_leaves(composed, engine):
    result = roombactl.run("main.yaml", duration=30, diagnostics=True, engine=engine)
    assert never_entered(result.extras["diagnostics"]) == NEVER


def test_run_json_and_trace_name_states_and_leaves(composed):
    runner = CliRunner()
    ran = runner.invoke(main, ["run", "main.yaml", "--duration", "30", "--json"])
    assert never_entered(json.loads(ran.stdout)["diagnostics"]) == NEVER
    traced = runner.invoke(main, ["trace", "main.yaml", "--duration", "30"])
    assert [line for line in traced.output.splitlines() if "never entered" in line] == [
        f"⚠ {message}" for message in NEVER
    ]
    csv = runner.invoke(main, ["trace", "main.yaml", "--duration", "30", "--format", "csv"])
    assert (
        "parts/escape.yaml:21:14: warning: tree.children[0]: never entered: leaf "
        "Session/Cleaning/clean/escape/GoBack (in 20.0167 s) [never-entered] (included from "
        "parts/clean.yaml:15:17, from main.yaml:13:25)"
    ) in csv.stderr.splitlines()


def test_a_machine_leafs_states_are_states_in_a_tree(write):
    write(
        "kind: fsm\nname: m\ninitial: A\nstates:\n  A: {drive: {linear: 0.1}}\n  B: {}\n",
        "m.yaml",
    )
    tree = write("kind: bt\nname: t\ntree: {fsm: m.yaml, name: lab}\n", "t.yaml")
    result = roombactl.run(tree, duration=1, diagnostics=True)
    assert never_entered(result.extras["diagnostics"]) == ["never entered: state lab/B (in 1 s)"]


def test_a_specs_no_faults_names_states_and_leaves(composed):
    """roombactl test's no_faults: [never-entered] words its failures as run does."""
    (composed / "nf.spec.yaml").write_text(
        "behavior: main.yaml\nseeds: [0]\nduration: 30\nexpect:\n  - no_faults: [never-entered]\n"
    )
    report = roombactl.test("nf.spec.yaml").to_json()
    text = json.dumps(report)
    assert "never entered: leaf Session/Cleaning/clean/escape/GoBack" in text
    assert "never entered: state Session/Cleaning/clean/escape/GoBack" not in text
