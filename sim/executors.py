"""Where the chunks of a comparison run: in this process, in local worker processes, or on
a Dask cluster.

Every executor runs the same chunk function, ``fn(shared[which], seeds, settings) -> rows``
(sim.compare.run_chunk), on objects sent to its workers once (``start``): worker
processes inherit them, a Dask cluster gets them scattered to every worker. What is given
to ``submit`` as ``carried`` goes with the chunk itself, as ``fn``'s fourth argument (a
sweep's point, a few KB: sim.packed), so that any worker can run it. The caller
submits chunks, at most ``slots`` of them unfinished at a time, and takes them back as they
complete (``next_done``) in any order; putting them back in order is its business, so no
executor can change a result.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import re
import signal
import sys
from abc import ABC, abstractmethod
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from roombactl.engine import options
from roombactl.engine.errors import ExecutorLost, UsageError
from roombactl.sim.lifetime import die_with_parent

ChunkFn = Callable[[Any, Sequence[int], Any], list]

EXECUTORS = options.EXECUTORS
DASK_MISSING = (
    "--executor dask needs dask.distributed, which is not installed: pip install 'roombactl[dask]'"
)
# A script calling the API with executor='dask' at its top level: each worker process of a
# LocalCluster is spawned, and imports the script again (as multiprocessing does), which
# calls the API again before the worker can start. Distributed says only "Nanny failed to
# start", in a traceback of 50 lines.
UNGUARDED = (
    "executor='dask': the LocalCluster's workers could not start: each one imports {script} "
    "again, which calls roombactl again; put the call under if __name__ == '__main__':"
)
CONNECT_TIMEOUT = 20.0  # seconds to reach a scheduler given with --address
# What --address takes: a scheduler's TCP address (TLS needs distributed's security
# settings, docs/cluster.md). Checked here, so that a malformed one is a usage error at once
# rather than a traceback out of distributed, or 20 s of trying to reach it.
_ADDRESS = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9][A-Za-z0-9.\-_]*):([0-9]{1,5})")


class Executor(ABC):
    """Runs chunks; ``slots`` is how many it can usefully hold at once. ``inherits``: its
    workers start as copies of this process (what is loaded here before ``start`` is
    loaded there). ``same_machine``: its workers run here, so they read this machine's
    disk cache of compiled loops (what is built here before ``start`` they only load)."""

    slots: int = 1
    chunk: int | None = None  # seeds per chunk when --chunk is not given (None: automatic)
    inherits: bool = True
    same_machine: bool = True

    def fit(self, chunks: int) -> None:
        """Before ``start``: the work is at most ``chunks`` chunks, so no more workers than
        that are started (``-j 40`` for two runs starts two)."""
        del chunks  # (in this process: one worker already)

    @abstractmethod
    def start(self, fn: ChunkFn, shared: Sequence[object], settings: object) -> None: ...

    @abstractmethod
    def submit(
        self, index: int, which: int, seeds: Sequence[int], carried: object = None
    ) -> None: ...

    @abstractmethod
    def next_done(self) -> tuple[int, list]:
        """A finished chunk as ``(index, rows)``; raises what the chunk raised."""

    @abstractmethod
    def close(self, *, abort: bool = False) -> None:
        """Release the workers; ``abort`` stops running chunks instead of waiting."""


class InProcess(Executor):
    """Each chunk runs as it is submitted, here (``--jobs 1``)."""

    # Nothing is shipped, so small chunks cost little (a compile of the behavior, a few
    # ms) and a Ctrl-C drops at most the three runs of the chunk it cuts short.
    chunk = 4

    def start(self, fn, shared, settings) -> None:
        self._fn, self._shared, self._settings = fn, list(shared), settings
        self._done: deque[tuple[int, list]] = deque()

    def submit(self, index, which, seeds, carried=None) -> None:
        rows = _call(self._fn, self._shared[which], seeds, self._settings, carried)
        self._done.append((index, rows))

    def next_done(self) -> tuple[int, list]:
        return self._done.popleft()

    def close(self, *, abort: bool = False) -> None:
        if hasattr(self, "_done"):  # started (a Ctrl-C may come before)
            self._done.clear()


@contextlib.contextmanager
def _sigpipe_ignored():
    """Writes to a pipe whose reader died raise (EPIPE) instead of killing the process."""
    sigpipe = getattr(signal, "SIGPIPE", None)
    previous = signal.signal(sigpipe, signal.SIG_IGN) if sigpipe else None
    try:
        yield
    finally:
        if sigpipe:
            signal.signal(sigpipe, previous)


@contextlib.contextmanager
def _sigint_held():
    """Hold Ctrl-C back while workers are born: they inherit the blocked signal (a worker
    unblocks it only once it ignores it, or never), so a Ctrl-C cannot kill one half-started
    with a traceback; the command itself gets it as soon as the block ends."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


