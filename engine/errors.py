"""The one exceptions module: every failure a user can cause is a located Diagnostic."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

__all__ = [
    "WHOLE_FILE",
    "BehaviorFileError",
    "Diagnostic",
    "ExecutorLost",
    "RoombactlError",
    "SimulationError",
    "UsageError",
    "in_reading_order",
]

# The path of a diagnostic about a file as a whole, or its top level (empty, binary, not
# a mapping, a second document): every diagnostic has a path part, so that a script
# splitting ``FILE:LINE:COL: path: message`` on ": " never takes the message for a path.
WHOLE_FILE = "(file)"


def printable(text: str) -> str:
    """``text`` with every non-printable character escaped (``\\n``, ``\\x1b``, ``\\u202e``):
    text from a file or a path is data, so it can neither break a diagnostic into
    several lines nor send escape sequences to a terminal. Idempotent."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else _escape(c) for c in text)


def _escape(char: str) -> str:
    named = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}.get(char)
    if named:
        return named
    code = ord(char)
    if code < 0x100:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


@dataclass(frozen=True, order=True)
class Diagnostic:
    """One finding about a behavior or world file, rendered as ``FILE:LINE:COL: path: message``.

    ``line`` and ``col`` are 1-based; 0 means "the whole file" (e.g. it could not be read).
    An empty ``path`` is the file as a whole: it becomes WHOLE_FILE.
    Every text field is made printable on construction (see ``printable``), so whatever
    renders a diagnostic, it is one line with no control characters.
    """

    file: str
    line: int
    col: int
    path: str
    message: str
    severity: str = "error"  # "error" or "warning"
    check: str = ""  # the static check's name for warnings, e.g. "unreachable-state"
    # Where the file was included from, innermost first: ("main.yaml:12:7", ...). Shown
    # at the end of the same line, so that a diagnostic stays one line.
    chain: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.path:
            object.__setattr__(self, "path", WHOLE_FILE)
        for name in ("file", "path", "message", "check"):
            value = getattr(self, name)
            clean = printable(str(value))
            if clean is not value:
                object.__setattr__(self, name, clean)
        if any(not c.isprintable() for c in self.chain):
            object.__setattr__(self, "chain", tuple(printable(c) for c in self.chain))

    @property
    def finding(self) -> tuple:
        """What was found and where, whichever way it was included: a file included
        several times reports each of its findings once."""
        return (self.file, self.line, self.col, self.path, self.message, self.severity)

    @property
    def place(self) -> tuple[tuple[str, int, int], ...]:
        """Where a reader meets this finding, outermost first: the top file's place of the
        outermost include, then each inner include's, then the finding's own place."""
        outer = tuple(_place(where) for where in reversed(self.chain))
        return (*outer, (self.file, self.line, self.col))

    def included_from(self, where: str) -> Diagnostic:
        """This diagnostic, found in a file included at ``where`` (FILE:LINE:COL)."""
        return Diagnostic(
            self.file,
            self.line,
            self.col,
            self.path,
            self.message,
            self.severity,
            self.check,
            (*self.chain, where),
        )

    def render(self) -> str:
        where = f"{self.file}:{self.line}:{self.col}"
        what = f"{self.path}: {self.message}"
        tag = f" [{self.check}]" if self.check else ""
        prefix = "warning: " if self.severity == "warning" else ""
        chain = f" (included from {', from '.join(self.chain)})" if self.chain else ""
        return f"{where}: {prefix}{what}{tag}{chain}"

    def to_json(self) -> dict:
        return {
            "file": self.file,
            "line": self.line,
            "col": self.col,
            "path": self.path,
            "message": self.message,
            "severity": self.severity,
            "check": self.check,
            **({"included_from": list(self.chain)} if self.chain else {}),
        }


def _place(where: str) -> tuple[str, int, int]:
    """``FILE:LINE:COL`` (an include chain's entry) as a sortable place."""
    file, line, col = where.rsplit(":", 2)
    return file, int(line), int(col)


def in_reading_order(diagnostics: Iterable[Diagnostic]) -> list[Diagnostic]:
    """Each diagnostic once, in the order a reader meets them: by line and column, a
    finding in an included file where its include is written (so each instance of a file
    included several times in include order). The message breaks ties, for a
    deterministic output."""
    return sorted(set(diagnostics), key=lambda d: (d.place, d))


class RoombactlError(Exception):
    """Base class of every error roombactl raises on purpose."""


class _TextError(RoombactlError):
    """An error whose message (often quoting the user's input) is made printable."""

    def __init__(self, message: str = "") -> None:
        super().__init__(printable(str(message)))


@dataclass
class BehaviorFileError(RoombactlError):
    """A file failed loading or validation; carries every diagnostic found, not just the first."""

    diagnostics: list[Diagnostic] = field(default_factory=list)

    def __str__(self) -> str:
        return "\n".join(d.render() for d in self.diagnostics)


class UsageError(_TextError):
    """A bad option value (e.g. ``--set`` of an unknown constant); the CLI exits with 2."""


class ExecutorLost(_TextError):
    """The workers or the scheduler of a comparison or sweep went away in the middle of the
    work (sim.executors): not the behavior's doing, so nothing to locate. The CLI stops on
    it as on a Ctrl-C, with the figures of the runs folded in so far, marked partial (and
    ``--out`` kept, ended by its partial trailer), but with exit code 1 and one line
    ``Error: lost ...``. The Python API's ``compare`` raises it."""


class SimulationError(RoombactlError):
    """The behavior failed while running, e.g. a division by zero in an expression.

    As data: ``diagnostic`` (file, line, column, path and message of the expression that
    failed), ``time`` (simulated seconds) and ``active`` (the running state or leaf).
    Built from a plain message, it has no place (its diagnostic's file is empty)."""

    def __init__(
        self, diagnostic: Diagnostic | str, *, time: float | None = None, active: str = ""
    ) -> None:
        if isinstance(diagnostic, str):
            diagnostic = Diagnostic("", 0, 0, "", diagnostic)
        self.diagnostic, self.time, self.active = diagnostic, time, active
        super().__init__(str(self))

    def __str__(self) -> str:
        # One line either way: ``FILE:LINE:COL: path: message`` where it failed, or the
        # message alone without a place (not ``:0:0: (file): message``, a fake one).
        if not self.diagnostic.file:
            return self.diagnostic.message
        return self.diagnostic.render()

    def to_json(self) -> dict:
        return {**self.diagnostic.to_json(), "time": self.time, "active": self.active}
