"""Trial 105's defects 4 and 5: a sweep's preparation (its file parsed once for every
point, a progress bar on a terminal, Ctrl-C while preparing said and --out kept), and the
number of runs (points or files times seeds) limited as a whole."""

from __future__ import annotations

import json
from typing import ClassVar

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.engine import reads
from roombactl.sim import compare
from roombactl.sim.observe import progress
from roombactl.sim.packed import Packed

FSM = "behaviors/fsm.yaml"
GRID = ["--vary", "FORWARD_SPEED=0.3,0.4", "--vary", "MOVE_FORWARD_TIME=1,2"]


def invoke(*args: str):
    return CliRunner().invoke(main, list(args))


def never_run(*args, **kwargs):
    raise AssertionError("the runs started")


# -- 4a. the file is read and parsed once for all the points -------------------------------


def test_a_sweeps_points_parse_their_file_once_and_are_prepared_as_alone(monkeypatch):
    read: list[str] = []
    real = reads.note
    monkeypatch.setattr(reads, "note", lambda path: (read.append(str(path)), real(path)))
    variants = [compare.Variant(FSM, (("FORWARD_SPEED", v),)) for v in ("0.3", "0.4", "0.5")]
    packed = compare.prepare_all(variants, compare.Settings(), ["a", "b", "c"], keep=Packed)
    assert read.count(FSM) == 1  # (it was read once per point)
    from roombactl.sim.api import prepare

    for v, p in zip(variants, packed, strict=True):  # the same bytes as each prepared alone
        assert p.data == Packed(prepare(FSM, overrides=dict(v.overrides))).data
        assert p.constants["FORWARD_SPEED"] == float(v.overrides[0][1])


def test_a_file_that_cannot_be_read_is_said_once_for_every_point(tmp_path):
    binary = tmp_path / "binary.yaml"
    binary.write_bytes(b"kind: fsm\n\xff\xfe\n")
    variants = [compare.Variant(str(binary), (("K", v),)) for v in ("1", "2")]
    with pytest.raises(roombactl.BehaviorFileError) as raised:
        compare.prepare_all(variants, compare.Settings(), ["K=1", "K=2"])
    assert [d.render() for d in raised.value.diagnostics] == [
        f"{binary}:2:1: (file): file is not UTF-8 text (binary data?) (point K=1, and 1 more)"
    ]


# -- 4b. a progress bar while preparing, on a terminal ----------------------------------------


class _Bar:
    """A stand-in for rich's Progress: the tasks made and how far each got."""

    tasks: ClassVar[dict[str, list[int]]] = {}

    def start(self) -> None: ...

    def stop(self) -> None: ...

    def add_task(self, label: str, total: int) -> str:
        _Bar.tasks[label] = [0, total]
        return label

    def update(self, task: str, completed: int) -> None:
        _Bar.tasks[task][0] = completed


def test_a_sweep_shows_its_preparation_on_a_terminal(monkeypatch):
    _Bar.tasks = {}
    monkeypatch.setattr(progress, "on_terminal", lambda stream=None: True)
    monkeypatch.setattr(progress, "make_progress", lambda *a, **k: _Bar())
    result = invoke("sweep", FSM, *GRID, "--seeds", "0", "--duration", "1", "--engine", "python")
    assert result.exit_code == 0, result.output
    assert _Bar.tasks["preparing"] == [4, 4]
    assert _Bar.tasks["runs"] == [4, 4]


def test_no_preparation_bar_off_a_terminal(monkeypatch):
    _Bar.tasks = {}
    monkeypatch.setattr(progress, "make_progress", lambda *a, **k: _Bar())
    result = invoke("sweep", FSM, *GRID, "--seeds", "0", "--duration", "1", "--engine", "python")
    assert result.exit_code == 0, result.output
    assert _Bar.tasks == {}


# -- 4c. Ctrl-C while preparing ---------------------------------------------------------


