"""How an error names what was given from outside a behavior file: the command line's
option (``--set NAME=VALUE``) or the Python API's parameter (``overrides['NAME']='VALUE'``).

A Python caller never typed ``--set``. So a mistake in such an input is found with a
message that does not name it (``Bad.problem``), and whoever took the input names it:
the CLI and the API by their ``Naming``, a spec by locating the problem at its own key.
``InputError`` carries the bad inputs, however deep in the engine they were found, so
that the caller that reports them can name them its way (``renamed``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import Enum
from typing import ParamSpec, TypeVar

from .errors import UsageError

# Each input: the CLI's option and the API's parameter.
PARAMETERS = {
    "set": ("--set", "overrides"),
    "vars": ("--vars", "variables"),
    "world": ("--world", "world"),
    "engine": ("--engine", "engine"),
    "ignore": ("--ignore", "ignore"),
    "kind": ("--kind", "kind"),
    "format": ("--format", "format"),
    "executor": ("--executor", "executor"),
    "jobs": ("--jobs", "jobs"),
    "chunk": ("--chunk", "chunk"),
    "cell": ("--cell", "cell"),
    "coverage": ("--cell", "coverage"),  # (run's coverage= is a cell size, or True)
    "vary": ("--vary", "vary"),
    "behavior": ("--behavior", "behavior"),  # (test's, in place of a spec's behavior:)
}

# The pytest plugin's spelling of an option (sim.specs.pytest_plugin): prefixed, as
# another plugin may take the bare name.
PYTEST_OPTIONS = {"behavior": "--roombactl-behavior"}


class _Nothing(Enum):
    NOTHING = "nothing"


# "No value given" for Bad.value (None is a value a Python caller can give: engine=None).
NOTHING = _Nothing.NOTHING


@dataclass(frozen=True)
class Bad:
    """One mistake in an input: ``problem`` says why, without naming the input."""

    input: str  # a key of PARAMETERS
    problem: str
    # Where in the input: a constant's name (a mapping's key), or a position in a list.
    key: str | int | None = None
    # What was given there, when that is what is wrong (a constant's value, a variable's
    # name, a world, an engine); NOTHING when the key itself is (an unknown constant).
    value: object = NOTHING
    other: str | None = None  # another input the problem is about, named before it
    instead: str | None = None  # a value of this input that would do, offered after it


class Naming(Enum):
    """Who took the inputs, and so how an error names them."""

    CLI = "cli"
    API = "api"
    PYTEST = "pytest"  # the pytest plugin's options: the CLI's, under its own names

    def of(
        self,
        input: str,
        key: str | int | None = None,
        value: object = NOTHING,
        *,
        bare: bool = False,
    ) -> str:
        """The input as this caller's user wrote it: ``--set NAME=VALUE`` on the command
        line (its option and the text after it), ``overrides['NAME']='VALUE'`` in Python
        (its parameter, the item and the value, as Python spells them; ``world=`` for the
        parameter to give, ``bare``: ``variables`` for one named in a sentence)."""
        option, parameter = PARAMETERS[input]
        if self is Naming.PYTEST:
            option = PYTEST_OPTIONS.get(input, option)
        if self is Naming.API:
            item = f"[{key!r}]" if key is not None else ""
            given = f"={value!r}" if value is not NOTHING else ("" if item or bare else "=")
            return f"{parameter}{item}{given}"
        if input in ("set", "vary") and key is not None:
            return f"{option} {key}" + (f"={value}" if value is not NOTHING else "")
        if input == "world" or value is NOTHING:  # (--world's value is in the problem)
            return option
        return f"{option} {value}"

    def say(self, bad: Bad) -> str:
        """One mistake, named this caller's way: ``NAME: PROBLEM``."""
        other = f"{self.of(bad.other, bare=True)} " if bad.other else ""
        instead = f" (use {self.of(bad.input, value=bad.instead)})" if bad.instead else ""
        return f"{self.of(bad.input, bad.key, bad.value)}: {other}{bad.problem}{instead}"


class InputError(UsageError):
    """Mistakes in inputs given from outside a file, all of them (``bads``); its text
    names them as ``naming`` says (the CLI's, unless a caller renames it)."""

    def __init__(self, bads: Sequence[Bad], naming: Naming = Naming.CLI) -> None:
        self.bads, self.naming = tuple(bads), naming
        super().__init__("; ".join(naming.say(bad) for bad in self.bads))

    def renamed(self, naming: Naming) -> InputError:
        return InputError(self.bads, naming)

    def problems(self, input: str) -> list[Bad]:
        return [bad for bad in self.bads if bad.input == input]

    def __reduce__(self):  # (a worker's error crosses to the parent process whole)
        return (InputError, (self.bads, self.naming))


def problem(input: str, text: str, **where) -> InputError:
    """One mistake in ``input`` (see Bad), as an error to raise."""
    return InputError([Bad(input, text, **where)])


_P = ParamSpec("_P")
_R = TypeVar("_R")


def api_names(call: Callable[_P, _R]) -> Callable[_P, _R]:
    """A function of the Python API, whose mistakes in inputs name its parameters
    (``overrides['NAME']``), not the CLI's options: however deep they were found, they
    leave the API so."""

    @functools.wraps(call)
    def named(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        try:
            return call(*args, **kwargs)
        except InputError as exc:
            raise exc.renamed(Naming.API) from None

    return named


__all__ = ["NOTHING", "PARAMETERS", "Bad", "InputError", "Naming", "api_names", "problem"]
