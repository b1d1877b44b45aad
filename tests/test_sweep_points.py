"""sweep's memory is flat in its grid points: each point is prepared once, kept packed
(sim.packed), and unpacked for its chunks; the file is never read again once checked."""

from __future__ import annotations

import gc
import json
from pathlib import Path

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim import compare, packed
from roombactl.sim.api import Prepared, prepare
from roombactl.sim.compare import Aggregate, Settings, Variant, run_chunk
from roombactl.sim.recent import Recent
from roombactl.sim.sweep import point_json
from roombactl.sim.world import World

FSM = "behaviors/fsm.yaml"
POINTS = 24


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _alive_prepared() -> int:
    gc.collect()
    return sum(isinstance(o, Prepared) for o in gc.get_objects())


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_command_holds_a_few_prepared_points_whatever_their_number(monkeypatch, jobs):
    """A sweep held every grid point prepared (about 80 KB each: 843 MB at 10,000 points)
    from its check to its end. Counted here as its runs fold in: a few at most, however
    many points; and the figures are those of each point prepared and run on its own."""
    values = [f"{0.3 + 0.2 * i / (POINTS - 1):.12g}" for i in range(POINTS)]
    seen: list[int] = []
    add = Aggregate.add

    def counting(self, run):
        if len(seen) < 6 or self.runs == 0:  # (a count per point: gc is slow)
            seen.append(_alive_prepared())
        add(self, run)

    before = _alive_prepared()
    monkeypatch.setattr(Aggregate, "add", counting)
    found = roombactl.sweep(FSM, vary={"FORWARD_SPEED": ",".join(values)}, seeds="0-1",
                            duration=2, jobs=jobs)  # fmt: skip
    monkeypatch.setattr(Aggregate, "add", add)
    assert len(seen) >= POINTS
    assert max(seen) - before <= packed.RECENT + 1, seen  # (old: every point, 24 and more)

    settings = Settings(duration=2.0, checkpoints=(2.0,))
    for value, point in zip(values, found.points, strict=True):
        alone = prepare(FSM, overrides={"FORWARD_SPEED": value})
        expected = Aggregate.start(Variant(FSM, (("FORWARD_SPEED", value),)), alone, settings)
        for row in run_chunk(alone, [0, 1], settings):
            expected.add(row)
        assert point.to_json() == point_json(expected, {"FORWARD_SPEED": float(value)}, point.best)


@pytest.mark.parametrize("edit", ["changed", "broken"])
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_an_edit_of_the_file_during_the_sweep_changes_nothing(tmp_path, monkeypatch, edit, jobs):
    """The points are prepared from the file as the sweep checked it, once: rewritten
    once the first run is in, it is neither read again (a traceback for a broken file)
    nor run (silently, the new text)."""
    path = tmp_path / "b.yaml"
    text = Path(FSM).read_text(encoding="utf-8")
    path.write_text(text, encoding="utf-8")
    args = ["sweep", str(path), "--vary", "FORWARD_SPEED=0.3:0.5:6", "--seeds", "0-2",
            "--duration", "5", "-j", jobs, "--chunk", "1"]  # fmt: skip
    kept = invoke(*args, "--json", "--out", str(tmp_path / "kept.jsonl"))
    assert kept.exit_code == 0, kept.output
    new = text.replace("MOVE_FORWARD_TIME: 3.0", "MOVE_FORWARD_TIME: 0.5")
    assert new != text
    add = Aggregate.add

    def rewriting(self, run):
        path.write_text("kind: [\n" if edit == "broken" else new, encoding="utf-8")
        add(self, run)

    monkeypatch.setattr(Aggregate, "add", rewriting)
    edited = invoke(*args, "--json", "--out", str(tmp_path / "edited.jsonl"))
    assert edited.exit_code == 0, edited.output
    assert edited.stdout == kept.stdout
    assert (tmp_path / "edited.jsonl").read_bytes() == (tmp_path / "kept.jsonl").read_bytes()
    if edit == "changed":  # (the new text does run differently: the check above is one)
        path.write_text(new, encoding="utf-8")
        monkeypatch.setattr(Aggregate, "add", add)
        assert invoke(*args, "--json").stdout != kept.stdout


def test_csv_and_out_are_the_same_whatever_the_processes_and_the_chunks(tmp_path):
    args = ["sweep", FSM, "--vary", "GO_BACK_TIME=0.3:0.9:5", "--seeds", "0-2", "--duration", "5"]
    found = set()
    for n, extra in enumerate((["-j", "1"], ["-j", "2"], ["-j", "2", "--chunk", "1"],
                               ["-j", "2", "--chunk", "3"])):  # fmt: skip
        out = tmp_path / f"{n}.jsonl"
        shown = invoke(*args, *extra, "--csv", "--out", str(out))
        assert shown.exit_code == 0, shown.output
        found.add((shown.stdout, out.read_bytes()))
    assert len(found) == 1
    rows = [json.loads(line) for line in next(iter(found))[1].decode().splitlines()]
    assert [(r["set"]["GO_BACK_TIME"], r["seed"]) for r in rows[:4]] == [
        ("0.3", 0), ("0.3", 1), ("0.3", 2), ("0.45", 0)
    ]  # fmt: skip