def _interrupted_at(call: int, monkeypatch) -> None:
    """prepare_variant raises KeyboardInterrupt at its ``call``-th call (1: the first)."""
    real, calls = compare.prepare_variant, [0]

    def prepare(*args, **kwargs):
        calls[0] += 1
        if calls[0] == call:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(compare, "prepare_variant", prepare)
    monkeypatch.setattr(compare, "run_variants", never_run)


def test_ctrl_c_while_a_sweep_prepares_says_so_and_keeps_out(tmp_path, monkeypatch):
    _interrupted_at(3, monkeypatch)  # the file itself, its first point, then Ctrl-C
    out = tmp_path / "runs.jsonl"
    result = invoke("sweep", FSM, *GRID, "--seeds", "0-2", "--out", str(out))
    assert result.exit_code == 130, result.output
    assert result.stderr == (
        f"interrupted while preparing (1 of 4 grid points): no run done; {out} holds no "
        "run, marked partial\n"
    )
    trailer = {"partial": True, "complete": False, "runs_done": 0, "runs_total": 12}
    assert [json.loads(line) for line in out.read_text().splitlines()] == [trailer]


def test_ctrl_c_while_compare_prepares_says_so(tmp_path, monkeypatch):
    _interrupted_at(2, monkeypatch)
    result = invoke("compare", FSM, "behaviors/roomba-bt.yaml", "--seeds", "0-2")
    assert result.exit_code == 130, result.output
    assert result.stderr == "interrupted while preparing (1 of 2 files): no run done\n"
    assert "Traceback" not in result.output


# -- 5. points (or files) times seeds: at most MAX_RUNS runs ---------------------------------


def test_too_many_runs_in_all_is_a_usage_error_naming_both(monkeypatch):
    monkeypatch.setattr(compare, "run_variants", never_run)
    many = "--vary", "FORWARD_SPEED=0.3:0.6:100"
    result = invoke("sweep", FSM, *many, "--seeds", "0-1000000", "--duration", "1")
    assert result.exit_code == 2, result.output
    assert (
        "Error: --vary and --seeds: 100 grid points × 1000001 seeds is 100000100 runs, more "
        "than 100000000: give fewer" in result.stderr
    )
    result = invoke("compare", *[FSM] * 100, "--seeds", "0-1000000", "--duration", "1")
    assert result.exit_code == 2, result.output
    assert "Error: FILES and --seeds: 100 files × 1000001 seeds is 100000100 runs" in result.stderr


def test_too_many_runs_in_the_api_names_both_parameters(monkeypatch):
    monkeypatch.setattr(compare, "run_variants", never_run)
    with pytest.raises(roombactl.UsageError, match=r"^vary= and seeds=: 100 grid points × "):
        roombactl.sweep(FSM, vary={"FORWARD_SPEED": "0.3:0.6:100"}, seeds="0-1000000")
    with pytest.raises(roombactl.UsageError, match=r"^paths= and seeds=: 100 files × "):
        roombactl.compare([FSM] * 100, seeds="0-1000000")


def test_runs_up_to_the_limit_are_accepted():
    assert compare.runs_problem(100, 1_000_000, "grid point") == ""
    assert compare.runs_problem(1, compare.MAX_RUNS, "file") == ""
    assert compare.runs_problem(1, compare.MAX_RUNS + 1, "file") != ""


def test_the_api_refuses_too_many_seeds_before_reading_them_all():
    """compare(..., seeds=range(10**9)) read a billion seeds into a set first and hung
    (review 108): a sized iterable is refused at once, any other as it passes the limit."""
    import itertools

    from roombactl.engine.errors import UsageError
    from roombactl.sim.api import MAX_SEED_LIST

    with pytest.raises(UsageError, match=r"seeds=range.*more than 1,000,001 seeds"):
        roombactl.compare(["behaviors/fsm.yaml"], seeds=range(10**9), duration=1)
    with pytest.raises(UsageError, match="more than 1,000,001 seeds"):
        roombactl.compare(["behaviors/fsm.yaml"], seeds=itertools.count(), duration=1)
    assert MAX_SEED_LIST == 1_000_001
