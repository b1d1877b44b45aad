"""Hints that misled in trial 92 (sections 3, 4, 6, 7 and 14): ': ' in text written over
lines, a real state named like a state key, a decimal comma in the {...} of constants,
variables and on_enter, a decimal comma's sign, and a misspelt kind's value."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.validate import validate_text


def errors(text: str) -> list[str]:
    with pytest.raises(BehaviorFileError) as info:
        validate_text(text, "f.yaml")
    return [d.render() for d in info.value.diagnostics]


def test_a_colon_in_text_over_lines_says_quote_it_not_indentation():
    # Was "probably an indentation mistake: this line is indented deeper ..."
    text = (
        "kind: fsm\nname: colon\ndescription: The lab's machine, written for the course\n"
        "  by the TA. Note: it never stops.\ninitial: A\nstates:\n  A:\n"
        "    drive: {linear: 0.5}\n    transitions:\n      - {when: bumper, to: A}\n"
    )
    assert errors(text) == [
        "f.yaml:4:18: (file): invalid YAML: ': ' inside unquoted text that goes on over lines"
        " starts a key; quote the text (mapping values are not allowed in this context)"
    ]
    # A key on its own, deeper than the line before, is still an indentation mistake
    assert "probably an indentation mistake" in errors("a:\n  b: 1\n    c: 2\n")[0]
