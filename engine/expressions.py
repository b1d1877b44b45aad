"""Expressions: parsed once from a whitelisted Python AST, constant-folded, and turned into
Python source for the code generator. A behavior file can never run anything else.

Every number is a float, so ``9 ** 9 ** 9`` overflows at once instead of hanging on a
huge integer. Only subtrees made purely of constants are folded, which keeps the folded
code bit-identical to evaluating the expression as written.
"""

from __future__ import annotations

import ast
import difflib
import functools
import math
import re
from collections.abc import Callable, Collection, Iterator
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

from .library import (
    BOOL,
    BOOL_SENSORS,
    CONSTANTS,
    FUNCTIONS,
    NUMBER,
    SIM_TIME,
    TIMER,
    safe_functions,
)
from .loader import Spot, describe
from .loader import digits_text as _digits

MAX_LENGTH = 2000
MAX_NODES = 500

_BINOPS = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Mod, ast.Pow, ast.FloorDiv)
_CMPOPS = (ast.Lt, ast.LtE, ast.Gt, ast.GtE, ast.Eq, ast.NotEq)
_OP_TEXT = {
    ast.Attribute: "attribute access",
    ast.Subscript: "subscripts",
    ast.Lambda: "lambdas",
    ast.ListComp: "comprehensions",
    ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions",
    ast.GeneratorExp: "comprehensions",
    ast.List: "lists",
    ast.Tuple: "tuples",
    ast.Dict: "dicts",
    ast.Set: "sets",
    ast.NamedExpr: "assignments",
    ast.Starred: "starred arguments",
    ast.JoinedStr: "strings",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
}


_BITWISE, _EQUALITY = " (use and/or/not)", " (use == and !=)"
# Python's operators the syntax leaves out, as written, with what to use instead.
_REFUSED_OPERATORS: dict[type, tuple[str, str]] = {
    ast.BitAnd: ("&", _BITWISE),
    ast.BitOr: ("|", _BITWISE),
    ast.BitXor: ("^", _BITWISE),
    ast.Invert: ("~", _BITWISE),
    ast.In: ("in", _EQUALITY),
    ast.NotIn: ("not in", _EQUALITY),
    ast.Is: ("is", _EQUALITY),
    ast.IsNot: ("is not", _EQUALITY),
    ast.MatMult: ("@", ""),
    ast.LShift: ("<<", ""),
    ast.RShift: (">>", ""),
}


class ExpressionError(ValueError):
    """An expression is malformed or uses something outside the whitelist.

    ``spot``: where in the text the error is, when it is about one character or one part
    of the expression (a syntax error, a name, a call, an operator), with the message to
    give there; a syntax error's ``str()`` says the column itself."""

    def __init__(self, message: str, spot: Spot | None = None) -> None:
        super().__init__(message)
        self.spot = spot


class InvalidConstantError(ExpressionError):
    """The expression names a constant whose own definition is in error (reported there)."""


@dataclass(frozen=True)
class NameFunction:
    """A host's function of one quoted name, e.g. ``in_state('Rotate')`` in a spec.

    It is not a library function: it exists only in scopes that list it, its argument must
    be a string literal, and the call compiles to the Python source ``inline(name)``
    returns (which raises ExpressionError for a name it does not know)."""

    name: str
    kind: str  # NUMBER or BOOL
    inline: Callable[[str], str]
    doc: str = ""


@dataclass
class Scope:
    """What an expression may name, and the Python local each name compiles to."""

    constants: dict[str, float] = field(default_factory=dict)
    invalid: frozenset[str] = frozenset()  # constants whose own definition is an error
    sensors: dict[str, str] = field(default_factory=dict)  # sensor -> local name
    variables: dict[str, str] = field(default_factory=dict)  # user variable -> local name
    kinds: dict[str, str] = field(default_factory=dict)  # user variable -> BOOL (else NUMBER)
    # Variables other states or leaves assign but that are not behavior-wide, and who
    # assigns them: reading one here is an error that says to declare it.
    elsewhere: dict[str, str] = field(default_factory=dict)
    # Names that mean something in other places only, and where: used here, an error that
    # says so instead of "unknown name".
    hints: dict[str, str] = field(default_factory=dict)
    timer: str | None = None  # local holding `t`; None where `t` means nothing
    sim_time: str | None = None  # local holding `time`
    allow_draws: bool = True
    where: str = "here"  # for messages: "in constants", "in on_enter", ...
    name_functions: dict[str, NameFunction] = field(default_factory=dict)  # host extensions

    def known_names(self) -> list[str]:
        names = [*self.constants, *self.sensors, *self.variables, *CONSTANTS, *FUNCTIONS]
        names += list(self.name_functions)
        if self.timer:
            names.append(TIMER)
        if self.sim_time:
            names.append(SIM_TIME)
        return names


