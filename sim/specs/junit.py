"""JUnit XML for CI systems: one testsuite per spec file (per spec and behavior, with
``--behavior``), one testcase per expectation; after them, one testsuite per invalid spec
holding an ``<error>``."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Mapping, Sequence

from roombactl.engine.errors import Diagnostic

from .report import errored, figure
from .runner import Verdict

ROOT_NAME = "roombactl test"


def junit_xml(
    verdicts: list[Verdict],
    counterexamples: dict,
    invalid: Mapping[str, Sequence[Diagnostic]] | None = None,
    files: Mapping[str, str] | None = None,
) -> str:
    """``invalid``: the diagnostics of each invalid spec, by its label; ``files``: the spec
    file of each label that is not a file's name itself (``--behavior``)."""
    root = ET.Element("testsuites", name=ROOT_NAME)
    suites: dict[str, ET.Element] = {}
    totals = {"tests": 0, "failures": 0, "errors": 0}
    for v in verdicts:
        label = v.spec.label
        suite = suites.get(label)
        if suite is None:
            suite = suites[label] = ET.SubElement(
                root, "testsuite", name=label, tests="0", failures="0", errors="0"
            )
        suite.set("tests", str(int(suite.get("tests")) + 1))
        totals["tests"] += 1
        case = ET.SubElement(
            suite,
            "testcase",
            name=v.exp.name,
            classname=_classname(label),
            file=v.spec.file,
            line=str(v.exp.line),
        )
        if not v.passed:
            # An expression that failed at run time is an <error> (the spec's mistake, as
            # a test that raised), a property that does not hold a <failure>.
            kind = "errors" if errored(v) else "failures"
            suite.set(kind, str(int(suite.get(kind)) + 1))
            totals[kind] += 1
            failure = ET.SubElement(case, kind[:-1], message=f"{v.exp.name}: {figure(v)}")
            if errored(v):
                failure.set("type", "run-time error")
            lines = [figure(v)]
            for cx in counterexamples.get(id(v), []):
                lines += [f"seed {cx.seed}: {cx.message}", f"replay: {cx.trace_command}"]
            failure.text = "\n".join(lines)
        else:
            ET.SubElement(case, "system-out").text = figure(v)
    for label, found in (invalid or {}).items():
        _invalid_suite(root, label, (files or {}).get(label, label), found)
        totals["tests"] += 1
        totals["errors"] += 1
    root.set("tests", str(totals["tests"]))
    root.set("failures", str(totals["failures"]))
    root.set("errors", str(totals["errors"]))
    return _document(root)


def _invalid_suite(root: ET.Element, label: str, file: str, found: Sequence[Diagnostic]) -> None:
    """An invalid spec, as a CI system reads a test file that does not load (pytest's
    collection error): a testsuite with one testcase named after the file (its label, with
    ``--behavior``), whose ``<error>`` holds its diagnostics, one line each as the report
    prints them. Its ``file`` is the spec's path, as a valid testcase's: what a CI system
    annotates."""
    suite = ET.SubElement(root, "testsuite", name=label, tests="1", failures="0", errors="1")
    case = ET.SubElement(suite, "testcase", name=label, classname=_classname(label), file=file)
    n = len(found)
    error = ET.SubElement(
        case, "error", message=f"invalid spec: {n} error{'s' * (n != 1)}", type="invalid spec"
    )
    error.text = "\n".join(d.render() for d in found)


def _classname(file: str) -> str:
    return file.replace("/", ".").removesuffix(".yaml")


def _document(root: ET.Element) -> str:
    ET.indent(root)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"
