"""A composed behavior for the tests of trial 72 (tests/test_api_outputs.py,
test_graph_in_states.py, test_diagnostics_kinds.py): an FSM whose compound state
``Session`` holds ``Cleaning``, a state running an included tree (parts/clean.yaml) that
runs a machine leaf (parts/spot.yaml) and includes another tree (parts/escape.yaml): FSM
inside BT inside FSM, with ``with:`` and ``remap:``. And a spec over it."""

from __future__ import annotations

import textwrap
from pathlib import Path

from test_compose import ESCAPE  # tests/ is on sys.path

FILES = {
    "main.yaml": """\
        kind: fsm
        name: main
        constants: {WORK: 20}
        variables: {total: 0}
        initial: Session
        states:
          Session:
            initial: Cleaning
            transitions:
              - {when: t > WORK, to: Rest}
            states:
              Cleaning:
                tree: {include: parts/clean.yaml, with: {CRUISE: 3}, remap: {bumps: total}}
                transitions:
                  - {when: total >= 3, to: Pause}
              Pause:
                drive: {linear: 0, angular: 0}
                transitions:
                  - {when: t > 1, to: Cleaning, do: {total: 0}}
          Rest:
            on_enter: {drive: {linear: 0, angular: 0}}
            final: success
        """,
    "parts/clean.yaml": """\
        kind: bt
        name: clean
        constants: {CRUISE: 4}
        variables: {bumps: 0}
        tree:
          type: selector
          name: root
          children:
            - type: sequence
              name: work
              children:
                - {type: action, name: Cruise, drive: {linear: 0.4}, failure: bumper,
                   success: t > CRUISE}
                - {fsm: spot.yaml, with: {SPOT_TIME: CRUISE / 2}, name: spot}
            - {include: escape.yaml, remap: {escapes: bumps}}
        """,
    "parts/escape.yaml": ESCAPE,  # (the include of test_compose, the docs' escape.yaml)
    "parts/spot.yaml": """\
        kind: fsm
        name: spot
        constants: {SPOT_TIME: 3, SPIN: 1.5}
        initial: Spin
        states:
          Spin:
            drive: {linear: 0.2, angular: SPIN}
            transitions:
              - {when: bumper, to: Fail}
              - {when: t > SPOT_TIME, to: Done}
          Done: {final: success}
          Fail: {final: failure}
        """,
    "main.spec.yaml": """\
        behavior: main.yaml
        seeds: 0-1
        duration: 5
        expect:
          - name: cleans first
            eventually: in_state('Cruise')
        """,
}


def write_composed(folder: Path) -> dict[str, bytes]:
    """Write the files into ``folder``; their bytes by name, to see none was changed."""
    for name, text in FILES.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
    return contents(folder)


def contents(folder: Path) -> dict[str, bytes]:
    return {name: (folder / name).read_bytes() for name in FILES}
