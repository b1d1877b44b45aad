"""What every compiled behavior provides, and the small helpers both code generators use."""

from __future__ import annotations

import functools
import json
import types
from dataclasses import dataclass, field

from .. import ir
from ..compose import Origin, origin
from ..errors import SimulationError
from ..expressions import function_local
from ..library import BOOL, FUNCTIONS, OPERATOR_FUNCTIONS, checked_function

RUNNING, SUCCESS, FAILURE = 0, 1, 2
STATUS_NAMES = ("RUNNING", "SUCCESS", "FAILURE")


@dataclass
class CompiledBehavior:
    """The tick as source lines plus what a runner needs to host it.

    Contract with the host: before ``init`` it defines the sensor locals, ``v = w = 0.0``,
    ``entries = [0] * len(names)`` and ``nev = 0``; the ``fn_*`` functions are bound
    (``bind_functions``). ``tick`` reads sensors and writes ``v``, ``w`` and the local named
    ``active_local``. Each fired transition / finished leaf adds 1 to ``nev``; with events
    on, its code is appended to the list ``EV`` (labels in ``event_labels``).
    """

    kind: str
    name: str
    names: list[str]  # by active code: state names, or tree paths by node index
    is_leaf: list[bool]  # which names can be active (states; BT leaves)
    init: list[str]
    tick: list[str]
    active_local: str
    status_local: str | None  # BT: the root's status after the tick (0 running)
    event_labels: list[str]
    # Beside each label, the path of what it is of (a transition's state, a leaf's tree
    # path; in a machine leaf or a state's tree, prefixed by its path): labels alone
    # are the same for two instances of one leaf.
    event_owners: list[str]
    functions: frozenset[str]
    draws: frozenset[str]  # random.Random methods the behavior calls
    reads_time: bool
    sensors_read: frozenset[str]
    initial_active: int  # active code before the first tick (-1: nothing yet)
    behavior: ir.Behavior = field(repr=False)
    # FSM: (source, target) names of each event label, so a saved trace's state changes
    # can be explained again when it is replayed.
    event_edges: list[tuple[str, str]] = field(default_factory=list)
    # FSM with top-level final states: the local that is 1 (success) or 2 (failure) once
    # one is entered, which ends the run after that step; None: the run has no end.
    finished_local: str | None = None


def compile_source(source: str, filename: str, behavior: ir.Behavior):
    """``compile(source)`` for a host of generated code. Anything too big for Python's
    compiler (it recurses per nesting level) is a located error, never a traceback."""
    try:
        return _compiled(source, filename)
    except (RecursionError, MemoryError, SyntaxError, ValueError) as exc:
        reason = getattr(exc, "msg", None) or str(exc) or type(exc).__name__
        raise SimulationError(too_big_for_python(behavior, reason)) from None


@functools.lru_cache(maxsize=8)
def _compiled(source: str, filename: str) -> types.CodeType:
    # Once per source in a process, while it is among the last few: every run of a
    # behavior generates the same loop source, and compiling it cost each ``api.run``
    # about 1 ms (most of a short run's). A code object is never changed by running it.
    return compile(source, filename, "exec")


def too_big_for_python(behavior: ir.Behavior, reason: str):
    """The located error of code Python's compiler refuses (``reason``: its message)."""
    message = f"the behavior is too big to compile ({reason}): split it into smaller ones"
    return behavior.source.diagnostic((), message)


def bind_functions(compiled: CompiledBehavior, rng, *, checked: bool = True) -> dict[str, object]:
    """The globals the generated code needs: library functions, draws bound to ``rng``.
    ``checked``: the ones that can fail, failing in the product's words (slower: see
    library.CHECKED_FUNCTIONS); else the bare ones."""
    out: dict[str, object] = {function_local(name): fn for name, fn in OPERATOR_FUNCTIONS.items()}
    for name in compiled.functions:
        fn = FUNCTIONS[name]
        if fn.draw:
            out[function_local(name)] = getattr(rng, fn.draw)
        else:
            out[function_local(name)] = checked_function(name) if checked else fn.impl
    return out


def used_functions(exprs) -> tuple[frozenset[str], frozenset[str]]:
    import ast

    names: set[str] = set()
    for expr in exprs:
        if expr is None:
            continue
        for node in ast.walk(expr.tree):
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                names.add(node.func.id)
    draws = {FUNCTIONS[n].draw for n in names if FUNCTIONS[n].draw}
    return frozenset(names), frozenset(draws)