@dataclass
class Expr:
    """A compiled expression."""

    text: str  # as the user wrote it
    source: str  # Python source over local names, constants folded
    kind: str  # NUMBER or BOOL
    tree: ast.expr  # folded AST over the user's names (for static analysis)
    names: frozenset[str]  # user-level names read (constants excluded after folding)
    constants_used: frozenset[str]
    draws: bool  # calls uniform()/normal()

    @property
    def constant(self) -> float | bool | None:
        """The value, when the whole expression folded to a constant."""
        if isinstance(self.tree, ast.Constant):
            return self.tree.value
        return None


def closest(name: str, candidates) -> str | None:
    """The candidate ``name`` most likely misspells: one that differs only in case first
    (`s` for `S`, too short for a similarity ratio), else the most similar."""
    candidates = [str(c) for c in candidates]
    folded = name.casefold()
    same = next((c for c in candidates if c.casefold() == folded and c != name), None)
    if same is not None:
        return same
    close = difflib.get_close_matches(name, candidates, n=1, cutoff=0.6)
    return close[0] if close else None


def suggest(name: str, candidates) -> str:
    close = closest(name, candidates)
    return f" (did you mean {close!r}?)" if close is not None else ""


# A file with at most this many constants has them listed beside a did-you-mean too: the
# guess may be wrong (TURN_SPEED for FORWARD_SPEED), and a short list shows the right one.
LISTED_CONSTANTS = 12


def constant_hint(name: str, constants: Collection[str]) -> str:
    """What an unknown constant's name (--set, --vary, a spec's set:, an include's with:)
    may have meant, for 'unknown constant{hint}': the one it names a part of or is a part
    of (SPEED for FORWARD_SPEED, a name's words being its parts between underscores), else
    the closest misspelling; and the file's constants when there is no guess, or one that
    may be wrong (not the name but for case) among few constants."""
    constants = [str(c) for c in constants]
    if not constants:
        return " (this file has no constants)"
    listed = f"constants: {', '.join(constants)}"
    meant = _meant_constant(name, constants)
    if meant is None:
        return f" ({listed})"
    if meant.casefold() != name.casefold() and len(constants) <= LISTED_CONSTANTS:
        return f" (did you mean {meant!r}? {listed})"
    return f" (did you mean {meant!r}?)"


def _meant_constant(name: str, constants: list[str]) -> str | None:
    meant = closest(name, constants)
    if meant is not None and (meant.casefold() == name.casefold() or _typo(name, meant)):
        return meant
    parts = [c for c in constants if _word_part(c, name)]
    # (the most alike of them: a part is too short for closest's similarity cutoff)
    return max(parts, key=lambda c: _alike(name, c)) if parts else meant


def _alike(a: str, b: str) -> float:
    return difflib.SequenceMatcher(None, a, b).ratio()


def _typo(name: str, meant: str) -> bool:
    """Whether ``meant`` is ``name`` but for a letter or two (BACK_TIME for BACK_TIEM),
    which beats a part; TURN_SPEED for FORWARD_SPEED (0.61) is merely alike."""
    return _alike(name, meant) >= 0.8


def _word_part(a: str, b: str) -> bool:
    """Whether the words of one name (split at underscores, any case) are a run of the
    other's words: SPEED of FORWARD_SPEED, FORWARD_SPEED of MAX_FORWARD_SPEED."""
    x, y = (n.casefold().split("_") for n in (a, b))
    short, long = (x, y) if len(x) <= len(y) else (y, x)
    return any(long[i : i + len(short)] == short for i in range(len(long) - len(short) + 1))


def _to_text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):  # as written (graph: `total: 0` reads `total = 0`)
        return str(value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def parse(text: str | float | bool, name_functions: Collection[str] = ()) -> ast.expr:
    """Parse and whitelist-check; returns the expression AST with all numbers as floats.
    ``name_functions`` may also be called, each with one string literal (see NameFunction)."""
    if isinstance(text, bool):
        return ast.Constant(text)
    if isinstance(text, int | float):
        try:
            value = float(text)
        except OverflowError:  # a 400-digit integer
            raise ExpressionError(f"number {_digits(text)} is too large") from None
        if math.isnan(value):
            raise ExpressionError("not a number (nan)")
        return ast.Constant(value)
    if not isinstance(text, str):
        raise ExpressionError(f"expected a number or an expression, got {describe(text)}")
    if not text.strip():
        raise ExpressionError("empty expression")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(f"expression is longer than {MAX_LENGTH} characters")
    source = text.strip()
    try:
        tree = ast.parse(source, mode="eval").body
    except SyntaxError as exc:  # `0,05`: "leading zeros in decimal integer literals"
        raise _decimal_comma(text, source) or _syntax_error(text, source, exc) from None
    except (RecursionError, MemoryError):
        raise ExpressionError("expression is nested too deeply") from None
    except ValueError as exc:  # e.g. an integer literal past Python's 4300-digit limit
        raise ExpressionError(f"invalid expression: {exc}") from None
    quoted: set[int] = set()  # ids of the string literals that are name-function arguments
    for count, node in enumerate(ast.walk(tree), start=1):
        if count > MAX_NODES:
            raise ExpressionError(f"expression has more than {MAX_NODES} parts")
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in name_functions
        ):
            try:
                _check_name_call(node)
            except ExpressionError as exc:
                raise _at(exc, text, node) from None
            quoted.add(id(node.args[0]))
            continue
        if id(node) not in quoted:
            try:
                _check_node(node)
                if isinstance(node, ast.Name | ast.Constant):
                    _check_spelling(node, source)
            except ExpressionError as exc:
                comma = _decimal_comma(text, source) if isinstance(node, ast.Tuple) else None
                raise comma or _at(exc, text, _operator_place(tree, node, source) or node) from None
    return _Floatify().visit(tree)


