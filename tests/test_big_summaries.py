"""A run summary stays readable however big the behavior: a 5,000-state FSM once printed a
5,000-row table and a warning per state never entered (9,000 lines). The terminal shows
the busiest states and folds the never-entered warnings; --json keeps everything."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.observe.caps import NAMES as NAMED
from roombactl.sim.observe.caps import ROWS as TABLE_ROWS
from roombactl.sim.observe.summary import table_items, warning_lines


def ring(states: int, reached: int) -> str:
    """An FSM of ``states`` states of which the run enters S0..S{reached - 1} (one 0.1 s
    each, then it stays in the last; the others are never entered)."""
    lines = ["kind: fsm", f"name: ring-{states}", "initial: S0", "states:"]
    for i in range(states):
        lines += [f"  S{i}:", "    drive: {linear: 0.0}"]
        if i < reached - 1:
            lines += ["    transitions:", f"      - {{when: t > 0.1, to: S{i + 1}}}"]
    return "\n".join(lines) + "\n"


def item(name: str, time: float) -> dict:
    return {"name": name, "entries": 1, "time": time, "share": time / 100}


def test_a_table_of_up_to_table_rows_lists_every_state_in_order():
    items = [item(f"S{i}", 1.0 + i % 3) for i in range(TABLE_ROWS)]
    assert table_items(items) == items


def test_past_table_rows_the_busiest_are_listed_in_file_order_and_the_rest_summed():
    times = [float((i * 37) % 101) for i in range(TABLE_ROWS + 7)]
    items = [item(f"S{i}", t) for i, t in enumerate(times)]
    rows = table_items(items)
    listed, rest = rows[:-1], rows[-1]
    busiest = sorted(range(len(times)), key=lambda i: -times[i])[:TABLE_ROWS]
    assert [r["name"] for r in listed] == [f"S{i}" for i in sorted(busiest)]
    assert rest["rest"] and rest["name"] == "… 7 more (--json lists all)"
    others = [t for i, t in enumerate(times) if i not in busiest]
    assert rest["time"] == sum(others) and rest["entries"] == 7


def never(name: str) -> dict:
    return {"check": "never-entered", "message": f"never entered: state {name} (in 9 s)",
            "name": name, "start": 0.0, "end": 9.0}  # fmt: skip


def test_a_few_never_entered_states_are_each_named_on_their_own_line():
    stuck = {"check": "stuck", "message": "stuck in A: bumper pressed for 2.00 s"}
    found = [stuck] + [never(f"S{i}") for i in range(NAMED)]
    assert warning_lines(found, "states") == [(d["check"], d["message"]) for d in found]


def test_many_never_entered_states_fold_into_one_line_after_the_other_faults():
    stuck = {"check": "stuck", "message": "stuck in A: bumper pressed for 2.00 s"}
    found = [never(f"S{i}") for i in range(NAMED + 3)] + [stuck]
    names = ", ".join(f"S{i}" for i in range(NAMED))
    assert warning_lines(found, "states") == [
        ("stuck", stuck["message"]),
        ("never-entered", f"never entered: {NAMED + 3} states (in 9 s): {names} and 3 more"),
    ]


def test_run_prints_a_short_summary_of_a_big_fsm_and_json_keeps_every_state(tmp_path):
    path = tmp_path / "ring.yaml"
    path.write_text(ring(300, 40))
    args = ["run", str(path), "--duration", "10", "--engine", "python", "--no-coverage"]
    out = CliRunner().invoke(main, args)
    assert out.exit_code == 0, out.output
    lines = out.stdout.splitlines()
    assert len(lines) < TABLE_ROWS + 25
    assert "… 280 more (--json lists all)" in out.stdout
    assert [line for line in lines if "never entered" in line] == [
        "⚠ never entered: 260 states (in 10 s): "
        + ", ".join(f"S{i}" for i in range(40, 40 + NAMED))
        + f" and {260 - NAMED} more"
    ]
    data = json.loads(CliRunner().invoke(main, [*args, "--json"]).stdout)
    assert len(data["states"]) == 300
    assert sum(d["check"] == "never-entered" for d in data["diagnostics"]) == 260
    assert {d["name"] for d in data["diagnostics"] if d["check"] == "never-entered"} == {
        f"S{i}" for i in range(40, 300)
    }


def test_busiest_ranks_heaviest_first_ties_to_the_earlier_and_keeps_the_rest_in_order():
    from roombactl.sim.observe.caps import busiest, names_line

    items = [("a", 1.0), ("b", 3.0), ("c", 2.0), ("d", 3.0), ("e", 0.5)]
    weight = lambda item: item[1]  # noqa: E731
    assert busiest(items, weight, 5) == (items, [])
    assert busiest(items, weight, 3, in_order=False) == (
        [("b", 3.0), ("d", 3.0), ("c", 2.0)],
        [("a", 1.0), ("e", 0.5)],
    )
    assert busiest(items, weight, 3)[0] == [("b", 3.0), ("c", 2.0), ("d", 3.0)]
    names = [f"n{i}" for i in range(NAMED + 2)]
    assert names_line(names) == ", ".join(names[:NAMED]) + " and 2 more"
    assert names_line(names[:NAMED]) == ", ".join(names[:NAMED])


def test_the_docs_give_the_limits_the_code_has():
    text = " ".join(Path("docs/checks.md").read_text(encoding="utf-8").split())
    assert f"more than {NAMED} never-entered states or leaves fold into one line" in text
    assert f"naming the first {NAMED}, and a summary lists at most the {TABLE_ROWS}" in text
    assert f"at most {TABLE_ROWS} time shares and {NAMED} never-entered names" in text
