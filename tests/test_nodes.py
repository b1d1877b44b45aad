"""The tree nodes, tick for tick, against the plain reference interpreter of
tests/bt_reference.py: hand-written cases for each new node (halting and same-tick
progression included), then random trees over every kind."""

from __future__ import annotations

import random

import bt_reference as ref
import pytest
import yaml
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.runtime import Controller
from roombactl.engine.validate import validate_text

DT = 0.1


class _Robot:
    bumper, x, y, theta = False, 0.0, 0.0, 0.0
    v = 0.0

    def set_velocity(self, linear, angular):
        self.v = linear


def engine_run(tree: dict, steps: int, variables: dict | None = None):
    """(root status, last leaf ticked, command) after each tick of the compiled tree."""
    doc = {"kind": "bt", "name": "t", "sim": {"dt": DT}, "tree": tree}
    if variables:
        doc["variables"] = variables
    behavior = validate_text(yaml.safe_dump(doc, sort_keys=False))
    controller, robot = Controller(behavior), _Robot()
    out = []
    for k in range(steps):
        active = controller.tick(robot, k * DT)
        out.append((controller.status, active.rsplit("/", 1)[-1], robot.v))
    return out


# -- scripted leaves, written once for both sides ---------------------------------------------


def action(name, runs, outcome, drive=None, exit_drive=None, halt_drive=None):
    """An action that runs ``runs`` ticks, then returns ``outcome``."""
    key = "success" if outcome == ref.SUCCESS else "failure"
    spec: dict = {"type": "action", "name": name, key: f"t > {(runs - 0.5) * DT!r}"}
    if drive is not None:
        spec["drive"] = {"linear": drive}
    if exit_drive is not None:
        spec["on_exit"] = {"drive": {"linear": exit_drive}}
    if halt_drive is not None:
        spec["on_halt"] = {"drive": {"linear": halt_drive}}
    return spec, ref.Action(name, runs, outcome, drive, exit_drive, halt_drive)


def condition(name, true_at):
    ticks = sorted(true_at)
    text = " or ".join(f"(time > {(k - 0.5) * DT!r} and time < {(k + 0.5) * DT!r})" for k in ticks)
    return {"type": "condition", "name": name, "when": text or "false"}, ref.Condition(
        name, set(ticks)
    )


def composite(kind, name, pairs, **params):
    specs, refs = zip(*pairs, strict=True)
    spec = {"type": kind, "name": name, "children": list(specs), **params}
    classes = {
        "sequence": ref.Sequence,
        "selector": ref.Selector,
        "reactive_sequence": ref.ReactiveSequence,
        "reactive_selector": ref.ReactiveSelector,
    }
    if kind == "parallel":
        policy = params.get("policy", "all")
        successes = {"all": None, "one": 1}.get(policy) if isinstance(policy, str) else None
        if isinstance(policy, dict):
            successes = policy["successes"]
        node = ref.Parallel(name, list(refs), successes, params.get("failures", 1))
    else:
        node = classes[kind](name, list(refs))
    return spec, node


def decorator(kind, pair, **params):
    spec, child = pair
    out = {"type": kind, "child": spec, **params}
    node = {
        "inverter": lambda: ref.Inverter(child),
        "force_success": lambda: ref.ForceSuccess(child),
        "force_failure": lambda: ref.ForceFailure(child),
        "repeat": lambda: ref.Repeat(child, params.get("n", 1)),
        "retry": lambda: ref.Retry(child, params.get("n", 1)),
        "timeout": lambda: ref.Timeout(child, params.get("seconds", 1), DT),
        "delay": lambda: ref.Delay(child, params.get("seconds", 1), DT),
        "cooldown": lambda: ref.Cooldown(child, params.get("seconds", 1)),
        "run_once": lambda: ref.RunOnce(child),
    }[kind]()
    return out, node


def same(pair, steps=30):
    spec, node = pair
    got = engine_run(spec, steps)
    want = ref.run(node, steps, DT)
    assert got == want
    return got


S, F, R = ref.SUCCESS, ref.FAILURE, ref.RUNNING


# -- parallel ---------------------------------------------------------------------------------


def test_parallel_all_waits_for_every_child_and_does_not_retick_finished_ones():
    pair = composite(
        "parallel", "p", [action("A", 1, S, drive=1), action("B", 3, S), action("C", 0, S)]
    )
    got = same(pair, 6)
    # C succeeds at once and is not ticked again; A after 1 tick; B after 3: SUCCESS on the
    # 4th tick, and the 5th starts afresh.
    assert [g[0] for g in got] == [R, R, R, S, R, R]
    assert [g[1] for g in got] == ["C", "B", "B", "B", "C", "B"]