# A number written with a decimal comma (`0,5`, as in Portuguese or German), which Python
# reads as the tuple (0, 5), or as a bad number (`0,05`).
_COMMA_NUMBER = re.compile(r"(?<![\w.])[0-9]+,[0-9]+([eE][-+]?[0-9]+)?(?![\w.])")


def _decimal_comma(text: str, source: str) -> ExpressionError | None:
    """The error for ``source`` (``text`` stripped) writing a decimal comma, at its first
    such number: when every comma outside a call's parentheses (where a comma separates
    arguments: `min(a, b)`) is between the digits of a number, and the text with those
    commas made points parses, not as a tuple. None otherwise (the error stays Python's)."""
    commas = _commas_outside_calls(source)
    numbers = [
        m for m in _COMMA_NUMBER.finditer(source) if m.start() + m.group().index(",") in commas
    ]
    if not commas or len(numbers) != len(commas):
        return None
    fixed = list(source)
    for comma in commas:
        fixed[comma] = "."
    try:
        if isinstance(ast.parse("".join(fixed), mode="eval").body, ast.Tuple):
            return None
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return None
    starts = [_signed(source, m.start()) for m in numbers]
    written = [source[start : m.end()] for start, m in zip(starts, numbers, strict=True)]
    message = decimal_comma_message(written[0])
    if len(written) > 1:
        message += f" (and {', '.join(_pointed(w) for w in written[1:])})"
    offset = starts[0] + len(text) - len(text.lstrip())  # in the text as written
    return ExpressionError(message, Spot(text, offset, message))


DECIMAL_COMMA = "a comma is not a decimal point"  # (what tells the hint among diagnostics)


def _signed(source: str, start: int) -> int:
    """Where the number at ``start`` begins with the sign written just before it, when
    that sign is unary (`-0,5`, `x > -1,5`; not the minus of `t -0,5`): the hint keeps it,
    as retyping `write 0.5` for `-0,5` would drive the other way."""
    last = source[: start - 1].rstrip()[-1:]  # what the sign follows: an operand, or not
    if start and source[start - 1] in "-+" and not (last.isalnum() or last in ("_", ")", "]")):
        return start - 1
    return start


def decimal_comma_message(written: str) -> str:
    """Why ``written`` (`0,5`, a number with a decimal comma) is wrong, and what to write:
    the one form of the hint, in an expression and in a YAML {...} alike."""
    return f"{written!r}: {DECIMAL_COMMA}; write {_pointed(written)}"


def _pointed(number: str) -> str:
    """``number`` (`0,5`) with a decimal point; a comma that may group thousands (`1,000`)
    is offered as that too."""
    whole, _, rest = number.partition(",")
    pointed = f"{whole}.{rest}"
    if re.fullmatch(r"[1-9][0-9]{0,2}", whole) and re.fullmatch(r"[0-9]{3}", rest):
        return f"{pointed} (or {whole}{rest}, if the comma groups thousands)"
    return pointed


def _commas_outside_calls(source: str) -> list[int]:
    """The indices of the commas of ``source`` outside the parentheses of a call, of a
    list or of a dict: those at its top level or in grouping parentheses, `(0,5)`."""
    opened: list[bool] = []  # for each bracket open there: whether its commas separate
    commas = []
    for i, char in enumerate(source):
        if char in "([{":
            before = source[:i].rstrip()[-1:]
            opened.append(char != "(" or before.isalnum() or before == "_")
        elif char in ")]}":
            if opened:
                opened.pop()
        elif char == "," and not any(opened):
            commas.append(i)
    return commas


# Python's message for a character no token starts with, and what to write instead of the
# mathematical symbols a user may type (a keyboard's, a word processor's quotes).
_SYMBOL = re.compile(r"invalid character '(.)' \(U\+[0-9A-F]+\)")
_ASCII_SYMBOLS = {
    "≥": ">=",
    "≤": "<=",
    "≠": "!=",
    "×": "*",
    "÷": "/",
    "−": "-",
    "–": "-",
    "∞": "inf",
    "²": "** 2",
    "³": "** 3",
    "√": "sqrt(...)",
    "‘": "' (a straight quote)",
    "’": "' (a straight quote)",
    "“": '" (a straight quote)',
    "”": '" (a straight quote)',
}


