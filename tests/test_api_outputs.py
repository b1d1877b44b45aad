"""No API output overwrites an input (trial 72, #1 and #13): ``test(junit=)``,
``plot(output=)`` and ``graph(output=)`` naming a file the call reads (the spec, the
behavior, a file it includes, under another name) are a UsageError before any run, as the
command line's ``--junit`` and ``-o`` are, and the file is left as it was. ``graph`` takes
``output=`` as ``graph -o``, and writes the bytes the command writes."""

from __future__ import annotations

import os

import pytest
import roombactl
from click.testing import CliRunner
from composed_files import contents, write_composed  # tests/ is on sys.path
from roombactl.cli import main

READS = "is a file this command reads: writing it would destroy it; name another file"


@pytest.fixture
def composed(tmp_path, monkeypatch):
    before = write_composed(tmp_path)
    monkeypatch.chdir(tmp_path)
    yield tmp_path
    assert contents(tmp_path) == before  # no input was written


def refused(call, *args, **options) -> str:
    with pytest.raises(roombactl.UsageError) as raised:
        call(*args, **options)
    return str(raised.value)


@pytest.mark.parametrize("target", ["main.spec.yaml", "main.yaml", "parts/spot.yaml"])
def test_test_junit_naming_an_input_is_refused_before_the_runs(composed, target):
    message = refused(roombactl.test, "main.spec.yaml", junit=target)
    assert message == f"junit={target!r}: {target} {READS}"


def test_test_junit_naming_an_input_is_refused_with_workers_too(composed):
    message = refused(roombactl.test, "main.spec.yaml", junit="parts/escape.yaml", jobs=2)
    assert message == f"junit='parts/escape.yaml': parts/escape.yaml {READS}"


def test_the_command_line_says_the_same(composed):
    result = CliRunner().invoke(main, ["test", "main.spec.yaml", "--junit", "parts/spot.yaml"])
    assert result.exit_code == 2
    assert f"Invalid value for --junit: parts/spot.yaml {READS}" in result.output


def test_plot_output_linked_to_the_behavior_is_refused(composed):
    os.symlink("main.yaml", "picture.png")
    message = refused(roombactl.plot, "main.yaml", duration=1, output="picture.png")
    assert message == (
        "output='picture.png': picture.png is a file this command reads (main.yaml): "
        "writing it would destroy it; name another file"
    )
    prepared = roombactl.prepare("main.yaml")  # (its files were read before the call)
    assert refused(roombactl.plot, prepared, duration=1, output="picture.png") == message


@pytest.mark.parametrize("target", ["main.yaml", "parts/escape.yaml", "./parts/../main.yaml"])
def test_graph_output_naming_an_input_is_refused(composed, target):
    message = refused(roombactl.graph, "main.yaml", output=target)
    assert message.startswith(f"output={target!r}: {target} is a file this command reads")


def test_graph_of_a_prepared_behavior_refuses_its_own_file(composed):
    prepared = roombactl.prepare("main.yaml")
    message = refused(roombactl.graph, prepared, format="text", output="main.yaml")
    assert message == f"output='main.yaml': main.yaml {READS}"


@pytest.mark.parametrize("fmt", ["text", "dot", "mermaid"])
def test_graph_output_writes_what_graph_o_writes(composed, fmt):
    drawn = roombactl.graph("main.yaml", format=fmt, output="api.out")
    assert (composed / "api.out").read_text(encoding="utf-8") == drawn.text
    result = CliRunner().invoke(main, ["graph", "main.yaml", "--format", fmt, "-o", "cli.out"])
    assert result.exit_code == 0
    assert (composed / "api.out").read_bytes() == (composed / "cli.out").read_bytes()
    assert not [p for p in os.listdir(composed) if p.endswith(".part")]  # (atomic)


def test_graph_output_is_checked_before_drawing(composed):
    message = refused(roombactl.graph, "main.yaml", output="/nonexist/g.mmd")
    assert message == "output='/nonexist/g.mmd': cannot write: no such folder"