def test_parallel_first_failure_halts_the_running_children_the_same_tick():
    pair = composite(
        "parallel",
        "p",
        [action("A", 9, S, drive=1, halt_drive=-5), action("B", 2, F)],
    )
    got = same(pair, 5)
    assert [g[0] for g in got] == [R, R, F, R, R]
    assert got[2][2] == -5  # A's on_halt ran on the tick B failed
    assert got[3][2] == 1  # and A was entered afresh on the next


def test_parallel_one_succeeds_at_the_first_success():
    pair = composite("parallel", "p", [action("A", 4, S, drive=2), action("B", 1, S)], policy="one")
    assert [g[0] for g in same(pair, 4)] == [R, S, R, S]


def test_parallel_success_count_and_failure_threshold():
    kids = [action("A", 1, F), action("B", 2, S), action("C", 3, S), action("D", 5, S, drive=1)]
    pair = composite("parallel", "p", kids, policy={"successes": 2}, failures=2)
    assert [g[0] for g in same(pair, 8)][:3] == [R, R, R]
    assert same(pair, 8)[3][0] == S  # B and C: two successes on the 4th tick


def test_parallel_fails_when_the_threshold_can_no_longer_be_met():
    kids = [action("A", 0, F), action("B", 1, S, drive=1)]
    pair = composite("parallel", "p", kids, failures=2)  # policy all needs both
    assert [g[0] for g in same(pair, 2)] == [F, F]


def test_parallel_allows_one_driver_only():
    tree = {
        "type": "parallel",
        "name": "p",
        "children": [
            {"type": "action", "name": "A", "drive": {"linear": 1}},
            {"type": "condition", "name": "C", "when": "bumper"},
            {
                "type": "sequence",
                "children": [{"type": "action", "name": "B", "on_exit": {"drive": {"angular": 1}}}],
            },
        ],
    }
    doc = {"kind": "bt", "name": "t", "tree": tree}
    with pytest.raises(BehaviorFileError) as exc:
        validate_text(yaml.safe_dump(doc, sort_keys=False), "p.yaml")
    (diag,) = exc.value.diagnostics
    assert diag.path == "tree.children[2]"
    assert "sequence3 drives, and so does A before it" in diag.message


def test_parallel_success_count_is_at_most_the_children():
    doc = {
        "kind": "bt",
        "name": "t",
        "tree": {"type": "parallel", "policy": {"successes": 3}, "children": ["A", "B"]},
        "leaves": {"A": {"success": "true"}, "B": {"success": "true"}},
    }
    with pytest.raises(BehaviorFileError) as exc:
        validate_text(yaml.safe_dump(doc))
    assert "tree.policy.successes: must be at most the number of children (2), got 3" in str(
        exc.value
    )


# -- delay ------------------------------------------------------------------------------------


def test_delay_runs_for_whole_ticks_then_ticks_its_child_and_starts_again():
    pair = decorator("delay", action("A", 1, S, drive=3), seconds=0.2)
    got = same(pair, 8)
    # 2 ticks of waiting (no leaf: the command stays 0), then A runs 1 tick and succeeds.
    assert [g[0] for g in got] == [R, R, R, S, R, R, R, S]
    assert [g[2] for g in got][:3] == [0.0, 0.0, 3]


def test_delay_in_a_sequence_hands_over_when_its_child_succeeds_at_once():
    pair = composite(
        "sequence",
        "s",
        [decorator("delay", action("A", 0, S), seconds=0.1), action("B", 1, S, drive=4)],
    )
    got = same(pair, 4)
    # Tick 1: the wait is over, A succeeds at once and B is entered and drives, same tick.
    assert got == [(R, "", 0.0), (R, "B", 4), (S, "B", 4), (R, "B", 4)]


def test_delay_halted_waits_afresh():
    # A reactive selector re-checks C every tick; while C fails the delay branch runs; when
    # C succeeds the delay is halted, and afterwards it waits its full time again.
    pair = composite(
        "reactive_selector",
        "r",
        [condition("C", {3}), decorator("delay", action("A", 5, S, drive=1), seconds=0.2)],
    )
    got = same(pair, 10)
    # A starts on tick 2; C pre-empts on tick 3; the delay waits 2 ticks again (4, 5).
    assert [g[1] for g in got] == ["C", "C", "A", "C", "C", "C", "A", "A", "A", "A"]


# -- cooldown ---------------------------------------------------------------------------------


def test_cooldown_fails_without_ticking_for_its_time_after_the_child_finished():
    pair = decorator("cooldown", action("A", 1, S, drive=2), seconds=0.3)
    got = same(pair, 8)
    # A: RUNNING, SUCCESS at t = 0.1; then FAILURE at 0.2 and 0.3; ticked again at 0.4.
    assert [g[0] for g in got] == [R, S, F, F, R, S, F, F]