def _syntax_error(text: str, source: str, exc: SyntaxError) -> ExpressionError:
    """The error for ``source`` (``text`` stripped) not parsing, at the character where
    it goes wrong: Python's (line, column), or the end of the text when what is missing
    is at the end (its ``expected 'else'`` is placed at the start of the ``if``)."""
    message = exc.msg or "invalid syntax"
    offset = len(source)
    if exc.offset and exc.lineno and not message.startswith("expected 'else'"):
        offset = _offset(source, exc.lineno, exc.offset - 1)
    hint = ""
    symbol = _SYMBOL.fullmatch(message)
    if symbol and symbol.group(1) in _ASCII_SYMBOLS:
        hint = f"; write {_ASCII_SYMBOLS[symbol.group(1)]}"
    elif any(name in source for name in _ASCII_NAMES):  # (`2π`: no name, no number)
        found = next(name for name in _ASCII_NAMES if name in source)
        hint = f"; write {_ASCII_NAMES[found]} for {found}, with an operator (2 * pi)"
    elif source.lower().lstrip("+-") in (".nan", ".inf"):
        hint = " (YAML's .nan and .inf are not numbers here: a value must be finite)"
    elif source[offset : offset + 1] == "=" and source[offset - 1 : offset] not in "=<>!":
        # (Python's own hint, where it gives one, also offers ':=', which is refused.)
        message = "'=' is assignment; did you mean '=='?"
    offset += len(text) - len(text.lstrip())  # in the text as written
    # A bracket never closed may be a YAML comma's doing: the source map, which sees the
    # file, adds the hint where one cut the value (loader.SourceMap.cut_by_comma).
    unclosed = "never closed" in message
    spot = Spot(text, offset, f"invalid expression: {message}{hint}", unclosed=unclosed)
    return ExpressionError(f"invalid expression at column {offset + 1}: {message}{hint}", spot)


def name_spot(expr: Expr, name: str, message: str) -> Spot | None:
    """Where the expression first reads ``name``, with ``message`` for there: for a
    mistake found after compiling it (a sensor the robot lacks)."""
    reads = [n for n in ast.walk(expr.tree) if isinstance(n, ast.Name) and n.id == name]
    if not reads:
        return None
    first = min(reads, key=lambda n: (n.lineno, n.col_offset))
    return _at(ExpressionError(message), expr.text, first).spot


def _offset(source: str, line: int, column: int) -> int:
    """The index in ``source`` (the stripped text Python parses) of the character at
    ``column`` (from 0, in characters) of its ``line`` (from 1); at most its end."""
    before = source.split("\n")[: line - 1]
    return min(sum(len(text) + 1 for text in before) + column, len(source))


def _operator_place(tree: ast.AST, op: ast.AST, source: str) -> object | None:
    """Where the operator ``op`` (which has no place of its own) is in ``source``: the
    first word of its symbol between its operands when they are on one line, else its
    expression's start; None for a node that is no operator of ``tree``."""
    for parent in ast.walk(tree):
        if isinstance(parent, ast.BinOp) and parent.op is op:
            left, right = parent.left, parent.right
        elif isinstance(parent, ast.Compare) and any(o is op for o in parent.ops):
            i = next(i for i, o in enumerate(parent.ops) if o is op)
            left, right = [parent.left, *parent.comparators][i], parent.comparators[i]
        elif isinstance(parent, ast.UnaryOp) and parent.op is op:
            return parent
        else:
            continue
        operator = _REFUSED_OPERATORS.get(type(op))
        if operator is None or left.end_lineno != right.lineno or left.end_col_offset is None:
            return parent
        line = source.split("\n")[right.lineno - 1].encode()
        found = line.find(operator[0].split()[0].encode(), left.end_col_offset, right.col_offset)
        return SimpleNamespace(lineno=right.lineno, col_offset=found) if found >= 0 else parent
    return None


def _at(error: ExpressionError, text: object, node: object) -> ExpressionError:
    """``error``, about ``node`` of the expression ``text``, placed at the node's start
    (when it has no place yet: an error from inside the node is placed there). Python's
    columns count UTF-8 bytes; a ``Spot`` counts characters."""
    line, start = getattr(node, "lineno", None), getattr(node, "col_offset", None)
    if error.spot is not None or not isinstance(text, str) or line is None or start is None:
        return error
    source = text.strip()
    lines = source.split("\n")
    if not 0 < line <= len(lines):
        return error
    column = len(lines[line - 1].encode()[:start].decode(errors="ignore"))
    offset = _offset(source, line, column) + len(text) - len(text.lstrip())
    error.spot = Spot(text, offset, str(error))
    return error


def _check_name_call(node: ast.Call) -> None:
    name = node.func.id  # type: ignore[attr-defined]
    if (
        node.keywords
        or len(node.args) != 1
        or not isinstance(node.args[0], ast.Constant)
        or not isinstance(node.args[0].value, str)
    ):
        raise ExpressionError(f"{name}() takes one quoted name, e.g. {name}('Rotate')")


# The number syntax of expressions, of --set and of YAML numbers alike: plain decimal.
DECIMAL = re.compile(r"[0-9]+(\.[0-9]*)?([eE][-+]?[0-9]+)?|\.[0-9]+([eE][-+]?[0-9]+)?")


# The library's constants that are written as symbols in maths.
_ASCII_NAMES = {"π": "pi", "τ": "tau"}


