"""Executors: a real Dask scheduler and two real `dask worker` processes on localhost give
the very same compare and sweep output as local processes, byte for byte."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import roombactl
from click.testing import CliRunner
from roombactl.cli import main
from roombactl.sim.api import prepare
from roombactl.sim.compare import Settings, Variant, run_chunk, run_variants
from roombactl.sim.executors import Dask, InProcess, LocalProcesses

FILES = ["behaviors/fsm.yaml", "behaviors/bt.yaml"]
# The folder that holds the roombactl package under test (installed or a source tree).
PACKAGE_PARENT = str(Path(roombactl.__file__).absolute().parent.parent)
START_TIMEOUT = 120  # seconds for the scheduler and both workers to come up (a busy machine)


def invoke(*args):
    return CliRunner().invoke(main, list(args), catch_exceptions=False)


def _stop(processes) -> None:
    for proc in processes:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGTERM)
    for proc in processes:
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """`dask scheduler` and two `dask worker`s on 127.0.0.1, on free ports the scheduler
    picks itself (port 0; its address read from the scheduler file). Always stopped."""
    distributed = pytest.importorskip("distributed")
    folder = tmp_path_factory.mktemp("dask")
    info = folder / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": PACKAGE_PARENT}
    dask = [sys.executable, "-m", "dask"]
    common = {"env": env, "cwd": folder, "start_new_session": True,
              "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}  # fmt: skip
    processes = [
        subprocess.Popen(
            [
                *dask,
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(info),
            ],
            **common,
        )
    ]
    try:
        deadline = time.monotonic() + START_TIMEOUT
        address = None
        while address is None:
            if time.monotonic() > deadline or processes[0].poll() is not None:
                pytest.fail("the dask scheduler did not start")
            time.sleep(0.2)
            try:
                address = json.loads(info.read_text())["address"]
            except (OSError, ValueError, KeyError):
                continue  # not written yet, or half written
        for n in range(2):
            processes.append(
                subprocess.Popen(
                    [
                        *dask,
                        "worker",
                        "--scheduler-file",
                        str(info),
                        "--host",
                        "127.0.0.1",
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                        "--name",
                        f"w{n}",
                        "--local-directory",
                        str(folder / f"w{n}"),
                        "--death-timeout",
                        "60",
                    ],
                    **common,
                )
            )
        with distributed.Client(address, timeout=START_TIMEOUT) as client:
            client.wait_for_workers(2, timeout=START_TIMEOUT)
        yield address
    finally:
        _stop(processes)


def test_compare_on_a_real_cluster_equals_local(scheduler):
    args = ["compare", *FILES, "--seeds", "0-5", "--duration", "30", "--json"]
    local = invoke(*args, "-j", "2")
    remote = invoke(*args, "--executor", "dask", "--address", scheduler, "--chunk", "2")
    assert remote.exit_code == 0, remote.output
    assert remote.stdout == local.stdout
    assert json.loads(remote.stdout)["complete"] is True


def test_sweep_on_a_real_cluster_equals_local(scheduler, tmp_path):
    args = ["sweep", FILES[0], "--vary", "GO_BACK_TIME=0.3,0.8", "--seeds", "0-3"]
    args += ["--duration", "20", "--json"]
    local = invoke(*args, "-j", "1", "--out", str(tmp_path / "local.jsonl"))
    remote = invoke(*args, "--executor", "dask", "--address", scheduler, "--chunk", "1",
                    "--out", str(tmp_path / "remote.jsonl"))  # fmt: skip
    assert remote.exit_code == 0, remote.output
    assert remote.stdout == local.stdout
    assert (tmp_path / "remote.jsonl").read_bytes() == (tmp_path / "local.jsonl").read_bytes()


def test_every_executor_folds_the_same_runs(scheduler):
    settings = Settings(duration=15, checkpoints=(5.0, 15.0))
    variants = [Variant(f) for f in FILES]
    prepared = [prepare(f) for f in FILES]
    seeds = [0, 1, 2, 3, 4]
    expected = [row for p in prepared for row in run_chunk(p, seeds, settings)]
    for executor in (InProcess(), LocalProcesses(2), Dask(scheduler, 2)):
        rows: list[dict] = []
        outcome = run_variants(variants, prepared, seeds, settings, executor, chunk=2,
                               sinks=[lambda which, row, keep=rows.append: keep(row)])  # fmt: skip
        assert outcome.complete
        assert rows == expected, type(executor).__name__


def test_an_unreachable_scheduler_is_a_usage_error(monkeypatch):
    pytest.importorskip("distributed")
    import roombactl.sim.executors as executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT", 2.0)
    # Port 9 (discard) on localhost: nothing listens there.
    result = invoke("compare", FILES[0], "--seeds", "0", "--duration", "1", "--executor", "dask",
                    "--address", "tcp://127.0.0.1:9")  # fmt: skip
    assert result.exit_code == 2
    assert "cannot reach a scheduler" in result.stderr and "Traceback" not in result.output


def test_workers_on_this_machine_find_the_compiled_loops_built(monkeypatch):
    """Workers that do not fork from the command but run on its machine (a LocalCluster)
    read its disk cache: the command builds the loops before they start, so that they
    only load them, instead of each building the same loop at once."""
    import roombactl.sim.compare as compare

    warmed: list[int] = []
    monkeypatch.setattr(compare, "warm_up", lambda prepared, settings: warmed.append(1))

    class Spawned(InProcess):
        inherits = False

    variants, prepared = [Variant(FILES[0])], [prepare(FILES[0])]
    settings = Settings(duration=1)
    assert run_variants(variants, prepared, [0], settings, Spawned()).complete
    assert warmed == [1]
    elsewhere = Spawned()
    elsewhere.same_machine = False  # a cluster at --address: its machines, their caches
    assert run_variants(variants, prepared, [0], settings, elsewhere).complete
    assert warmed == [1]
    pytest.importorskip("distributed")
    assert Dask(None, 1).same_machine
    assert not Dask("tcp://127.0.0.1:1", 1).same_machine


@pytest.mark.parametrize(
    "address",
    ["tcp://", "tcp://127.0.0.1:notaport", "tls://127.0.0.1:x", "tcp://[::1", "inproc://x",
     "ucx://127.0.0.1:1", "127.0.0.1:8786", "tcp://127.0.0.1:8786/", "tcp://h:1 ", ""],
)  # fmt: skip
def test_a_malformed_address_is_a_one_line_usage_error_before_any_connection(address):
    """Each of these once went to distributed, which raised a traceback (or, for an empty
    address, silently started a local cluster)."""
    result = invoke("compare", FILES[0], "--seeds", "0", "--duration", "1", "--executor", "dask",
                    "--address", address)  # fmt: skip
    assert result.exit_code == 2
    errors = [line for line in result.stderr.splitlines() if line.startswith("Error:")]
    assert errors == [f"Error: --address must look like tcp://HOST:PORT, got {address!r}"]
    assert "Traceback" not in result.output


@pytest.mark.parametrize("port", ["0", "65536", "99999"])
def test_a_port_out_of_range_is_refused_at_once(port):
    from roombactl.engine.errors import UsageError
    from roombactl.sim.executors import check_address

    with pytest.raises(UsageError, match="the port must be 1-65535"):
        check_address(f"tcp://127.0.0.1:{port}")


@pytest.mark.parametrize(
    "address", ["tcp://127.0.0.1:8786", "tcp://[::1]:1", "tls://sched.example.org:65535",
                "tcp://node-7.cluster_a:8786"],
)  # fmt: skip
def test_well_formed_addresses_pass_the_check(address):
    from roombactl.sim.executors import check_address

    check_address(address)


def test_no_more_local_workers_start_than_there_are_chunks():
    """`-j 40` for two runs once started 38 processes (-j 100000 ran the machine out of
    memory): a pool is sized to the work."""
    settings = Settings(duration=1)
    variants, prepared = [Variant(FILES[0])], [prepare(FILES[0])]
    executor = LocalProcesses(40)
    started: list[int] = []
    original = executor.start

    def start(fn, shared, s):
        started.append(executor.jobs)
        original(fn, shared, s)
        started.append(len(executor._pool._processes))

    executor.start = start  # type: ignore[method-assign]
    assert run_variants(variants, prepared, [0, 1], settings, executor, chunk=1).complete
    assert started == [2, 2]
    executor = LocalProcesses(8)
    executor.fit(100)
    assert (executor.jobs, executor.slots) == (8, 16)  # more work than workers: all of them
    executor.fit(0)
    assert executor.jobs == 1