def test_cooldown_keeps_its_clock_while_it_is_not_ticked():
    # Under a selector: while the cooldown fails, B runs; the cooldown clock keeps going.
    pair = composite(
        "selector",
        "s",
        [decorator("cooldown", action("A", 0, S), seconds=0.5), action("B", 2, S, drive=1)],
    )
    got = same(pair, 12)
    # A succeeds at 0.0; B runs 0.1-0.3 and 0.4-0.6 (the cooldown fails at 0.4); A at 0.7.
    assert [g[1] for g in got][:8] == ["A", "B", "B", "B", "B", "B", "B", "A"]


# -- run_once ---------------------------------------------------------------------------------


def test_run_once_keeps_its_childs_outcome_forever():
    pair = decorator("run_once", action("A", 2, F, drive=1))
    got = same(pair, 6)
    assert [g[0] for g in got] == [R, R, F, F, F, F]
    assert [g[1] for g in got] == ["A"] * 3 + ["A"] * 3  # A is not ticked: active stays


def test_run_once_halted_while_running_starts_its_child_again():
    pair = composite(
        "reactive_sequence",
        "r",
        [
            condition("C", {0, 1, 3, 4, 5, 6, 7}),
            decorator("run_once", action("A", 3, S, drive=1, halt_drive=9)),
        ],
    )
    got = same(pair, 9)
    assert got[2][2] == 9  # halted at tick 2 (C false)


# -- hooks -----------------------------------------------------------------------------------


def test_on_exit_runs_when_the_leaf_finishes_and_on_halt_only_when_halted():
    pair = composite(
        "reactive_selector",
        "r",
        [condition("C", {4}), action("A", 2, S, drive=1, exit_drive=7, halt_drive=9)],
    )
    got = same(pair, 8)
    assert [g[2] for g in got] == [1, 1, 7, 1, 9, 1, 1, 7]


def test_each_tick_assignments_run_on_running_ticks_before_the_drive():
    tree = {
        "type": "action",
        "name": "A",
        "on_enter": {"n": 0},
        "each_tick": {"n": "n + 1"},
        "drive": {"linear": "n"},
        "success": "t > 0.25",
        "on_exit": {"drive": {"linear": "-n"}},
    }
    got = engine_run(tree, 5)
    assert [g[2] for g in got] == [1.0, 2.0, 3.0, -3.0, 1.0]


# -- random trees over every kind -------------------------------------------------------------


class _Gen:
    def __init__(self, rng: random.Random) -> None:
        self.rng, self.count = rng, 0

    def name(self, prefix: str) -> str:
        self.count += 1
        return f"{prefix}{self.count}"

    def leaf(self, drives: bool):
        rng = self.rng
        if rng.random() < 0.3:
            return condition(self.name("C"), {k for k in range(40) if rng.random() < 0.5})
        drive = rng.choice([1, 2, 3]) if drives else None
        extra = {}
        if drives and rng.random() < 0.5:
            extra["exit_drive"] = rng.choice([-1, 5])
        if drives and rng.random() < 0.5:
            extra["halt_drive"] = rng.choice([-2, 6])
        return action(self.name("A"), rng.randint(0, 3), rng.choice([S, F]), drive, **extra)

    def node(self, depth: int, drives: bool):
        rng = self.rng
        if depth == 0 or rng.random() < 0.25:
            return self.leaf(drives)
        kind = rng.choice(
            [
                "sequence",
                "selector",
                "reactive_sequence",
                "reactive_selector",
                "parallel",
                "inverter",
                "force_success",
                "force_failure",
                "repeat",
                "retry",
                "timeout",
                "delay",
                "cooldown",
                "run_once",
            ]
        )
        if kind == "parallel":
            n = rng.randint(1, 3)
            driver = rng.randrange(n) if drives else -1
            kids = [self.node(depth - 1, k == driver) for k in range(n)]
            policy = rng.choice(["all", "one", {"successes": rng.randint(1, n)}])
            return composite(kind, self.name("P"), kids, policy=policy, failures=rng.randint(1, n))
        if kind.endswith(("sequence", "selector")):
            kids = [self.node(depth - 1, drives) for _ in range(rng.randint(1, 3))]
            return composite(kind, self.name("N"), kids)
        params: dict = {}
        if kind in ("repeat", "retry"):
            params["n"] = rng.choice([-1, 1, 2, 3])
        if kind in ("timeout", "delay", "cooldown"):
            params["seconds"] = rng.choice([0.1, 0.2, 0.3, 0.5])
        return decorator(kind, self.node(depth - 1, drives), **params)


@pytest.mark.parametrize("seed", range(120))
def test_random_trees_match_the_reference_tick_for_tick(seed):
    rng = random.Random(seed)
    same(_Gen(rng).node(4, True), 40)