@contextlib.contextmanager
def _quiet_children():
    """Processes started inside this block write their standard error to /dev/null."""
    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with open(os.devnull, "wb") as null:
            os.dup2(null.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


_worker: tuple = ()  # (fn, shared, settings) in a worker process, set once at its start


def ignore_sigint() -> None:
    """A worker process's initializer: Ctrl-C is the parent's to handle (a worker that
    caught it would return a run cut short as if it were complete)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})  # see _sigint_held


def pool_worker_start(parent: int) -> None:
    """What every worker of a process pool does first (compare's, sweep's, test's):
    Ctrl-C is its command's, and it ends with ``parent``. A command killed where it cannot
    stop its pool (SIGKILL; SIGHUP at its default: a closed terminal; SIGPIPE at its
    default, where a program using the API sets it so: the CLI ignores it, and ends
    `compare ... | head -1` as any failure, its pool stopped) would leave its workers
    blocked on the pool's queue forever, re-parented to init."""
    ignore_sigint()
    die_with_parent(parent)


def _init_worker(fn, shared, settings, parent: int) -> None:
    global _worker
    pool_worker_start(parent)
    _worker = (fn, shared, settings)


def _call(fn: ChunkFn, item: object, seeds: Sequence[int], settings: object, carried) -> list:
    """``fn`` on a chunk, with what the chunk carries when it carries something."""
    if carried is None:
        return fn(item, seeds, settings)
    return fn(item, seeds, settings, carried)  # type: ignore[call-arg]


def _pool_task(index: int, which: int, seeds: Sequence[int], carried=None) -> tuple[int, list]:
    fn, shared, settings = _worker
    return index, _call(fn, shared[which], seeds, settings, carried)


class LocalProcesses(Executor):
    """``jobs`` worker processes on this machine (forked where the system can, so that the
    shared objects are inherited rather than pickled)."""

    def __init__(self, jobs: int) -> None:
        self.jobs = jobs
        self.slots = 2 * jobs  # one running and one queued per worker
        self._pool: Any = None  # a ProcessPoolExecutor once started

    def fit(self, chunks: int) -> None:
        self.jobs = max(1, min(self.jobs, chunks))
        self.slots = 2 * self.jobs

    def start(self, fn, shared, settings) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context("fork" if "fork" in methods else None)
        with _sigint_held():
            self._pool = ProcessPoolExecutor(
                max_workers=self.jobs,
                mp_context=context,
                initializer=_init_worker,
                initargs=(fn, list(shared), settings, os.getpid()),
            )
            with _pool_lost():  # (a worker killed as it starts breaks the pool too)
                self._pool.submit(int).result()  # start the workers now, inside the hold
        self._pending: set = set()

    def submit(self, index, which, seeds, carried=None) -> None:
        with _pool_lost():  # (a pool that lost a worker refuses more work)
            future = self._pool.submit(_pool_task, index, which, tuple(seeds), carried)
            self._pending.add(future)

    def next_done(self) -> tuple[int, list]:
        from concurrent.futures import FIRST_COMPLETED, wait

        done, _ = wait(self._pending, return_when=FIRST_COMPLETED)
        future = next(iter(done))
        self._pending.discard(future)
        with _pool_lost():
            return future.result()

    def close(self, *, abort: bool = False) -> None:
        pool = getattr(self, "_pool", None)
        if pool is None:
            return
        if abort:
            # A chunk can take minutes: stop the workers rather than wait for them (the
            # executor would otherwise join them at exit, which looks like a hang). The
            # pool's threads may still write to a dead worker's pipe: with SIGPIPE at its
            # default (the CLI ignores it, but a program using the API may not), that
            # would kill this process.
            with _sigpipe_ignored():
                terminate = getattr(pool, "terminate_workers", None)  # Python 3.14+
                if terminate is not None:
                    terminate()
                else:
                    for process in list(getattr(pool, "_processes", {}).values()):
                        process.terminate()
                pool.shutdown(wait=True, cancel_futures=True)
        else:
            pool.shutdown(wait=True)
        self._pool = None


@contextlib.contextmanager
def _pool_lost() -> Iterator[None]:
    """A worker process killed (by hand, by the out-of-memory killer) breaks the pool:
    ExecutorLost, which says so in one line."""
    from concurrent.futures.process import BrokenProcessPool

    try:
        yield
    except BrokenProcessPool as exc:
        raise ExecutorLost(f"lost a local worker process: {_reason(exc)}") from None


def _dask_task(
    index: int, shared: object, seeds: Sequence[int], settings: object, fn, carried=None
) -> tuple:
    return index, _call(fn, shared, seeds, settings, carried)


class Dask(Executor):
    """A Dask cluster: the one at ``address`` (``tcp://HOST:PORT``), else a LocalCluster of
    ``jobs`` single-threaded worker processes started for this command. The shared objects
    are scattered to every worker once; chunks refer to them by future, and what a chunk
    carries is one of its task's arguments: the scheduler holds it, so that a chunk of a
    lost worker runs again on another."""

    inherits = False

    def __init__(self, address: str | None, jobs: int) -> None:
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise UsageError(DASK_MISSING) from None
        self.address, self.jobs = address, jobs
        self.same_machine = address is None  # a LocalCluster
        self._client: Any = None  # distributed.Client, LocalCluster once started
        self._cluster: Any = None
        self._futures: set = set()
        self._started = False
        self._gone = False  # the scheduler or the workers were lost (ExecutorLost raised)

    def fit(self, chunks: int) -> None:
        self.jobs = max(1, min(self.jobs, chunks))  # (a LocalCluster's; a cluster's is its own)

    def start(self, fn, shared, settings) -> None:
        from distributed import Client, LocalCluster, as_completed

        if self.address:
            try:
                _check_scheduler(self.address)
                self._client = Client(self.address, timeout=CONNECT_TIMEOUT)
            except Exception as exc:  # (OSError, TimeoutError; whatever distributed raises)
                raise UsageError(
                    f"--address {self.address}: cannot reach a scheduler: {_reason(exc)}"
                ) from None
            try:
                # (scatter would wait as long, then raise a bare "No valid workers found")
                self._client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
            except TimeoutError:
                raise UsageError(
                    f"--address {self.address}: the scheduler has no workers"
                    f" (none joined in {CONNECT_TIMEOUT:g} s)"
                ) from None
        else:
            # Its processes are spawned (fork + exec), so they cannot inherit a blocked or
            # ignored SIGINT without this command losing a Ctrl-C pressed while they start.
            # They get the terminal's Ctrl-C too, and stop; they are given a standard
            # error of their own, so that their KeyboardInterrupt tracebacks and logs never
            # reach the command's.
            with _quiet_children():
                try:
                    self._cluster = LocalCluster(
                        n_workers=self.jobs,
                        threads_per_worker=1,
                        processes=True,
                        dashboard_address=None,
                        silence_logs=50,  # logging.CRITICAL: the output stays the command's
                    )
                except Exception:  # (RuntimeError: Nanny failed to start)
                    script = _unguarded_script()
                    if script is None:
                        raise
                    raise UsageError(UNGUARDED.format(script=script)) from None
                self._client = Client(self._cluster)
        with self._losing(OSError):  # (nothing of the chunks runs here: no OSError of theirs)
            workers = len(self._client.scheduler_info().get("workers", {})) or 1
            # (hash=False: keys of their own, not Dask's token of every field, which took
            # 0.24 s for a 150-state FSM, and more with its compiled code cached)
            self._shared = self._client.scatter(list(shared), broadcast=True, hash=False)
        self.slots = 2 * workers
        self._fn, self._settings = fn, settings
        self._completed = as_completed()
        self._started = True

    def submit(self, index, which, seeds, carried=None) -> None:
        from distributed.client import ClosedClientError

        with self._losing(ClosedClientError):  # (the client gave up reconnecting)
            future = self._client.submit(
                _dask_task,
                index,
                self._shared[which],
                tuple(seeds),
                self._settings,
                self._fn,
                carried,
                pure=False,
            )
        self._futures.add(future)
        self._completed.add(future)

    def next_done(self) -> tuple[int, list]:
        from distributed import KilledWorker

        future = next(self._completed)
        self._futures.discard(future)
        with self._losing(KilledWorker):  # (an OSError here would be a chunk's own)
            return future.result()

    @contextlib.contextmanager
    def _losing(self, *more: type[BaseException]) -> Iterator[None]:
        """Turn a lost scheduler or lost workers into ExecutorLost: the futures they leave
        are cancelled, with distributed's reason; ``more``: what else means it."""
        from concurrent.futures import CancelledError  # (distributed's FutureCancelledError)

        lost: tuple[type[BaseException], ...] = (CancelledError, *more)
        try:
            yield
        except lost as exc:
            self._gone = True
            raise ExecutorLost(self._lost(exc)) from None

    def _lost(self, exc: BaseException) -> str:
        from distributed import KilledWorker

        reason = getattr(exc, "reason", None) or _reason(exc)
        where = f"at {self.address}" if self.address else "of this command's LocalCluster"
        client = self._client
        if reason == "scheduler-connection-lost" or client is None or client.status != "running":
            return f"lost the Dask scheduler {where}: {reason}"
        if isinstance(exc, KilledWorker):  # each worker that took the chunk died running it
            last = getattr(exc.last_worker, "address", exc.last_worker)
            return f"lost the Dask workers {where}: each one that ran a chunk died ({last} last)"
        # The usual case: the workers holding the scattered behaviors are gone, and with
        # them what every chunk needs ("already forgotten").
        return f"lost the Dask workers {where}: a chunk was cancelled ({reason})"

    def close(self, *, abort: bool = False) -> None:
        client, cluster = self._client, self._cluster
        self._client = self._cluster = None
        if not self._started:
            # Interrupted while the cluster was starting: its half-made parts complain at
            # exit (unretrieved task errors, atexit hooks) about what can no longer matter.
            atexit.register(_mute_stderr)
        with _sigpipe_ignored(), _logs_muted(self._gone):
            try:
                self._release(client, cluster, abort)
            except Exception:
                if not abort:
                    raise  # tearing down after Ctrl-C: what is left is the cluster's

    def _release(self, client, cluster, abort: bool) -> None:
        if client is not None:
            if abort and self._futures:
                client.cancel(list(self._futures))
            if self.address and getattr(self, "_shared", None):
                client.cancel(self._shared)  # a shared cluster: leave nothing behind
            client.close()
        if cluster is not None:
            cluster.close()


def _check_scheduler(address: str) -> None:
    """Raise unless a Dask scheduler answers at ``address`` within about CONNECT_TIMEOUT
    seconds. distributed's own timeout covers the TCP connection only: its handshake then
    waits for ever on a port that accepts and never answers as Dask does (an HTTP server, a
    bare listener), so the scheduler is asked who it is first, under a deadline of ours."""
    import asyncio

    from distributed.comm import connect
    from distributed.security import Security

    async def identity() -> object:
        args = Security().get_connection_args("client")  # tls://: the configured certificates
        comm = await connect(address, timeout=CONNECT_TIMEOUT, **args)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        # A second more than connect's own timeout, so that one never reached is still
        # told apart (distributed's OSError) from one that accepted and said nothing.
        answer = _in_a_thread(
            lambda: asyncio.run(asyncio.wait_for(identity(), CONNECT_TIMEOUT + 1))
        )
    except TimeoutError:
        raise TimeoutError(
            f"something accepted the connection but no Dask scheduler answered in"
            f" {CONNECT_TIMEOUT:g} s"
        ) from None
    kind = answer.get("type") if isinstance(answer, dict) else None
    if not (isinstance(kind, str) and kind.endswith("Scheduler")):  # (or a subclass's name)
        raise ConnectionError(
            f"a Dask {kind.lower()} answered, not a scheduler"
            if isinstance(kind, str)
            else "what answered is not a Dask scheduler"
        )


def _in_a_thread(work: Callable[[], Any]) -> Any:
    """``work()``'s result (or exception), computed in a thread of its own while this one
    waits. A Ctrl-C then lands here, in the waiting thread, and never inside a task of
    ``work``'s event loop: there asyncio logged it as "Task exception was never retrieved",
    a traceback, and could go on waiting out its timeout. The thread is a daemon: left
    behind by a Ctrl-C, it ends at its own deadline, or with the process."""
    import threading

    done: list[tuple[bool, Any]] = []

    def run() -> None:
        try:
            done.append((True, work()))
        except BaseException as exc:  # (handed to the waiting thread, which raises it)
            done.append((False, exc))

    thread = threading.Thread(target=run, name="roombactl-probe", daemon=True)
    thread.start()
    while thread.is_alive():
        thread.join(0.1)
    ok, value = done[0]
    if not ok:
        raise value
    return value


def _unguarded_script() -> str | None:
    """The script (``__main__``'s file) this call comes from at its top level, outside an
    ``if __name__ == "__main__":`` block, when the workers' start method imports it again
    (spawn, forkserver); else None. Asked only once a LocalCluster failed to start."""
    import dask

    if dask.config.get("distributed.worker.multiprocessing-method", "spawn") == "fork":
        return None
    path = getattr(sys.modules.get("__main__"), "__file__", None)
    line = None  # the line of the script's top level that led here
    frame: FrameType | None = sys._getframe(1)
    while frame is not None:
        if frame.f_code.co_name == "<module>" and frame.f_code.co_filename == path:
            line = frame.f_lineno
        frame = frame.f_back
    if path is None or line is None:
        return None
    try:
        source = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None
    return path if unguarded_line(source, line) else None


def unguarded_line(source: str, line: int) -> bool:
    """Whether ``line`` of a script's ``source`` lies outside every ``if __name__ ==
    "__main__":`` block (False for source that does not parse: no claim then)."""
    import ast

    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return False
    return not any(
        isinstance(node, ast.If)
        and _is_main_test(node.test)
        and node.lineno <= line <= (node.end_lineno or node.lineno)
        for node in ast.walk(tree)
    )


def _is_main_test(test) -> bool:
    """``__name__ == "__main__"``, either way round."""
    import ast

    if not (isinstance(test, ast.Compare) and len(test.ops) == 1):
        return False
    sides = {ast.dump(test.left), ast.dump(test.comparators[0])}
    wanted = {ast.dump(ast.Name("__name__", ast.Load())), ast.dump(ast.Constant("__main__"))}
    return isinstance(test.ops[0], ast.Eq) and sides == wanted


def _reason(exc: BaseException) -> str:
    """An exception out of distributed (or a process pool) as one line of text, without
    its final full stop: more follows it on the line."""
    return " ".join(str(exc).split()).rstrip(".") or type(exc).__name__


@contextlib.contextmanager
def _logs_muted(muted: bool) -> Iterator[None]:
    """When ``muted``, no logging inside the block: once the one line about a lost
    scheduler is decided, closing the client stops its attempts to reconnect, and
    distributed logs each one it stops with a traceback."""
    if not muted:
        yield
        return
    import logging

    previous = logging.root.manager.disable
    logging.disable(logging.CRITICAL)
    try:
        yield
    finally:
        logging.disable(previous)


def _mute_stderr() -> None:
    sys.stderr.flush()
    with open(os.devnull, "wb") as null:
        os.dup2(null.fileno(), 2)


def make_executor(name: str, *, jobs: int | None = None, address: str | None = None) -> Executor:
    """The executor an option names. ``jobs``: worker processes (default: all cores)."""
    options.choice("executor", name, EXECUTORS)
    if address is not None:
        if name != "dask":
            raise UsageError("--address is for --executor dask")
        check_address(address)
    jobs = max(1, jobs or os.cpu_count() or 1)
    if name == "dask":
        return Dask(address, jobs)
    return InProcess() if jobs == 1 else LocalProcesses(jobs)


MALFORMED_ADDRESS = "must look like tcp://HOST:PORT"


def address_problem(address: str) -> str:
    """Why ``address`` is no ``tcp://HOST:PORT`` (or ``tls://``), PORT in 1-65535; ''
    when it is one. Without naming it: --address or address=, its caller's way."""
    match = _ADDRESS.fullmatch(address)
    if match is None:
        return MALFORMED_ADDRESS
    if not 1 <= int(match[3]) <= 65535:
        return "the port must be 1-65535"
    return ""


def check_address(address: str) -> None:
    """Raise UsageError (naming --address) unless ``address`` is well formed."""
    problem = address_problem(address)
    if problem == MALFORMED_ADDRESS:
        raise UsageError(f"--address {MALFORMED_ADDRESS}, got {address!r}")
    if problem:
        raise UsageError(f"--address {address}: {problem}")
