"""The one exceptions module: every failure a user can cause is a located Diagnostic."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["BehaviorFileError", "Diagnostic", "RoombactlError", "SimulationError", "UsageError"]


@dataclass(frozen=True, order=True)
class Diagnostic:
    """One finding about a behavior or world file, rendered as ``FILE:LINE:COL: path: message``.

    ``line`` and ``col`` are 1-based; 0 means "the whole file" (e.g. it could not be read).
    """

    file: str
    line: int
    col: int
    path: str
    message: str
    severity: str = "error"  # "error" or "warning"
    check: str = ""  # the static check's name for warnings, e.g. "unreachable-state"

    def render(self) -> str:
        where = f"{self.file}:{self.line}:{self.col}"
        what = f"{self.path}: {self.message}" if self.path else self.message
        tag = f" [{self.check}]" if self.check else ""
        prefix = "warning: " if self.severity == "warning" else ""
        return f"{where}: {prefix}{what}{tag}"

    def to_json(self) -> dict:
        return {
            "file": self.file,
            "line": self.line,
            "col": self.col,
            "path": self.path,
            "message": self.message,
            "severity": self.severity,
            "check": self.check,
        }


class RoombactlError(Exception):
    """Base class of every error roombactl raises on purpose."""


@dataclass
class BehaviorFileError(RoombactlError):
    """A file failed loading or validation; carries every diagnostic found, not just the first."""

    diagnostics: list[Diagnostic] = field(default_factory=list)

    def __str__(self) -> str:
        return "\n".join(d.render() for d in self.diagnostics)


class UsageError(RoombactlError):
    """A bad option value (e.g. ``--set`` of an unknown constant); the CLI exits with 2."""


class SimulationError(RoombactlError):
    """The behavior failed while running, e.g. a division by zero in an expression."""