# -- outcome rules, failure pass-through and graph titles -------------------------------------

LEAVES = {
    "Go": {"drive": {"linear": 0.5}, "failure": "bumper", "success": "t > 3"},
    "Back": {"drive": {"linear": -0.1}, "success": "t > 1"},
    "Spin": {"drive": {"angular": 1}},
    "Hit": {"type": "condition", "when": "bumper"},
    "Wait": {"each_tick": {"waited": "t"}},  # never finishes, does not drive
    "Done": {"success": "t > 1"},  # does not drive
}


def checked(tree, leaves=LEAVES):
    doc = {"kind": "bt", "name": "t", "leaves": leaves, "tree": tree}
    return validate_text(yaml.safe_dump(doc, sort_keys=False), "t.yaml")


def outcomes(tree):
    from roombactl.engine.analysis.base import Findings
    from roombactl.engine.analysis.outcomes import infer

    behavior = checked(tree)
    result = infer(behavior.tree, behavior.dt, Findings(behavior).dnf)
    return {n.name: result.outcomes[n.index] for n in behavior.nodes()}


def test_outcome_rules_of_the_new_kinds():
    got = outcomes(
        {
            "type": "selector",
            "name": "root",
            "children": [
                {"type": "delay", "name": "d", "seconds": 1, "child": "Back"},
                {"type": "cooldown", "name": "c", "seconds": 1, "child": "Back"},
                {"type": "cooldown", "name": "c2", "seconds": 1, "child": "Spin"},
                {"type": "run_once", "name": "o", "child": "Go"},
                {"type": "parallel", "name": "all", "children": ["Hit", "Back"]},
                {"type": "parallel", "name": "one", "policy": "one", "children": ["Spin", "Done"]},
                {
                    "type": "parallel",
                    "name": "two",
                    "policy": {"successes": 2},
                    "failures": 2,
                    "children": ["Spin", "Done", "Hit"],
                },
            ],
        }
    )
    assert got["Back"] == {S, R} and got["Spin"] == {R} and got["Hit"] == {S, F}
    assert got["d"] == {S, R}
    assert got["c"] == {S, F, R}  # FAILURE while cooling down
    assert got["c2"] == {R}  # the child never finishes, so it never cools down
    assert got["o"] == {S, F, R}
    assert got["all"] == {S, F, R}
    assert got["one"] == {S, R}  # neither child can fail
    assert got["two"] == {S, R}  # Spin never finishes: 2 failures are impossible


def test_unhandled_failure_passes_through_the_new_decorators():
    from roombactl.engine.analysis import analyze

    for kind, extra in [("delay", {"seconds": 1}), ("cooldown", {"seconds": 1}), ("run_once", {})]:
        tree = {"type": "sequence", "children": [{"type": kind, "child": "Go", **extra}, "Back"]}
        found = [d.check for d in analyze(checked(tree))]
        assert "unhandled-failure" in found, kind
    # A parallel that fails at 2 failures does not pass one child's failure on.
    tree = {"type": "parallel", "failures": 2, "policy": "one", "children": ["Go", "Hit"]}
    assert "unhandled-failure" not in [d.check for d in analyze(checked(tree))]


def test_never_finishes_explains_a_parallel():
    from roombactl.engine.analysis import analyze

    tree = {"type": "parallel", "name": "p", "children": ["Spin", "Hit"]}
    (found,) = [d for d in analyze(checked(tree)) if d.check == "never-finishes"] or [None]
    assert found is None  # Hit can fail, so the parallel can finish
    tree = {"type": "parallel", "name": "p", "policy": "one", "children": ["Spin", "Done"]}
    assert [d.check for d in analyze(checked(tree)) if d.check != "unused-leaf"] == []
    tree = {"type": "parallel", "name": "p", "children": ["Spin", "Done"]}
    (found,) = [d for d in analyze(checked(tree)) if d.check == "never-finishes"]
    assert "fewer than 2 of its children can succeed" in found.message


def test_graph_titles_of_the_new_kinds():
    from roombactl.engine import graph

    tree = {
        "type": "parallel",
        "name": "Watch",
        "policy": "one",
        "children": [
            {"type": "delay", "seconds": 2, "child": "Back"},
            {"type": "cooldown", "seconds": 60, "child": {"type": "run_once", "child": "Hit"}},
        ],
    }
    text = graph.render(checked(tree), "text")
    assert text.splitlines()[1:] == [
        "⇶ Watch (one)",
        "├── delay 2 s",
        "│   └── Back",
        "│       succeed: t > 1",
        "│       drive: (-0.1, 0)",
        "└── cooldown 60 s",
        "    └── run_once",
        "        └── ◇ Hit",
        "            when: bumper",
    ]