def test_a_point_is_unpacked_once_for_its_chunks_and_only_a_few_are_kept(monkeypatch):
    """Each chunk carries its point (any worker can run it); one worker unpacks a point
    once for the chunks it gets in a row, never compiling it again, and keeps the last
    few only (a cache per point grew with the points)."""
    unpacks: list[int] = []
    unpack = packed.Packed.unpack

    def counted(self, world=None):
        unpacks.append(1)
        return unpack(self, world)

    monkeypatch.setattr(packed.Packed, "unpack", counted)
    made: list[int] = []
    from roombactl.engine.compile import compile_behavior

    def compiling(behavior, **kwargs):
        made.append(1)
        return compile_behavior(behavior, **kwargs)

    monkeypatch.setattr("roombactl.sim.api.compile_behavior", compiling)
    packed._recent.clear()
    # (engine="python": auto also unpacks each point once in the parent, to size its loop)
    roombactl.sweep(FSM, vary={"GO_BACK_TIME": "0.3:0.9:10"}, seeds="0-2", duration=1,
                    jobs=1, chunk=1, engine="python")  # fmt: skip
    assert len(unpacks) == 10  # 30 chunks
    assert len(made) == 1 + 10  # the file's check, then each point's preparation
    assert len(packed._recent) <= packed.RECENT


def test_recent_keeps_the_last_few_used():
    recent: Recent[str] = Recent(2)
    made: list[str] = []

    def make(key: str):
        return lambda: made.append(key) or key.upper()

    assert recent.get("a", make("a")) == "A"
    assert recent.get("b", make("b")) == "B"
    assert recent.get("a", make("a")) == "A"  # kept, and now the most recent
    assert recent.get("c", make("c")) == "C"  # b goes
    assert "a" in recent and "b" not in recent and len(recent) == 2
    assert made == ["a", "b", "c"]


def test_recent_is_safe_across_threads():
    """A Dask worker runs chunks on several threads: a lookup raced by another thread's
    eviction raised KeyError (review 68 #4). Keys that take a while to hash open the gap
    between finding an entry and using it wide, every time."""
    import threading
    import time

    class SlowKey:
        def __init__(self, v: int) -> None:
            self.v = v

        def __hash__(self) -> int:
            time.sleep(0.0005)  # (the other thread runs meanwhile)
            return self.v

        def __eq__(self, other: object) -> bool:
            return isinstance(other, SlowKey) and other.v == self.v

    recent: Recent[int] = Recent(1)
    errors: list[str] = []
    got: list[bool] = []

    def work(v: int) -> None:
        try:
            for _ in range(150):
                got.append(recent.get(SlowKey(v), lambda: v) == v)
        except Exception as exc:  # (the race's KeyError, reported below)
            errors.append(repr(exc))

    threads = [threading.Thread(target=work, args=(v,)) for v in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert errors == [] and len(got) == 300 and all(got)
    assert len(recent) == 1


def test_a_packed_point_runs_as_the_point_itself():
    alone = prepare(FSM, overrides={"GO_BACK_TIME": "0.7"})
    point = packed.Packed(alone)
    assert len(point.data) < 8_000 and point.constants["GO_BACK_TIME"] == 0.7
    import pickle

    shipped = pickle.loads(pickle.dumps(point))
    assert shipped.world is None  # the world is sent once, apart
    settings = Settings(duration=3.0, checkpoints=(3.0,))
    assert run_chunk(shipped.unpack(alone.world), [0, 1], settings) == run_chunk(
        alone, [0, 1], settings
    )
    assert compare.chunk_size(2, 4, None, 1_000) == 2  # a point's seeds in one chunk
    assert compare.chunk_size(1_000, 4) == compare.chunk_size(1_000, 4, None, 2) == 50


WORLD = """\
  name: inl
  room: {width: 4, height: 3}
  obstacles:
    - {type: circle, center: [2, 1.5], radius: 0.3}
  starts: {default: {x: 1, y: 1, theta: 0}}
"""


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_points_with_an_inline_world_share_one_world(tmp_path, monkeypatch, jobs):
    """An inline world: mapping was built anew for every point, each World its own object
    (with its own grids), so a sweep held, and sent to every worker, one world a point
    (400 points: 810 MB, against 60 MB with a world file). Counted as the runs fold in:
    one World alive of that name, one shared; the figures those of the world file."""
    text = Path(FSM).read_text(encoding="utf-8")
    assert "\nworld:" not in text
    inline = tmp_path / "inline.yaml"
    inline.write_text(f"{text}\nworld:\n{WORLD}", encoding="utf-8")
    (tmp_path / "room.yaml").write_text("kind: world\n" + WORLD.replace("\n  ", "\n")[2:])
    in_file = tmp_path / "file.yaml"
    in_file.write_text(f"{text}\nworld: room.yaml\n", encoding="utf-8")
    alive: list[int] = []
    shared: list[int] = []
    add, share = Aggregate.add, compare._shared

    def counting(self, run):
        gc.collect()
        worlds = (o for o in gc.get_objects() if isinstance(o, World))
        alive.append(sum(str(tmp_path) in w.file for w in worlds))  # (this test's own)
        add(self, run)

    def sharing(prepared):
        found = share(prepared)
        shared.append(len(found[0]))
        return found

    args = ["sweep", "--vary", "MOVE_FORWARD_TIME=1:5:12", "--seeds", "0-1",
            "--duration", "2", "-j", jobs, "--csv"]  # fmt: skip
    monkeypatch.setattr(Aggregate, "add", counting)
    monkeypatch.setattr(compare, "_shared", sharing)
    got = invoke(args[0], str(inline), *args[1:])
    assert got.exit_code == 0, got.output
    assert shared == [1] and len(alive) == 24 and set(alive) == {1}, (shared, alive)  # old: 12
    monkeypatch.setattr(Aggregate, "add", add)
    expected = invoke(args[0], str(in_file), *args[1:])
    assert expected.exit_code == 0, expected.output
    assert got.stdout == expected.stdout