def _check_spelling(node: ast.Name | ast.Constant, source: str) -> None:
    """Python reads more than the documented syntax: hex, octal and binary numbers, digits
    grouped with `_`, and names in any Unicode lookalike it NFKC-normalises (`ｂｕｍｐｅｒ`
    reads as `bumper`). Expressions accept decimal numbers and ASCII names only."""
    written = ast.get_source_segment(source, node)
    if written is None:
        return
    if isinstance(node, ast.Name):
        if not written.isascii():
            # (Python's reading only where it differs: `ｂｕｍｐｅｒ` reads as 'bumper'.)
            rule = "names are letters A-Z, a-z, digits and _"
            if written in _ASCII_NAMES:
                raise ExpressionError(
                    f"name {written!r} is not plain ASCII; write {_ASCII_NAMES[written]} ({rule})"
                )
            reads = f" (it would read as {node.id!r})" if node.id != written else ""
            raise ExpressionError(f"name {written!r} is not plain ASCII{reads}: {rule}")
    elif (
        isinstance(node.value, int | float)
        and not isinstance(node.value, bool)
        and not DECIMAL.fullmatch(written)
    ):
        raise ExpressionError(f"write numbers in decimal, like 16 or 0.5e-3, not {written!r}")


def _check_node(node: ast.AST) -> None:
    ok = (
        ast.BinOp,
        ast.UnaryOp,
        ast.BoolOp,
        ast.Compare,
        ast.Call,
        ast.Name,
        ast.Constant,
        ast.IfExp,
        ast.Load,
        ast.And,
        ast.Or,
        ast.Not,
        ast.USub,
        ast.UAdd,
        *_BINOPS,
        *_CMPOPS,
    )
    if not isinstance(node, ok):
        operator = _REFUSED_OPERATORS.get(type(node))
        if operator is not None:
            symbol, instead = operator
            raise ExpressionError(f"{symbol!r} is not allowed in expressions{instead}")
        what = _OP_TEXT.get(type(node), type(node).__name__)
        raise ExpressionError(f"{what} not allowed in expressions{_by_name(node)}")
    if isinstance(node, ast.Constant) and (
        not isinstance(node.value, int | float) or isinstance(node.value, complex)
    ):
        raise ExpressionError(f"only numbers and true/false are allowed, not {node.value!r}")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name):
            raise ExpressionError(f"only the library's functions can be called{_by_name(node)}")
        if node.func.id not in FUNCTIONS:
            raise ExpressionError(
                f"unknown function {node.func.id!r}{suggest(node.func.id, FUNCTIONS)}; "
                f"available: {', '.join(sorted(FUNCTIONS))}"
            )
        if node.keywords:
            raise ExpressionError(f"{node.func.id}() takes no keyword arguments")


def _by_name(node: ast.AST) -> str:
    """A hint for ``math.sin(t)`` or ``math.pi``: the library's functions and constants
    are named without a module."""
    if isinstance(node, ast.Attribute) and node.attr in CONSTANTS:
        return f" (did you mean {node.attr}?)"
    func = node.func if isinstance(node, ast.Call) else None
    if not (isinstance(func, ast.Attribute) and func.attr in FUNCTIONS):
        return ""
    written = ast.Call(ast.Name(func.attr, ast.Load()), node.args, node.keywords)  # type: ignore[attr-defined]
    return f" (did you mean {ast.unparse(written)}?)"


class _Floatify(ast.NodeTransformer):
    """Numbers become floats; `true`/`false` (YAML spellings) become booleans."""

    def visit_Constant(self, node: ast.Constant) -> ast.Constant:
        if isinstance(node.value, bool | str):  # str: a name function's quoted name
            return node
        try:
            return ast.copy_location(ast.Constant(float(node.value)), node)
        except OverflowError:
            raise ExpressionError(f"number {_digits(node.value)} is too large") from None

    def visit_Name(self, node: ast.Name) -> ast.AST:
        if node.id in ("true", "True"):
            return ast.copy_location(ast.Constant(True), node)
        if node.id in ("false", "False"):
            return ast.copy_location(ast.Constant(False), node)
        return node


def compile_expr(text: str | float | bool, scope: Scope, *, expect: str | None = None) -> Expr:
    """Compile one expression against a scope. Raises ExpressionError with a clear message."""
    # Folding rewrites the tree: a fresh copy of the parse, made once per text.
    tree = _clone(_parsed(type(text), text, frozenset(scope.name_functions)))
    checker = _Checker(scope, text)
    kind = checker.visit(tree)
    if expect and kind != expect:
        if expect == BOOL:
            raise ExpressionError("expected a condition (true/false), got a number")
        raise ExpressionError("expected a number, got a condition (true/false)")
    folded = _Folder(scope.constants, text).visit(tree)
    source = ast.unparse(_renamed(folded, scope))
    return Expr(
        text=_to_text(text),
        source=source,
        kind=kind,
        tree=folded,
        names=frozenset(checker.names),
        constants_used=frozenset(checker.constants_used),
        draws=checker.draws,
    )


