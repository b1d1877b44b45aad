"""The expression sandbox: a behavior file can never run code. Every escape attempt is a
located validation error, and nothing it names is ever executed."""

from __future__ import annotations

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.expressions import ExpressionError, Scope, compile_expr
from roombactl.engine.validate import validate_text
from roombactl.sim import api

SCOPE = Scope(constants={"C": 1.0}, sensors={"x": "x", "bumper": "bumper"}, timer="T")

ATTEMPTS = {
    "dunder name": "__import__",
    "dunder call": "__import__('os').system('echo pwned')",
    "builtins": "__builtins__",
    "attribute access": "x.__class__",
    "attribute on a number": "(1).__class__.__bases__",
    "call on a result": "abs(x)(1)",
    "call of a call": "max(1, 2)()",
    "lambda": "(lambda: 1)()",
    "list comprehension": "[c for c in (1, 2)]",
    "generator": "sum(c for c in (1, 2))",
    "f-string": "f'{x}'",
    "string": "'text'",
    "walrus": "(y := 1)",
    "subscript": "x[0]",
    "keyword argument": "max(1, b=2)",
    "starred": "max(*x)",
    "unknown builtin": "eval('1')",
    "open": "open('/etc/passwd')",
    "huge power": "9**9**9",
    "huge power, floats": "9.0 ** 9.0 ** 9.0",
    "deep nesting": "(" * 5000 + "1" + ")" * 5000,
    "deep unary": "-" * 100_000 + "1",
    "one megabyte": "1 + " * 250_000 + "1",
    "many parts": " + ".join(["x"] * 600),
    "bitwise": "1 | 2",
    "is": "x is x",
    "await": "await x",
    "yield": "(yield)",
    "complex literal": "1j",
    "bytes": "b'x'",
    "none": "None",
    "ellipsis": "...",
    "dict": "{1: 2}",
    "set": "{1}",
    "tuple": "(1, 2)",
    "statement": "import os",
    "semicolon": "1; import os",
    "newline code": "1\nimport os",
}


@pytest.mark.parametrize("text", list(ATTEMPTS.values()), ids=list(ATTEMPTS))
def test_escape_attempts_are_rejected(text):
    with pytest.raises(ExpressionError):
        compile_expr(text, SCOPE)


# The part of an attempt its error is about, where it is not the whole expression.
ATTEMPT_PARTS = {"(y := 1)": "y := 1", "max(*x)": "*x"}


@pytest.mark.parametrize("text", list(ATTEMPTS.values())[:20], ids=list(ATTEMPTS)[:20])
def test_escape_attempts_in_a_file_are_located(text):
    quoted = text.replace("'", "''")
    line = f"    drive: {{linear: '{quoted}', angular: 0}}"
    yaml = f"kind: fsm\nname: x\ninitial: A\nstates:\n  A:\n{line}\n"
    with pytest.raises(BehaviorFileError) as info:
        validate_text(yaml, "f.yaml")
    rendered = [d.render() for d in info.value.diagnostics]
    assert len(rendered) == 1
    # At the part, inside the quotes (an escaped '' before it would put it at the value).
    column = line.index(quoted) + 1 + text.index(ATTEMPT_PARTS.get(text, text))
    assert rendered[0].startswith(f"f.yaml:6:{column}: states.A.drive.linear: "), rendered


# Names that end up in the generated code (states, leaves, tree nodes, variables, constants)
# must be plain identifiers; quotes, newlines or code in them are errors.
HOSTILE_NAMES = [
    'A"); import os; os.system("echo pwned"); ("',
    "A\nimport os",
    "A'",
    "A B",
    "__import__('os')",
    "1A",
    "A.b",
    "ｂｕｍｐｅｒ",
]


def _fsm(state: str) -> str:
    name = state.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return (
        f'kind: fsm\nname: x\ninitial: "{name}"\nstates:\n'
        f'  "{name}": {{drive: {{linear: 0.1}}, transitions: [{{when: bumper, to: "{name}"}}]}}\n'
    )


def _bt(leaf: str) -> str:
    name = leaf.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'kind: bt\nname: x\nleaves:\n  "{name}": {{drive: {{linear: 0.1}}}}\ntree: "{name}"\n'


def _named_node(node: str) -> str:
    name = node.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return (
        "kind: bt\nname: x\nleaves:\n  L: {drive: {linear: 0.1}}\n"
        f'tree: {{type: sequence, name: "{name}", children: [L]}}\n'
    )


def _variable(var: str) -> str:
    name = var.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return (
        f'kind: fsm\nname: x\ninitial: A\nvariables: {{"{name}": 1}}\n'
        "states:\n  A: {drive: {linear: 0.1}}\n"
    )


@pytest.mark.parametrize("make", [_fsm, _bt, _named_node, _variable])
@pytest.mark.parametrize("name", HOSTILE_NAMES)
def test_hostile_names_are_located_errors(make, name):
    with pytest.raises(BehaviorFileError) as info:
        validate_text(make(name), "f.yaml")
    for d in info.value.diagnostics:
        line = d.render()
        assert "\n" not in line and line.isprintable()
        assert line.startswith("f.yaml:") and d.line > 0


def test_a_behavior_name_with_code_is_only_text(tmp_path, monkeypatch):
    """The behavior's name is free text; it reaches the generated code's file name only,
    never its source: the run does what the file says and nothing else. (A name with a
    newline, or any other control character, is refused outright.)"""
    monkeypatch.chdir(tmp_path)
    with_newline = "x>\\n'''); import os; open('pwned', 'w'); (''' \\\\\" # "
    broken = tmp_path / "n.yaml"
    broken.write_text(
        f'kind: fsm\nname: "{with_newline}"\ninitial: A\nstates:\n  A: {{drive: {{linear: 0.1}}}}\n',
        encoding="utf-8",
    )
    with pytest.raises(BehaviorFileError, match="cannot hold control or invisible characters"):
        api.run(str(broken), duration=1)
    assert not (tmp_path / "pwned").exists()
    hostile = "x> '''); import os; open('pwned', 'w'); (''' \\\\\" # "
    path = tmp_path / "b.yaml"
    path.write_text(
        f'kind: fsm\nname: "{hostile}"\ninitial: A\nstates:\n  A: {{drive: {{linear: 0.1}}}}\n',
        encoding="utf-8",
    )
    result = api.run(str(path), duration=1)
    assert result.steps == 60
    assert not (tmp_path / "pwned").exists()
    from roombactl.engine.runtime import Controller
    from roombactl.engine.validate import validate_file

    Controller(validate_file(str(path)))
    assert not (tmp_path / "pwned").exists()
