"""Executors: a real Dask scheduler and two real `dask worker` processes on localhost give
the very same compare and sweep output as local processes, byte for byte."""

from __future__ import annotations

import contextlib
import http.server
import json
import os
import signal
import socketserver
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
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


@contextlib.contextmanager
def _cluster(folder: Path, workers: int = 2) -> Iterator[tuple[str, list[subprocess.Popen]]]:
    """`dask scheduler` and ``workers`` `dask worker`s on 127.0.0.1, on a free port the
    scheduler picks itself (port 0; its address read from the scheduler file): the address
    and the processes, each the leader of its own process group. Always stopped."""
    distributed = pytest.importorskip("distributed")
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
        for n in range(workers):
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
        if workers:
            with distributed.Client(address, timeout=START_TIMEOUT) as client:
                client.wait_for_workers(workers, timeout=START_TIMEOUT)
        yield address, processes
    finally:
        _stop(processes)


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory):
    """A scheduler and two workers for the whole module (see _cluster): its address."""
    with _cluster(tmp_path_factory.mktemp("dask")) as (address, _):
        yield address


def test_compare_on_a_real_cluster_equals_local(scheduler):
    args = ["compare", *FILES, "--seeds", "0-5", "--duration", "30", "--json"]
    local = invoke(*args, "-j", "2")
    remote = invoke(*args, "--executor", "dask", "--address", scheduler, "--chunk", "2")
    assert remote.exit_code == 0, remote.output
    assert remote.stdout == local.stdout
    assert json.loads(remote.stdout)["complete"] is True


def test_the_api_compare_on_a_real_cluster_equals_local(scheduler):
    """compare() had no executor=, address= or chunk= (the command and sweep() had)."""
    import roombactl

    given = {"seeds": "0-3", "duration": 10}
    local = roombactl.compare(FILES, **given)
    remote = roombactl.compare(FILES, **given, executor="dask", address=scheduler, chunk=2)
    assert json.dumps(remote.to_json()) == json.dumps(local.to_json())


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


# -- faults: what a command does when its workers, its scheduler or itself go away -------

FSM = str(Path(__file__).absolute().parent.parent / "behaviors" / "fsm.yaml")  # the checkout's
HANG = 120  # seconds: far past any honest end of these commands; only a hang gets there
# Compares that would keep their workers busy for hours (pure Python: no compiler on the
# way): short runs, whose rows keep coming, or long ones, a chunk of them minutes.
MANY = ["compare", FSM, "--seeds", "0-99999", "--duration", "30", "--engine", "python"]
LONG = ["compare", FSM, "--seeds", "0-199", "--duration", "600", "--engine", "python"]


def _roombactl(*args: str, connect_timeout: float | None = None, **popen) -> subprocess.Popen:
    """``python -m roombactl ARGS`` in a process of its own; ``connect_timeout``: the
    executors' CONNECT_TIMEOUT, set before the command runs (20 s is a long test)."""
    setup = "import sys; sys.argv[0] = 'roombactl'"
    if connect_timeout is not None:
        setup += f"; import roombactl.sim.executors as e; e.CONNECT_TIMEOUT = {connect_timeout}"
    code = f"{setup}; from roombactl.__main__ import run; run()"
    env = {**os.environ, "PYTHONPATH": PACKAGE_PARENT}
    return subprocess.Popen([sys.executable, "-c", code, *args], env=env, **popen)


def _finish(proc: subprocess.Popen) -> tuple[int, list[str]]:
    """The command's exit code and standard error lines, once it ends (a hang fails)."""
    try:
        _, err = proc.communicate(timeout=HANG)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        pytest.fail(f"still running after {HANG} s")
    return proc.returncode, err.decode().splitlines()


def _one_error(lines: list[str]) -> str:
    assert not any("Traceback" in line for line in lines), "\n".join(lines)
    errors = [line for line in lines if line.startswith("Error:")]
    assert len(errors) == 1, "\n".join(lines)
    return errors[0]