class _Placing(ast.NodeVisitor):
    """A visitor whose errors are placed at the innermost node whose visit raised them,
    in ``text``, the expression as written (see ``_at``)."""

    text: str | float | bool

    def visit(self, node: ast.AST) -> Any:
        try:
            return super().visit(node)
        except ExpressionError as exc:
            raise _at(exc, self.text, node) from None


class _Checker(_Placing):
    """Resolves names, checks arity and infers NUMBER/BOOL for every node."""

    def __init__(self, scope: Scope, text: str | float | bool) -> None:
        self.scope = scope
        self.text = text
        self.names: set[str] = set()
        self.constants_used: set[str] = set()
        self.draws = False

    def visit_Constant(self, node: ast.Constant) -> str:
        return BOOL if isinstance(node.value, bool) else NUMBER

    def visit_Name(self, node: ast.Name) -> str:
        name, scope = node.id, self.scope
        if name in scope.invalid:
            raise InvalidConstantError(f"depends on constant {name!r}, which is invalid")
        if name in scope.constants:
            self.constants_used.add(name)
            return NUMBER
        if name in CONSTANTS:
            return NUMBER
        if name in scope.variables:
            self.names.add(name)
            return scope.kinds.get(name, NUMBER)
        if name in scope.sensors:
            self.names.add(name)
            return BOOL if name in BOOL_SENSORS else NUMBER
        if name == TIMER and scope.timer:
            self.names.add(name)
            return NUMBER
        if name == SIM_TIME and scope.sim_time:
            self.names.add(name)
            return NUMBER
        if name in FUNCTIONS:
            raise ExpressionError(f"{name} is a function: call it as {name}(...)")
        if name in (TIMER, SIM_TIME):  # (a scope's hint says why, and what to write)
            why = scope.hints.get(name, f"is not available {scope.where}")
            raise ExpressionError(f"{name!r} {why}")
        if name in scope.elsewhere:
            raise ExpressionError(
                f"{name!r} is not declared under `variables:`, so it is local to "
                f"{scope.elsewhere[name]}, which sets it: a variable that one state or leaf "
                f"sets and another reads must be declared (e.g. variables: {{{name}: 0}})"
            )
        if name in scope.hints:
            raise ExpressionError(f"{name!r} {scope.hints[name]}")
        if name.lower() == "nan":
            raise ExpressionError("nan is not a number: a value must be finite")
        raise ExpressionError(f"unknown name {name!r}{suggest(name, scope.known_names())}")

    def visit_Call(self, node: ast.Call) -> str:
        assert isinstance(node.func, ast.Name)
        name = node.func.id
        host = self.scope.name_functions.get(name)
        if host is not None:
            try:  # checks the name, which is what its error is about
                host.inline(node.args[0].value)  # type: ignore[attr-defined]
            except ExpressionError as exc:
                raise _at(exc, self.text, node.args[0]) from None
            self.names.add(name)
            return host.kind
        fn = FUNCTIONS.get(name)
        if fn is None:
            raise ExpressionError(
                f"unknown function {name!r}{suggest(name, FUNCTIONS)}; "
                f"available: {', '.join(sorted(FUNCTIONS))}"
            )
        n = len(node.args)
        if n < fn.min_args or (fn.max_args is not None and n > fn.max_args):
            raise ExpressionError(f"{name}() takes {fn.arity_text()}, got {n}")
        if fn.draw:
            if not self.scope.allow_draws:
                raise ExpressionError(
                    f"random draws like {name}() are not allowed {self.scope.where}"
                )
            self.draws = True
        for arg in node.args:
            self._number(arg, f"argument of {name}()")
        return NUMBER

    def _number(self, node: ast.AST, what: str) -> None:
        if self.visit(node) != NUMBER:
            error = ExpressionError(f"{what} must be a number, not a condition")
            raise _at(error, self.text, node)

    def _bool(self, node: ast.AST, what: str) -> None:
        if self.visit(node) != BOOL:
            error = ExpressionError(f"{what} must be a condition, not a number")
            raise _at(error, self.text, node)

    def visit_BinOp(self, node: ast.BinOp) -> str:
        self._number(node.left, "operand of arithmetic")
        self._number(node.right, "operand of arithmetic")
        return NUMBER

    def visit_UnaryOp(self, node: ast.UnaryOp) -> str:
        if isinstance(node.op, ast.Not):
            self._bool(node.operand, "operand of 'not'")
            return BOOL
        self._number(node.operand, "operand of a sign")
        return NUMBER

    def visit_BoolOp(self, node: ast.BoolOp) -> str:
        op = "and" if isinstance(node.op, ast.And) else "or"
        for value in node.values:
            self._bool(value, f"operand of '{op}'")
        return BOOL

    def visit_Compare(self, node: ast.Compare) -> str:
        kinds = {self.visit(node.left), *(self.visit(c) for c in node.comparators)}
        if len(kinds) > 1:
            raise ExpressionError("cannot compare a number with a condition")
        if BOOL in kinds and any(not isinstance(op, ast.Eq | ast.NotEq) for op in node.ops):
            raise ExpressionError("conditions can only be compared with == and !=")
        return BOOL

    def visit_IfExp(self, node: ast.IfExp) -> str:
        self._bool(node.test, "the test of 'if ... else'")
        a, b = self.visit(node.body), self.visit(node.orelse)
        if a != b:
            raise ExpressionError("both branches of 'if ... else' must have the same type")
        return a