ORIGIN = "# yaml "  # the comment that says which YAML line the code below comes from
# ...followed by this and the file, for a line of an included file, and by this and
# each place of its include chain, innermost first (a run-time error's "included from").
# Spaces, as the rest of the comment: a YAML path is identifiers and dots, never " @ ";
# a file name holding it is written as a JSON string (``origin_part``).
ORIGIN_FILE = " @ "


def origin_part(text: str) -> str:
    """A file (or FILE:LINE:COL) as an origin comment writes it: as it is, unless it holds
    the separator or starts with a quote, then as a JSON string (``origin_in`` reads both)."""
    return json.dumps(text) if ORIGIN_FILE in text or text.startswith('"') else text


def _origin_parts(rest: str) -> list[str]:
    """The files after an origin comment's path (``rest`` starts at the first separator)."""
    parts = []
    while rest.startswith(ORIGIN_FILE):
        rest = rest[len(ORIGIN_FILE) :]
        if rest.startswith('"'):
            value, end = json.JSONDecoder().raw_decode(rest)
            parts.append(value)
            rest = rest[end:]
        else:
            value, sep, tail = rest.partition(ORIGIN_FILE)
            parts.append(value)
            rest = sep + tail
    return parts


# The most code one behavior compiles to, checked as it is written (``Writer``): some
# behaviors within the file limits compile to code that grows with the product of their
# parts (a compound state with history, entered by each of its hundreds of children,
# enters each of them anew). 500,000 lines is four times a 5,000-state FSM's 124,000
# (benchmarks/big_fsm.py; 10.6 MB; CPython compiles and runs it in 0.3 GB) and a thousand
# times the biggest shipped behavior's; past it CPython's compile takes gigabytes. The
# characters are bounded too: a line holds at most an expression (and its indent).
MAX_CODE_LINES = 500_000
MAX_CODE_CHARS = 50_000_000
EVENT_LINE = "EV.append("  # what records an event in a trace (``CompiledBehavior``)


class CodeTooBig(Exception):
    """A ``Writer`` went past MAX_CODE_LINES or MAX_CODE_CHARS. ``at`` is (source, path) of
    the outermost machine leaf the code was in (None: the behavior itself)."""

    def __init__(self) -> None:
        super().__init__()
        self.at: tuple | None = None


def too_big_diagnostic(behavior: ir.Behavior, exc: CodeTooBig):
    """The located error of a behavior whose code went past its limit, at the machine
    leaf it was in, or at the behavior."""
    source, path = exc.at or (behavior.source, ())
    place = " (past it in this machine leaf's code)" if exc.at else ""
    return source.diagnostic(
        path,
        f"the behavior is too big to compile: its compiled code is over its limit of"
        f" {MAX_CODE_LINES:,} lines (or {MAX_CODE_CHARS // 1_000_000} MB){place}: split it"
        " into smaller ones",
    )


class Writer:
    """Indented source lines. With a source map, ``where`` writes a comment giving the YAML
    line, column and path the next lines come from (read back by ``origin_of``). Each
    writer stops at MAX_CODE_LINES (CodeTooBig): code is never built past it, and what a
    writer holds is spliced whole into its host's, so this bounds the behavior's code."""

    def __init__(self, source=None) -> None:
        self.lines: list[str] = []
        self.depth = 0
        self.source = source
        self.counted = self.chars = 0  # lines and characters, against the limits

    def where(self, path) -> None:
        if self.source is not None and path:
            at = origin(self.source, path)
            text = f"{ORIGIN}{at.line}:{at.col} {at.text}"
            if at.file != self.source.file or at.chain:  # in an included file: say which
                text += ORIGIN_FILE + origin_part(at.file) + chain_suffix(at.chain)
            self(text)

    def __call__(self, line: str) -> None:
        line = "    " * self.depth + line
        self.lines.append(line)
        # A trace's event lines (events on) are not counted: the code fits with them if and
        # only if it fits without, so that the check made once (sim.api.prepare, events
        # off) holds for every later compile of the behavior.
        if not line.lstrip().startswith(EVENT_LINE):
            self.counted += 1
            self.chars += len(line)
            if self.chars > MAX_CODE_CHARS or self.counted > MAX_CODE_LINES:
                raise CodeTooBig

    def block(self, header: str) -> _Block:
        return _Block(self, header)


class _Block:
    """``with writer.block("if x:"):`` writes the header and indents its body (one class,
    not one per block: big machines write tens of thousands of blocks)."""

    __slots__ = ("header", "writer")

    def __init__(self, writer: Writer, header: str) -> None:
        self.writer, self.header = writer, header

    def __enter__(self) -> None:
        self.writer(self.header)
        self.writer.depth += 1

    def __exit__(self, *exc: object) -> None:
        writer = self.writer
        if writer.lines[-1].rstrip().endswith(":"):
            writer("pass")
        writer.depth -= 1