def _workers_of(proc: subprocess.Popen, count: int) -> list:
    """The command's ``count`` worker processes, once all are running. Without psutil the
    test is skipped, and the command killed first: skipped, it ran on in CI, unread."""
    try:
        import psutil
    except ImportError:
        proc.kill()
        proc.wait()
        pytest.skip("could not import 'psutil' (the dask extra)")
    deadline = time.monotonic() + START_TIMEOUT
    while time.monotonic() < deadline and proc.poll() is None:
        children = psutil.Process(proc.pid).children()
        if len(children) >= count:
            return children
        time.sleep(0.2)
    pytest.fail(f"the command's {count} workers did not start (exit code {proc.poll()})")


def _alive(process) -> bool:
    import psutil

    try:
        return process.status() != psutil.STATUS_ZOMBIE  # (killed, not yet reaped by init)
    except psutil.NoSuchProcess:
        return False


def _assert_all_end(workers: list) -> None:
    """Every one of the worker processes ends within 10 s (the kernel ends them at once on
    Linux: PR_SET_PDEATHSIG)."""
    deadline = time.monotonic() + 10
    while any(_alive(w) for w in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [w.pid for w in workers if _alive(w)]


def _kill_all(proc: subprocess.Popen, workers) -> None:
    """Leave nothing running, whatever the test found."""
    proc.kill()
    proc.wait()
    for w in workers:
        with contextlib.suppress(Exception):
            w.kill()


@pytest.mark.parametrize("death", ["SIGKILL", "SIGHUP", "closed pipe"])
def test_local_workers_end_with_their_command_however_it_dies(death):
    """A closed terminal (SIGHUP) or a SIGKILL end the command where it cannot stop its
    pool: its workers once ran on, re-parented to init, for ever. `compare ... | head -1`
    once did too (SIGPIPE at its default): now its next write of rows fails (EPIPE), and
    it stops its pool and exits 1."""
    proc = _roombactl(*MANY, "-j", "2", "--csv", stdout=subprocess.PIPE,
                      stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        workers = _workers_of(proc, 2)
        if death == "closed pipe":
            proc.stdout.close()
            code = 1  # at its next write of rows
        else:
            code = -getattr(signal, death)
            proc.send_signal(-code)
        assert proc.wait(timeout=HANG) == code
        _assert_all_end(workers)
    finally:
        _kill_all(proc, locals().get("workers", ()))


def test_the_workers_of_roombactl_test_end_with_it_too():
    """`roombactl test -j 2` has a pool of its own (sim/specs/runner.py), started the same
    way (pool_worker_start): killed, it once left both workers running for ever."""
    proc = _roombactl("test", "behaviors", "-j", "2", stdout=subprocess.DEVNULL,
                      stderr=subprocess.DEVNULL)  # fmt: skip
    try:
        workers = _workers_of(proc, 2)
        proc.kill()
        assert proc.wait(timeout=HANG) == -signal.SIGKILL
        _assert_all_end(workers)
    finally:
        _kill_all(proc, locals().get("workers", ()))


def _kept(out: Path, total: int) -> int:
    """The runs an --out file kept, checked whole and ended by its partial trailer."""
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    trailer = rows.pop()
    assert trailer == {"partial": True, "complete": False, "runs_done": len(rows),
                       "runs_total": total}  # fmt: skip
    assert [row["seed"] for row in rows] == list(range(len(rows)))
    return len(rows)


def test_a_local_worker_killed_is_one_line_and_exit_1_and_keeps_the_runs_so_far(tmp_path):
    """Losing the executor keeps what was done, as a Ctrl-C does (it once threw away every
    run of a long sweep): the partial figures, --out with its trailer, and exit code 1."""
    out = tmp_path / "runs.jsonl"
    proc = _roombactl(*MANY, "-j", "2", "--chunk", "50", "--json", "--out", str(out),
                      stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    try:
        workers = _workers_of(proc, 2)
        deadline = time.monotonic() + START_TIMEOUT
        while not any(part.stat().st_size for part in tmp_path.glob(".runs.jsonl.*.part")):
            assert time.monotonic() < deadline and proc.poll() is None, "no run was written"
            time.sleep(0.1)  # (until a chunk is folded in: --out is written as runs arrive)
        workers[0].kill()
        stdout, stderr = proc.communicate(timeout=HANG)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 1
    error = _one_error(stderr.decode().splitlines())
    assert error.startswith("Error: lost a local worker process: ")
    kept = _kept(out, 100_000)
    assert kept >= 50
    assert error.endswith(f": {kept} of 100000 runs done, figures are partial; {out} holds "
                          "the runs so far")  # fmt: skip
    data = json.loads(stdout)
    assert data["complete"] is False and data["runs_done"] == kept
    assert data["behaviors"][0]["runs"] == kept


def test_a_sweep_that_loses_one_of_its_dask_workers_finishes_on_the_other(tmp_path):
    """Every grid point's bytes go with its chunks, and the world is on every worker: the
    chunks of a worker killed mid-sweep run again on the other one, and the output is the
    same as if nothing had happened (a point held by one worker only ended it, exit 1)."""
    distributed = pytest.importorskip("distributed")
    args = ["sweep", FSM, "--vary", "GO_BACK_TIME=0.3:0.9:8", "--seeds", "0-5",
            "--duration", "120", "--engine", "python", "--chunk", "1", "--json"]  # fmt: skip
    expected = invoke(*args, "-j", "2")
    assert expected.exit_code == 0, expected.output
    with _cluster(tmp_path) as (address, processes):
        proc = _roombactl(*args, "--executor", "dask", "--address", address,
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
        try:
            with distributed.Client(address, timeout=START_TIMEOUT) as client:
                deadline = time.monotonic() + START_TIMEOUT
                while sum(map(len, client.processing().values())) < 2:  # both at work
                    if time.monotonic() > deadline or proc.poll() is not None:
                        pytest.fail(f"no chunk ran (exit code {proc.poll()})")
                    time.sleep(0.1)
            os.killpg(processes[2].pid, signal.SIGKILL)
            stdout, stderr = proc.communicate(timeout=HANG)
        finally:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, stderr.decode()
    assert stdout.decode() == expected.stdout


class _Silent(socketserver.TCPServer):
    """Accepts connections, and never reads or says a word."""

    def process_request(self, request, client_address) -> None:
        self.__dict__.setdefault("held", []).append(request)  # (neither answered nor closed)


@pytest.mark.parametrize(
    "server", [http.server.ThreadingHTTPServer, _Silent], ids=["http", "silent"]
)
def test_a_port_that_answers_but_is_no_scheduler_is_a_usage_error(server):
    """`--address` at an HTTP server, or at a listener that never replies, once waited for
    ever (distributed's timeout covers the TCP connection only, not its handshake)."""
    pytest.importorskip("distributed")
    with server(("127.0.0.1", 0), http.server.BaseHTTPRequestHandler) as listener:
        threading.Thread(target=listener.serve_forever, daemon=True).start()
        address = f"tcp://127.0.0.1:{listener.server_address[1]}"
        proc = _roombactl("compare", FSM, "--seeds", "0-1", "--duration", "5", "--executor",
                          "dask", "--address", address, connect_timeout=2.0,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
        code, lines = _finish(proc)
        listener.shutdown()
    assert code == 2
    assert _one_error(lines) == (
        f"Error: --address {address}: cannot reach a scheduler: something accepted the "
        "connection but no Dask scheduler answered in 2 s"
    )


def test_a_ctrl_c_while_the_scheduler_is_asked_who_it_is_stops_it_without_a_log(
    monkeypatch, caplog, capfd
):
    """A Ctrl-C that landed inside a task of the identity check's event loop was logged by
    asyncio ("Task exception was never retrieved", a 30-line traceback) and could wait out
    its 20 s timeout. The check now waits for its loop in another thread: the interrupt
    lands in the waiting thread, at once."""
    import asyncio
    import gc

    pytest.importorskip("distributed")
    import distributed.comm
    from roombactl.sim import executors

    async def interrupted_connect(*args, **kwargs):
        signal.raise_signal(signal.SIGINT)  # Ctrl-C, while the task runs
        await asyncio.sleep(2)
        raise OSError("not reached before the Ctrl-C")

    monkeypatch.setattr(distributed.comm, "connect", interrupted_connect)

    def raising(signum, frame):  # as the command line's (asyncio leaves Python's own to us)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGINT, raising)
    interrupted = False
    try:
        executors._check_scheduler("tcp://127.0.0.1:9")
    except KeyboardInterrupt:  # (not pytest.raises: its traceback would keep the task alive)
        interrupted = True
    finally:
        signal.signal(signal.SIGINT, previous)
    assert interrupted
    gc.collect()  # (asyncio logs an exception never retrieved when its task is collected)
    assert "never retrieved" not in caplog.text + capfd.readouterr().err


def test_an_address_of_a_worker_is_not_a_scheduler(scheduler):
    distributed = pytest.importorskip("distributed")
    with distributed.Client(scheduler, timeout=START_TIMEOUT) as client:
        worker = next(iter(client.scheduler_info()["workers"]))
    result = invoke("compare", FILES[0], "--seeds", "0", "--duration", "1", "--executor", "dask",
                    "--address", worker)  # fmt: skip
    assert result.exit_code == 2
    assert _one_error(result.stderr.splitlines()) == (
        f"Error: --address {worker}: cannot reach a scheduler: a Dask worker answered, "
        "not a scheduler"
    )


def test_a_scheduler_without_workers_is_a_usage_error(tmp_path):
    """Once a traceback: scatter's "No valid workers found" (TimeoutError), after 20 s."""
    with _cluster(tmp_path, workers=0) as (address, _):
        proc = _roombactl("compare", FSM, "--seeds", "0-1", "--duration", "5", "--executor",
                          "dask", "--address", address, connect_timeout=2.0,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
        code, lines = _finish(proc)
    assert code == 2
    assert _one_error(lines) == (
        f"Error: --address {address}: the scheduler has no workers (none joined in 2 s)"
    )


@pytest.mark.parametrize("lost", ["scheduler", "workers"])
def test_losing_the_cluster_mid_run_is_one_line_and_exit_1(lost, tmp_path):
    """Once some fifty lines of traceback ending in FutureCancelledError
    (scheduler-connection-lost, or already forgotten: the workers held the behaviors)."""
    distributed = pytest.importorskip("distributed")
    out = tmp_path / "runs.jsonl"
    with _cluster(tmp_path) as (address, processes):
        proc = _roombactl(*LONG, "--executor", "dask", "--address", address, "--out", str(out),
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
        try:
            with distributed.Client(address, timeout=START_TIMEOUT) as client:
                deadline = time.monotonic() + START_TIMEOUT
                while not any(client.processing().values()):  # chunks running on workers
                    if time.monotonic() > deadline or proc.poll() is not None:
                        pytest.fail(f"no chunk ran (exit code {proc.poll()})")
                    time.sleep(0.2)
            for victim in processes[:1] if lost == "scheduler" else processes[1:]:
                os.killpg(victim.pid, signal.SIGKILL)
            code, lines = _finish(proc)
        finally:
            proc.kill()
            proc.wait()
    assert code == 1
    error = _one_error(lines)
    assert error.startswith(f"Error: lost the Dask {lost} at {address}: "), error
    assert len(lines) == 1, lines  # nothing of distributed's logging either
    kept = _kept(out, 200)  # the runs folded in so far are kept (docs/cluster.md)
    assert error.endswith(f": {kept} of 200 runs done, figures are partial; {out} holds the "
                          "runs so far")  # fmt: skip