class _Folder(_Placing, ast.NodeTransformer):
    """Replace constant names by values and fold subtrees that are pure constants."""

    def __init__(self, constants: dict[str, float], text: str | float | bool) -> None:
        self.constants = constants  # looked up before CONSTANTS; not copied (it may be large)
        self.text = text

    def visit_Name(self, node: ast.Name) -> ast.AST:
        value = self.constants.get(node.id, CONSTANTS.get(node.id))
        if value is not None:
            return ast.copy_location(ast.Constant(value), node)
        return node

    def generic_visit(self, node: ast.AST) -> ast.AST:
        node = super().generic_visit(node)
        if isinstance(node, ast.Constant | ast.Name) or not isinstance(node, ast.expr):
            return node
        if (
            isinstance(node, ast.BinOp)
            and isinstance(node.op, ast.Div | ast.Mod | ast.FloorDiv)
            and isinstance(node.right, ast.Constant)
            and node.right.value == 0
        ):
            raise ExpressionError("division by zero")  # would fail on the first tick
        if isinstance(node, ast.Call) and (
            node.func.id not in FUNCTIONS  # type: ignore[attr-defined]  # a name function
            or FUNCTIONS[node.func.id].draw  # type: ignore[attr-defined]
        ):
            return node
        children = [c for c in ast.iter_child_nodes(node) if isinstance(c, ast.expr)]
        if isinstance(node, ast.Call):
            children = list(node.args)
        if not all(isinstance(c, ast.Constant) for c in children):
            return node
        try:
            code = compile(ast.fix_missing_locations(ast.Expression(node)), "<fold>", "eval")
            value = eval(code, {"__builtins__": {}}, safe_functions())  # whitelisted AST only
        except ZeroDivisionError:
            raise ExpressionError("division by zero") from None
        except OverflowError:
            raise ExpressionError("number too large (overflow)") from None
        except Exception as exc:  # ValueError, TypeError; anything an extension raises
            raise ExpressionError(f"cannot be evaluated: {exc}") from None
        if isinstance(value, complex):  # `(-8) ** 0.5`: a negative base, fractional power
            what = "the result"
            if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
                what = f"({node.left.value!r}) ** {node.right.value!r}"  # type: ignore[attr-defined]
            raise ExpressionError(
                f"{what} is not a real number (a negative base to a fractional power)"
            )
        if not isinstance(value, int | float):  # an extension function returning junk
            raise ExpressionError(f"evaluates to {type(value).__name__}, not a number")
        if isinstance(value, float) and math.isnan(value):
            raise ExpressionError("evaluates to nan (not a number)")
        if isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        return ast.copy_location(ast.Constant(value), node)


@functools.lru_cache(maxsize=4096)
def _parsed(kind: type, text: str | float | bool, name_functions: frozenset[str]) -> ast.expr:
    """``parse``, once per text: a leaf used ten thousand times in a tree compiles its
    expressions ten thousand times (each use has its own timer). ``kind`` keeps 1, 1.0
    and True apart."""
    return parse(text, name_functions)


def _clone(node: ast.AST) -> ast.AST:
    """A copy of an expression tree (much faster than copy.deepcopy), with the nodes'
    places in the text (an error is placed at its node)."""
    fields = {}
    for name, value in ast.iter_fields(node):
        if isinstance(value, list):
            fields[name] = [_clone(v) if isinstance(v, ast.AST) else v for v in value]
        elif isinstance(value, ast.AST):
            fields[name] = _clone(value)
        else:
            fields[name] = value
    for name in node._attributes:
        if hasattr(node, name):
            fields[name] = getattr(node, name)
    return type(node)(**fields)


def _renamed(node: ast.AST, scope: Scope) -> ast.AST:
    """A copy of the folded tree over the generated code's locals: user names to locals,
    functions to their bound names. Builds new nodes (the folded tree is kept for the
    static analysis), without copy.deepcopy's generic, slow machinery."""
    if isinstance(node, ast.Name):
        name = node.id
        local = (
            scope.variables.get(name)
            or scope.sensors.get(name)
            or (scope.timer if name == TIMER else None)
            or (scope.sim_time if name == SIM_TIME else None)
        )
        return ast.Name(local or name, ast.Load())
    if isinstance(node, ast.Constant):
        # ast.unparse writes Constant(-2.0) bare, so `(-2) ** x` would become `-2.0 ** x`.
        if isinstance(node.value, float) and (node.value < 0 or math.copysign(1, node.value) < 0):
            return ast.UnaryOp(ast.USub(), ast.Constant(-node.value))
        return ast.Constant(node.value)
    if isinstance(node, ast.Call):
        host = scope.name_functions.get(node.func.id)  # type: ignore[attr-defined]
        if host is not None:
            return ast.parse(host.inline(node.args[0].value), mode="eval").body  # type: ignore[attr-defined]
        func = ast.Name(function_local(node.func.id), ast.Load())  # type: ignore[attr-defined]
        return ast.Call(func, [_renamed(a, scope) for a in node.args], [])
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
        # `**` may give a complex number: the bound real_pow turns that into an error.
        func = ast.Name(function_local("pow"), ast.Load())
        return ast.Call(func, [_renamed(node.left, scope), _renamed(node.right, scope)], [])
    fields = {}
    for name, value in ast.iter_fields(node):
        if isinstance(value, list):
            fields[name] = [_renamed(v, scope) if isinstance(v, ast.AST) else v for v in value]
        elif isinstance(value, ast.AST):
            fields[name] = _renamed(value, scope)
        else:
            fields[name] = value
    return type(node)(**fields)


