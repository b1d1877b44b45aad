"""An independent reference interpreter of hierarchical state machines, for the tests.

It reads the behavior file's YAML (as plain data, not the engine's models) and runs it the
way the rules of docs/format.md ("Hierarchical states") say, one object per state, with
none of the engine's code: expressions are evaluated by Python's ``eval`` over a small
namespace (the tests' machines use only arithmetic, comparisons, ``t``, ``bumper``,
constants, variables and, in compound states' transitions, ``done``/``outcome``).

Each tick:

1. the active states' transitions are checked outermost state first, each state's in
   declared order; the first that holds fires (at most one per tick);
2. a transition from S to X leaves every active state below the deepest state that is a
   proper ancestor of both S and X, innermost first (on_exit; a compound state with
   history remembers its active child), runs its ``do``, then enters X's chain below that
   ancestor, outermost first (t = 0, on_enter), and X's initial (or remembered) child,
   down to a leaf; entering a final state makes its parent done with its outcome, or at
   the top finishes the machine;
3. every active state not entered on this tick advances its own timer by dt;
4. the innermost active state with a drive drives, with its own t.
"""

from __future__ import annotations

import math
import random

SUCCESS, FAILURE = 1.0, 2.0


class Node:
    def __init__(self, name: str, spec: dict, parent: Node | None) -> None:
        self.name, self.parent = name, parent
        self.spec = spec
        self.children = [Node(n, s or {}, self) for n, s in (spec.get("states") or {}).items()]
        self.initial = spec.get("initial")
        self.history = bool(spec.get("history", False))
        final = spec.get("final", False)
        self.outcome = final if isinstance(final, str) else None
        self.transitions = spec.get("transitions") or []
        self.on_enter = dict(spec.get("on_enter") or {})
        self.on_exit = dict(spec.get("on_exit") or {})
        self.drive = spec.get("drive")
        # while active
        self.time = 0.0
        self.done, self.result = False, 0.0
        self.remembered: Node | None = None

    @property
    def path(self) -> str:
        return self.name if self.parent is None else f"{self.parent.path}/{self.name}"

    def ancestors(self) -> list[Node]:
        """Proper ancestors, outermost first."""
        out, at = [], self.parent
        while at is not None:
            out.append(at)
            at = at.parent
        return out[::-1]

    def walk(self):
        yield self
        for child in self.children:
            yield from child.walk()


class Machine:
    def __init__(self, data: dict, rng: random.Random | None = None) -> None:
        self.dt = float((data.get("sim") or {}).get("dt", 1 / 60))
        self.constants = {k: float(v) for k, v in (data.get("constants") or {}).items()}
        self.variables = {k: v for k, v in (data.get("variables") or {}).items()}
        self.top = [Node(n, s or {}, None) for n, s in data["states"].items()]
        self.by_name = {node.name: node for top in self.top for node in top.walk()}
        self.rng = rng or random.Random(0)
        self.active: list[Node] = []
        self.finished: Node | None = None
        self.v = self.w = 0.0
        self.bumper = False
        self.enter([self.by_name[data["initial"]]])

    # -- expressions ---------------------------------------------------------------------
    def eval(self, text, state: Node, extra: dict | None = None):
        if isinstance(text, bool | int | float):
            return text
        names = {
            "t": state.time,
            "bumper": self.bumper,
            "pi": math.pi,
            "min": min,
            "max": max,
            "abs": abs,
            "uniform": self.rng.uniform,
            **self.constants,
            **self.variables,
            **(extra or {}),
        }
        return eval(str(text), {"__builtins__": {}}, names)  # test machines only

    def hook(self, hook: dict, state: Node, extra: dict | None = None) -> None:
        for name, value in hook.items():
            if name != "drive":
                self.variables[name] = self.eval(value, state, extra)
        if "drive" in hook:
            self.set_drive(hook["drive"], state)

    def set_drive(self, drive: dict, state: Node) -> None:
        self.v = float(self.eval(drive.get("linear", 0.0), state))
        self.w = float(self.eval(drive.get("angular", 0.0), state))

    # -- entering and leaving ------------------------------------------------------------
    def enter(self, path: list[Node]) -> None:
        """Enter the states of ``path`` (outermost first), then descend to a leaf."""
        for state in path:
            self.active.append(state)
            state.time = 0.0
            state.done, state.result = False, 0.0
            self.hook(state.on_enter, state)
            if state.outcome is not None:
                code = SUCCESS if state.outcome == "success" else FAILURE
                if state.parent is None:
                    self.finished = state
                else:
                    state.parent.done, state.parent.result = True, code
        last = path[-1]
        if last.children:
            child = last.remembered if last.history and last.remembered else None
            if child is None:
                child = next(c for c in last.children if c.name == last.initial)
            self.enter([child])

    def leave_below(self, keep: int) -> None:
        for i in range(len(self.active) - 1, keep - 1, -1):
            state = self.active[i]
            self.hook(state.on_exit, state)
            if state.history:
                state.remembered = self.active[i + 1]
        del self.active[keep:]

    # -- one tick ------------------------------------------------------------------------
    def tick(self, bumper: bool) -> str:
        self.bumper = bumper
        fired = None
        for state in self.active:
            extra = (
                {"done": state.done, "outcome": state.result, "success": 1.0, "failure": 2.0}
                if state.children
                else None
            )
            for tr in state.transitions:
                if self.eval(tr["when"], state, extra):
                    fired = (state, tr)
                    break
            if fired:
                break
        if fired is not None:
            source, tr = fired
            target = self.by_name[tr["to"]]
            above = source.ancestors()
            common = [a for a in target.ancestors() if a in above]
            keep = self.active.index(common[-1]) + 1 if common else 0
            staying = self.active[:keep]
            self.leave_below(keep)
            self.hook(tr.get("do") or {}, source)
            self.enter([*target.ancestors()[keep:], target])
            for state in staying:
                state.time += self.dt
        else:
            for state in self.active:
                state.time += self.dt
        for state in reversed(self.active):
            if state.drive is not None:
                self.set_drive(state.drive, state)
                break
        return self.active[-1].path
