"""Static analysis of a checked behavior: warnings about states, transitions and tree
branches that can never matter, before anything runs.

>>> from engine.validate import validate_file
>>> from engine.analysis import analyze
>>> [d.render() for d in analyze(validate_file("behaviors/fsm.yaml"))]
[]

Every finding is a ``Diagnostic`` with ``severity="warning"`` and the check's name. A
behavior silences a check with ``ignore: {check-name: reason}``; callers can silence more
with ``ignore=``. Names in the file's ``ignore`` that are not checks are errors.
"""

from __future__ import annotations

from collections.abc import Iterable

from .. import inputs, ir
from ..errors import Diagnostic, in_reading_order
from ..expressions import suggest
from ..loader import paused_gc
from .base import CHECKS, Findings
from .bt_checks import check_bt
from .commands import check_commands
from .fsm_checks import check_fsm
from .subtrees import check_subtrees
from .timers import check_timers
from .usage import check_usage

__all__ = ["CHECKS", "analyze", "check_names"]


def analyze(behavior: ir.Behavior, *, ignore: Iterable[str] = ()) -> list[Diagnostic]:
    """Warnings for ``behavior`` (in reading order, without the silenced checks); or, if
    the file's own ``ignore`` names an unknown check or gives no reason, an error for each
    such name and no warnings."""
    with paused_gc():  # a big machine's checks allocate a lot (see loader.paused_gc)
        return _analyze(behavior, ignore)


def _analyze(behavior: ir.Behavior, ignore: Iterable[str]) -> list[Diagnostic]:
    errors = _ignore_errors(behavior)
    if errors:  # the checks run on a file otherwise valid: a bad entry silences nothing
        return in_reading_order(errors)
    found = Findings(behavior)
    if behavior.fsm is not None:
        check_fsm(behavior, found)
    if behavior.tree is not None:
        check_bt(behavior, found)
    check_timers(behavior, found)
    check_commands(behavior, found)
    check_usage(behavior, found)
    check_subtrees(behavior, found)
    silenced = set(ignore) | set(behavior.ignore)
    return in_reading_order(d for d in found.items if d.check not in silenced)


def check_names(names: Iterable[str]) -> list[str]:
    """Validate check names given from outside a file (``--ignore``, ``ignore=``); raises
    engine.inputs.InputError with a hint."""
    names = list(names)
    for i, name in enumerate(names):
        if name not in CHECKS:
            raise inputs.problem(
                "ignore",
                f"unknown check{suggest(name, CHECKS)}; checks: {', '.join(CHECKS)}",
                key=i,
                value=name,
            )
    return names


def _ignore_errors(behavior: ir.Behavior) -> list[Diagnostic]:
    out = []
    for name, reason in behavior.ignore.items():
        path = ("ignore", name)
        if name not in CHECKS:
            out.append(
                behavior.source.diagnostic(
                    path,
                    f"unknown check {name!r}{suggest(name, CHECKS)}; checks: {', '.join(CHECKS)}",
                    key=True,
                )
            )
        elif not str(reason).strip():
            out.append(
                behavior.source.diagnostic(
                    path, f"say why {name} is silenced: {{{name}: <reason>}}", key=True
                )
            )
    return out
