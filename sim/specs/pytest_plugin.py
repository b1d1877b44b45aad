"""pytest plugin (entry point ``pytest11``): ``pytest`` collects ``*.spec.yaml`` files and
behavior files' ``expect:`` blocks, one test item per expectation. A file's runs are made
once, when its first item runs, and serve all its items; a failing item shows the
counterexample and its replay command.

``--roombactl-behavior FILE`` (repeatable) checks every spec against each FILE in place of
its own behavior, as ``roombactl test --behavior`` does: one item per expectation and
behavior, ``NAME[FILE]``. A pair that is invalid (a broken submission) is one failing item
with its diagnostics, so that the file's other pairs still run."""

from __future__ import annotations

import os

import pytest
from roombactl.engine.errors import BehaviorFileError
from roombactl.engine.inputs import PYTEST_OPTIONS, Naming

from .collect import collected

OPTION = PYTEST_OPTIONS["behavior"]


def pytest_addoption(parser):
    parser.getgroup("roombactl").addoption(
        OPTION,
        action="append",
        default=[],
        metavar="FILE",
        help="check every spec against this behavior file in place of its own (repeatable),"
        " as roombactl test --behavior",
    )


def pytest_collect_file(parent, file_path):
    """The files ``roombactl test`` takes (collect.collected): a file named on the
    command line by the named rule, else pytest would stop the session at it, "not
    found"."""
    if collected(file_path, named=parent.session.isinitpath(file_path)):
        return SpecFile.from_parent(parent, path=file_path)
    return None


class SpecFailure(Exception):
    """An expectation does not hold; its text is the report's."""


class SpecFile(pytest.File):
    def collect(self):
        from .validate import cached_spec

        # By its path from here, as the files it names are (a spec's behavior, its parts)
        # and as `roombactl test` names it: not pytest's absolute one.
        path = os.path.relpath(self.path)
        self._sessions: dict = {}
        given = list(dict.fromkeys(os.path.relpath(b) for b in self.config.getoption(OPTION)))
        if not given:
            spec = cached_spec(path)  # (invalid: a collection error, located)
            for exp in spec.expectations:
                yield SpecItem.from_parent(self, name=exp.name, exp=exp, spec=spec)
            return
        for behavior in given:
            try:
                spec = cached_spec(path, behavior, Naming.PYTEST)
            except BehaviorFileError as exc:
                yield InvalidPair.from_parent(self, name=f"[{behavior}]", error=exc)
                continue
            for exp in spec.expectations:
                yield SpecItem.from_parent(self, name=f"{exp.name}[{behavior}]", exp=exp, spec=spec)

    def session_results(self, spec):
        """The runs of one spec (this file against one behavior), made once."""
        if id(spec) not in self._sessions:
            from .session import Session, run_specs

            self._sessions[id(spec)] = (spec, run_specs(Session([spec])))
        return self._sessions[id(spec)][1]

    def repr_failure(self, excinfo):
        if isinstance(excinfo.value, BehaviorFileError):
            return str(excinfo.value)
        return super().repr_failure(excinfo)


class InvalidPair(pytest.Item):
    """A spec and a given behavior that are not valid together: fails with the
    diagnostics, one located line each."""

    def __init__(self, *, error: BehaviorFileError, **kwargs) -> None:
        super().__init__(**kwargs)
        self.error = error

    def runtest(self) -> None:
        raise self.error

    def repr_failure(self, excinfo, style=None):
        return str(excinfo.value)

    def reportinfo(self):
        return self.path, None, f"spec: {self.name}"


class SpecItem(pytest.Item):
    def __init__(self, *, exp, spec, **kwargs) -> None:
        super().__init__(**kwargs)
        self.exp, self.spec = exp, spec

    def runtest(self) -> None:
        from .report import figure

        session = self.parent.session_results(self.spec)
        verdict = next(v for v in session.verdicts if v.exp.index == self.exp.index)
        if verdict.passed:
            return
        lines = [f"{self.exp.name}: {figure(verdict)}"]
        for cx in session.counterexamples.get(id(verdict), []):
            lines.append(f"seed {cx.seed}: {cx.message}")
            lines.append(f"replay: {cx.trace_command}")
            lines.append(f"see it: {cx.plot_command}")
        raise SpecFailure("\n".join(lines))

    def repr_failure(self, excinfo, style=None):
        if isinstance(excinfo.value, SpecFailure):
            return str(excinfo.value)
        return super().repr_failure(excinfo)

    def reportinfo(self):
        return self.path, self.exp.line - 1, f"spec: {self.exp.name}"