def emit_assigns(out: Writer, assigns: list[ir.Assign]) -> None:
    for a in assigns:
        out.where(a.path)
        out(f"{a.local} = {a.expr.source}")


# The local each drive's code sets after its command: which drive set the command last, so
# that a host's check of a command that is not a number (after the tick) is located at the
# drive's expression (contract.runtime_error). Numbered once the code is whole
# (``number_drives``); a store per drive run, which the compiled loop never reads.
DRIVE_LOCAL = "drive_"
_DRIVE_SET = f"{DRIVE_LOCAL} = "


def emit_drive(out: Writer, drive: ir.Drive | None) -> None:
    if drive is not None:
        out.where((*drive.path, "linear"))
        out(f"v = {drive.linear.source}")
        out.where((*drive.path, "angular"))
        out(f"w = {drive.angular.source}")
        out(f"{_DRIVE_SET}0")


def number_drives(compiled: CompiledBehavior) -> None:
    """Give each drive's ``DRIVE_LOCAL`` line its own number, in the order of the code
    (init, then tick): spliced machines and trees write theirs as any drive does."""
    number = 0
    for lines in (compiled.init, compiled.tick):
        for i, line in enumerate(lines):
            if line.lstrip().startswith(_DRIVE_SET):
                number += 1
                lines[i] = line[: line.index(_DRIVE_SET)] + f"{_DRIVE_SET}{number}"


def drive_origin(lines: list[str], number: int, command: str) -> Origin | None:
    """Where the drive that set ``command`` (``v`` or ``w``) last comes from: the origin
    of the line setting it above the drive's ``DRIVE_LOCAL = number`` line."""
    marker = f"{_DRIVE_SET}{number}"
    for i, line in enumerate(lines):
        if line.strip() == marker:
            while i > 0 and not lines[i].lstrip().startswith(f"{command} = "):
                i -= 1
            return origin_in(lines, i + 1)
    return None


def chain_suffix(chain: tuple[str, ...]) -> str:
    """An origin comment's include chain (innermost first), after its file."""
    return "".join(ORIGIN_FILE + origin_part(where) for where in chain)


def origin_of(lines: list[str], lineno: int) -> tuple[int, int, str] | None:
    """The YAML (line, col, path) of generated line ``lineno`` (1-based): the nearest
    ``where`` comment above it. (``origin_in`` also says which file.)"""
    found = origin_in(lines, lineno)
    return (found.line, found.col, found.text) if found else None


def origin_in(lines: list[str], lineno: int) -> Origin | None:
    """Where generated line ``lineno`` comes from: the file ("" for the top file), place,
    path and include chain its nearest origin comment gives."""
    for text in reversed(lines[: max(0, lineno)]):
        text = text.strip()
        if text.startswith(ORIGIN):
            text, sep, rest = text.partition(ORIGIN_FILE)
            files = _origin_parts(sep + rest)
            place, _, path = text.removeprefix(ORIGIN).partition(" ")
            line, _, col = place.partition(":")
            file = files[0] if files else ""
            return Origin(file, int(line), int(col), path.strip(), tuple(files[1:]))
    return None


def emit_hook(out: Writer, hook: ir.Hook) -> None:
    """A lifecycle hook: its assignments in order, then its drive (which may read them)."""
    emit_assigns(out, hook.assigns)
    emit_drive(out, hook.drive)


def variables_init(behavior: ir.Behavior) -> Writer:
    """The start of every behavior's init: all its variables, locals at 0, then the
    behavior-wide ones at their initial values."""
    init = Writer(behavior.source)  # (its expressions fail located, as the tick's do)
    for local in behavior.locals:
        init(f"{local} = {'False' if behavior.local_kinds.get(local) == BOOL else '0.0'}")
    emit_assigns(init, behavior.variables)
    return init


def variables_end(compiled: CompiledBehavior) -> int:
    """How many of ``compiled.init``'s first lines are ``variables_init``'s: where a host's
    code that must run after the variables' initial values and before the initial state's
    entry goes. Checked, not assumed: an init that does not start with them is a compiler's
    bug, and splitting it by count would put that code in the wrong place unseen."""
    own = variables_init(compiled.behavior).lines
    if compiled.init[: len(own)] != own:
        raise AssertionError(
            f"{compiled.name}: the compiled init does not start with its variables"
        )
    return len(own)