def constant_number(
    value: str | float | bool,
    constants: dict[str, float] | None = None,
    where: str = "here",
    hints: dict[str, str] | None = None,
) -> float:
    """A finite number from a number or an expression over constants (no sensors, no time,
    no draws): the form every robot, sim and world setting takes. ``hints``: why a name
    that means something elsewhere (a sensor, a variable) cannot be used here."""
    scope = Scope(constants=constants or {}, hints=hints or {}, allow_draws=False, where=where)
    expr = compile_expr(value, scope, expect=NUMBER)
    if expr.constant is None or not math.isfinite(expr.constant):
        raise ExpressionError(f"must be a finite number, got {expr.text}")
    return float(expr.constant)


def function_local(name: str) -> str:
    """The local name a library function is bound to inside generated code."""
    return f"fn_{name}"


# A cycle longer than this is named by its ends: its message stays short however long
# the cycle (a file may hold tens of thousands of constants).
CYCLE_SHOWN = 12


def evaluate_constants(
    raw: dict[str, object],
) -> tuple[dict[str, float], dict[str, ExpressionError]]:
    """Resolve the constants section in dependency order.

    Returns (values, errors by constant name). Cycles and unknown names are errors.
    The walk is depth first with an explicit stack, not recursion: a chain of constants
    is as long as the file makes it.
    """
    values: dict[str, float] = {}
    errors: dict[str, ExpressionError] = {}
    trees: dict[str, ast.expr] = {}
    for name, text in raw.items():
        try:
            trees[name] = parse(text)  # type: ignore[arg-type]
        except ExpressionError as exc:
            errors[name] = exc
    deps = {
        name: sorted({n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and n.id in raw})
        for name, tree in trees.items()
    }
    done: set[str] = set()
    for root in trees:
        if root in done:
            continue
        # The path from root to the constant being resolved, and where each name is on it.
        path: list[str] = [root]
        at: dict[str, int] = {root: 0}
        pending: list[Iterator[str]] = [iter(deps[root])]
        while path:
            name = path[-1]
            for dep in pending[-1]:
                if dep not in trees or dep in done:
                    continue
                if dep in at:  # back on the path: a cycle closes at dep
                    if dep not in errors:
                        errors[dep] = ExpressionError(
                            "constants form a cycle: " + _cycle(path, at[dep])
                        )
                    continue
                at[dep] = len(path)
                path.append(dep)
                pending.append(iter(deps[dep]))
                break
            else:  # every dependency resolved (or found invalid): resolve name itself
                path.pop()
                pending.pop()
                del at[name]
                done.add(name)
                _resolve_constant(name, raw[name], deps[name], values, errors)
    return values, errors


def _cycle(path: list[str], start: int) -> str:
    """The cycle ``path[start:]`` back to its start, as ``A -> B -> A``."""
    names = [*path[start : start + CYCLE_SHOWN], path[start]]
    more = len(path) - start - CYCLE_SHOWN
    if more > 0:
        half = CYCLE_SHOWN // 2
        names = [
            *path[start : start + half],
            f"... ({more} more) ...",
            *path[len(path) - half :],
            path[start],
        ]
    return " -> ".join(names)


def _resolve_constant(
    name: str,
    text: object,
    deps: list[str],
    values: dict[str, float],
    errors: dict[str, ExpressionError],
) -> None:
    """Evaluate one constant whose dependencies are resolved: into values, or errors."""
    if name in errors:
        return
    bad = [d for d in deps if d in errors]
    if bad:
        errors[name] = ExpressionError(f"depends on constant {bad[0]!r}, which is invalid")
        return
    # Only its dependencies: a scope of every constant would make n constants cost n².
    scope = Scope(constants={d: values[d] for d in deps}, allow_draws=False, where="in constants")
    try:
        expr = compile_expr(text, scope, expect=NUMBER)  # type: ignore[arg-type]
    except ExpressionError:
        try:  # the message names the constants resolved so far (did you mean ...?)
            scope = Scope(constants=dict(values), allow_draws=False, where="in constants")
            expr = compile_expr(text, scope, expect=NUMBER)  # type: ignore[arg-type]
        except ExpressionError as exc:
            errors[name] = exc
            return
    if expr.constant is None:
        errors[name] = ExpressionError("a constant must not depend on sensors, time or draws")
        return
    values[name] = float(expr.constant)
