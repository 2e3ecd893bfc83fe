"""Where a batch runs: this process (:class:`SerialExecutor`), local worker processes
(:class:`LocalPool`: a Dask ``LocalCluster``), or any Dask cluster (:class:`DaskExecutor`).

The local pool is Dask's own, so local and remote runs share one implementation, and a worker
that dies is Dask's business: its nanny starts a new process and the scheduler gives the lost
task to a worker again (``allowed-failures``: ``max_attempts - 1`` retries on the local pool).
A chunk of several items that still exhausts its attempts (``KilledWorker``) is split into
single items, each tried again, so that one item that kills its worker cannot take the others
down; a single item that exhausts them is a failed outcome (``WorkerDied``).

Ctrl-C (``KeyboardInterrupt``) or a set ``cancel`` event cancels every queued chunk at once;
a pool that the call started is shut down (its workers terminated), a pool passed in stays
usable.  Workers of the local pool ignore SIGINT: the parent decides.
"""

from __future__ import annotations

import contextlib
import logging
import math
import multiprocessing as mp
import multiprocessing.spawn as sp
import os
import signal
import sys
import threading
import time
import types
from collections.abc import Callable
from multiprocessing import forkserver
from typing import Any

from .jobs import Chunk, Outcome, run_chunk, warm_up

__all__ = [
    "SerialExecutor",
    "DaskExecutor",
    "LocalPool",
    "Cancelled",
    "BatchError",
    "default_workers",
    "executor_for",
    "auto_chunk",
]

OnChunk = Callable[[list[Outcome]], None]


class Cancelled(Exception):
    """A batch stopped by its ``cancel`` event (the queued work was cancelled)."""


class BatchError(RuntimeError):
    """The executor itself failed (a lost scheduler, an unusable cluster); the batch stopped."""


def default_workers() -> int:
    """Worker processes by default: all the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def auto_chunk(n_items: int, n_workers: int, cap: int = 256) -> int:
    """Items per task for ``n_items`` items on ``n_workers`` workers: at least four tasks per
    worker (load balance), at most ``cap`` items a task."""
    return max(1, min(cap, math.ceil(n_items / (max(1, n_workers) * 4))))


def _died(chunk: Chunk, attempts: int | str) -> list[Outcome]:
    return [
        Outcome(
            i,
            "failed",
            error=f"WorkerDied: the worker process died while running this item ({attempts} attempts)",
            metrics={m.name: float("nan") for m in chunk.metrics},
        )
        for i, _ in chunk.items
    ]


def _split(chunk: Chunk) -> list[Chunk]:
    return [Chunk([it], chunk.metrics, chunk.keep) for it in chunk.items]


# ------------------------------------------------------------------------------ this process
class SerialExecutor:
    """Every chunk in this process, one after the other (``n_workers = 1``): no start-up, for
    debugging, small batches and code that runs inside a worker already."""

    n_workers = 1
    restarts = 0
    startup_s = 0.0
    backend = "in-process"

    def start(self) -> SerialExecutor:
        """Nothing to start: this process runs the chunks."""
        return self

    def close(self) -> None:
        """Nothing to close."""

    terminate = close

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        return False

    def run_chunks(
        self,
        chunks: list[Chunk],
        on_chunk: OnChunk,
        *,
        shared: Any = None,
        has_shared: bool = False,
        max_attempts: int = 3,
        cancel=None,
    ) -> None:
        """Run ``chunks`` one after the other, ``on_chunk(outcomes)`` after each; ``shared`` (when
        ``has_shared``) is every job's first argument; ``cancel`` (an event) stops before the
        next chunk; ``max_attempts`` does not apply here (no worker process to lose)."""
        for c in chunks:
            if cancel is not None and cancel.is_set():
                raise Cancelled("cancelled")
            on_chunk(run_chunk(c, shared, has_shared))


# ------------------------------------------------------------------------------ Dask
@contextlib.contextmanager
def _ctrl_c_sets(event: threading.Event, on_signal: Any = None):
    """While waiting on a cluster, Ctrl-C (SIGINT) sets ``event`` (and calls ``on_signal``)
    instead of raising wherever the main thread happens to be (inside a Dask finalizer a
    KeyboardInterrupt is swallowed); the wait loop then raises it.  Only with Python's default
    handler, in the main thread."""
    if (
        threading.current_thread() is not threading.main_thread()
        or signal.getsignal(signal.SIGINT) is not signal.default_int_handler
    ):
        yield
        return

    def handler(signum, frame):
        event.set()
        if on_signal is not None:
            on_signal()

    signal.signal(signal.SIGINT, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)


class DaskExecutor:
    """Chunks on a Dask cluster: ``DaskExecutor("tcp://host:port")``, a ``distributed.Client``
    or a cluster object (anything with ``scheduler_address``).  The workers need hydrorig
    installed; results come back to this process."""

    backend = "dask"
    _counts_deaths = False

    def __init__(self, scheduler: Any = None, timeout: float = 20.0):
        self._scheduler = scheduler
        self._timeout = timeout
        self.client: Any = None  # a distributed.Client, or the client-like object given
        self._own_client = False
        self.restarts = 0
        self.startup_s = 0.0
        self.n_workers = 1

    def start(self) -> DaskExecutor:
        """Connect to the scheduler (the client given, or a new one); idempotent."""
        if self.client is not None:
            return self
        # dask and distributed are imported when a Dask pool starts: about a second at import,
        # which a serial batch, import hydrorig and the CLI's start do not pay
        from distributed import Client

        s = self._scheduler
        if hasattr(s, "submit"):
            self.client = s
        else:
            addr = getattr(s, "scheduler_address", s)
            try:
                self.client = Client(str(addr), timeout=self._timeout, set_as_default=False)
            except (OSError, TimeoutError) as exc:
                raise BatchError(f"cannot connect to the Dask scheduler {addr}: {exc}") from None
            self._own_client = True
        self.n_workers = max(1, sum(self.client.nthreads().values()))
        return self

    def close(self) -> None:
        """Close the client this executor opened (not a cluster or client it was given)."""
        if self._own_client and self.client is not None:
            with contextlib.suppress(Exception):
                self.client.close()
        self.client = None

    def terminate(self) -> None:
        """Stop after an error or Ctrl-C: as :meth:`close` (the queued work is cancelled already)."""
        self.close()

    def __enter__(self):
        return self.start()

    def __exit__(self, exc_type, *exc):
        (self.terminate if exc_type is not None else self.close)()
        return False

    # -- hooks of the local pool
    def _before(self, max_attempts: int) -> None:
        pass

    def _deaths(self) -> int:
        return 0

    def run_chunks(
        self,
        chunks: list[Chunk],
        on_chunk: OnChunk,
        *,
        shared: Any = None,
        has_shared: bool = False,
        max_attempts: int = 3,
        cancel=None,
    ) -> None:
        """Submit every chunk, hand each finished one to ``on_chunk(outcomes)`` in this thread; a
        chunk lost with its workers (``KilledWorker``) is split and resubmitted, a single item
        that is lost ``max_attempts`` times is a ``WorkerDied`` outcome.  ``shared`` (when
        ``has_shared``) is every job's first argument.  Ctrl-C or ``cancel`` (an event) cancels
        what is queued and raises ``KeyboardInterrupt`` or :class:`Cancelled`."""
        from distributed import as_completed

        try:
            from distributed import KilledWorker
        except ImportError:  # pragma: no cover
            from distributed.scheduler import KilledWorker
        self.start()
        self._before(max_attempts)
        client = self.client
        d0 = self._deaths()
        # the shared object travels inside each task, not scattered: scattered data lost with
        # the last worker that held it cannot be recomputed, a task's own arguments can
        sh = shared if has_shared else None
        futs: dict = {}
        ac: Any = None  # distributed.as_completed once every chunk is submitted

        def submit(c: Chunk) -> None:
            f = client.submit(run_chunk, c, sh, has_shared, pure=False)
            futs[f] = c
            if ac is not None:
                ac.add(f)

        interrupted = threading.Event()
        try:
            with _ctrl_c_sets(interrupted):
                for c in chunks:
                    submit(c)
                ac = as_completed(list(futs), loop=client.loop)
                while futs:
                    while not ac.has_ready():
                        if interrupted.wait(0.02) or (cancel is not None and cancel.is_set()):
                            break
                    if interrupted.is_set():
                        raise KeyboardInterrupt
                    if cancel is not None and cancel.is_set():
                        raise Cancelled("cancelled")
                    self._take(next(ac), futs, submit, on_chunk, max_attempts, KilledWorker)
        except BaseException:
            with contextlib.suppress(Exception):
                client.cancel(list(futs), force=True)
            raise
        finally:
            self.restarts += self._deaths() - d0

    def _take(self, f, futs: dict, submit, on_chunk: OnChunk, max_attempts: int, KilledWorker) -> None:
        """One finished task: its outcomes to ``on_chunk``; a chunk lost with its workers split and resubmitted."""
        c = futs.pop(f)
        try:
            res = f.result()
        except KilledWorker:
            if not self._counts_deaths:  # a remote cluster: at least one death per KilledWorker
                self.restarts += 1
            if len(c.items) > 1:
                for part in _split(c):
                    submit(part)
            else:
                on_chunk(_died(c, max_attempts))
            return
        except Exception as exc:  # noqa: BLE001 - a lost scheduler etc.: stop
            if f.status == "cancelled":
                raise BatchError("the cluster cancelled the work") from None
            raise BatchError(f"the cluster failed: {type(exc).__name__}: {exc}") from exc
        on_chunk(res)


# ------------------------------------------------------------------------------ local pool
@contextlib.contextmanager
def _without_main():
    """Hide the caller's ``__main__`` while the fork server starts.

    A process started by ``spawn`` or ``forkserver`` re-imports the parent's main script
    unless told otherwise; a worker needs nothing from it (its code is in hydrorig), and
    re-running a script that calls ``run_many`` at top level (no ``if __name__ ==
    "__main__"`` guard), or stdin, would fail.
    """
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        if main is not None:
            sys.modules["__main__"] = main


_FORKSERVER_PRELOAD: list[str] = []
_WORKER_NAME = "Dask Worker process"


def _no_main_in_workers() -> None:
    """Dask's nannies start (and restart) worker processes from their own thread, at any time:
    leave the caller's main script out of what a Dask worker process is prepared with, as
    :func:`_without_main` does for the fork server itself."""
    if getattr(sp.get_preparation_data, "_hydrorig", False):
        return
    orig = sp.get_preparation_data

    def get_preparation_data(name, *args, **kwargs):
        d = orig(name, *args, **kwargs)
        if str(name).startswith(_WORKER_NAME):
            d.pop("init_main_from_name", None)
            d.pop("init_main_from_path", None)
        return d

    get_preparation_data._hydrorig = True  # type: ignore[attr-defined]  # a function attribute: the mark of the patch
    sp.get_preparation_data = get_preparation_data


def _stop_forkserver() -> None:
    """Kill the fork server (Ctrl-C while a pool starts: the workers it has not forked yet are
    then never started, and the half-built cluster fails at once); a later pool starts another."""
    pid = getattr(forkserver._forkserver, "_forkserver_pid", None)
    if pid:
        logging.disable(logging.CRITICAL)
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)


def _forkserver(preload: tuple[str, ...] = ()) -> str:
    """Start method of the local workers: a fork server preloaded with hydrorig, the warm engine
    and the caller's ``preload`` modules (workers and their replacements start in milliseconds,
    warm), else ``spawn``.  The fork server is one per process, preloaded when it starts: a
    later pool's extra modules are imported by its workers' first tasks instead."""
    _no_main_in_workers()
    if "forkserver" not in mp.get_all_start_methods():  # pragma: no cover - not POSIX
        return "spawn"
    mods = ["hydrorig.batch._preload", *preload]
    if not _FORKSERVER_PRELOAD or any(m not in _FORKSERVER_PRELOAD for m in mods):
        _FORKSERVER_PRELOAD.extend(m for m in mods if m not in _FORKSERVER_PRELOAD)
        mp.get_context("forkserver").set_forkserver_preload(list(_FORKSERVER_PRELOAD))
        try:  # keep Dask from replacing the preload list
            import distributed.utils as du

            du._forkserver_preload_set = True
        except (ImportError, AttributeError):  # pragma: no cover
            pass
    # start the fork server now with Ctrl-C ignored: a terminal's SIGINT goes to the whole process
    # group, and one that came while the server imports its preload would print a traceback from
    # it; the server and the workers forked from it keep ignoring SIGINT (this process stops them)
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            forkserver.ensure_running()
        finally:
            signal.signal(signal.SIGINT, old)
    return "forkserver"


class LocalPool(DaskExecutor):
    """Local worker processes, warmed up once, reusable across batches: a Dask
    ``LocalCluster`` (one single-threaded worker process per core by default) on 127.0.0.1.
    ``preload``: names of the modules the jobs need (``"hydrorig.sweep.worker"``), imported
    once in the fork server the workers start from, so that no worker imports them itself.

    >>> with LocalPool(2) as pool:                     # doctest: +SKIP
    ...     outs = run_many(scenarios, ["rise_time"], pool)
    ...     run_sweep("constant-load-campaign", "out/c5", pool=pool)
    """

    backend = "local"
    _counts_deaths = True

    def __init__(
        self,
        workers: int | None = None,
        *,
        max_attempts: int = 3,
        memory_limit: str | int = "auto",
        preload: tuple[str, ...] | list[str] = (),
    ):
        super().__init__(None)
        self.preload = tuple(preload)  # modules the workers' tasks need, imported once in the fork server
        self.n_workers = max(1, int(workers or default_workers()))
        self.max_attempts = max(1, int(max_attempts))
        self._memory_limit = memory_limit
        self.cluster: Any = None  # distributed.LocalCluster while started
        self._plugin: Any = None
        self._config: Any = None  # the dask.config.set context while started
        self.warm_s: list[float] = []

    def start(self) -> LocalPool:
        """Start the cluster and its workers (warm, answering); idempotent.  A Ctrl-C while they
        start is held until they are up (a cluster stopped half-built leaves worker processes
        that fail noisily), then the pool is stopped and ``KeyboardInterrupt`` raised."""
        if self.cluster is not None:
            return self
        interrupted = threading.Event()
        from distributed.deploy.spec import SpecCluster  # Dask: imported when a pool starts

        before = set(SpecCluster._instances)
        try:
            with _ctrl_c_sets(interrupted, on_signal=_stop_forkserver):
                self._start()
        except Exception:
            if not interrupted.is_set():
                raise
        if interrupted.is_set():
            logging.disable(logging.CRITICAL)
            try:
                self.terminate()
                for cl in set(SpecCluster._instances) - before:  # a cluster stopped half-built
                    with contextlib.suppress(BaseException):
                        cl.close(timeout=2)
                    SpecCluster._instances.discard(cl)
            finally:
                logging.disable(logging.NOTSET)
            raise KeyboardInterrupt
        return self

    def _start(self) -> None:
        import dask
        from distributed import Client, LocalCluster

        t0 = time.perf_counter()
        method = _forkserver(self.preload)
        # read by every nanny when it (re)starts a worker process: global while the pool is open.
        # One task per worker at a time; no statistical profiler (a stack sample every 10 ms), no
        # GIL monitor, and the housekeeping loops (event-loop tick, memory and system monitors)
        # slowed down: on a machine with as many workers as cores they take time from the runs.
        self._config = dask.config.set(
            {
                "distributed.worker.multiprocessing-method": method,
                "distributed.scheduler.worker-saturation": 1.0,
                "distributed.worker.profile.enabled": False,
                "distributed.admin.system-monitor.gil.enabled": False,
                "distributed.admin.system-monitor.interval": "2s",
                "distributed.admin.tick.interval": "500ms",
                "distributed.worker.memory.monitor-interval": "1s",
            }
        )
        try:
            with _without_main():
                self.cluster = LocalCluster(
                    n_workers=self.n_workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    dashboard_address=None,
                    silence_logs=logging.CRITICAL,
                    memory_limit=self._memory_limit,
                    preload=["hydrorig.batch._worker"],
                    scheduler_kwargs={"allowed_failures": self.max_attempts - 1, "dashboard": False},
                )
        except BaseException:
            self._restore()
            raise
        self.client = Client(self.cluster, set_as_default=False)
        self._own_client = True
        from distributed.diagnostics.plugin import SchedulerPlugin

        class _Deaths(SchedulerPlugin):
            n = 0

            def remove_worker(self, scheduler=None, worker=None, **kwargs):
                self.n += 1

        self._plugin = _Deaths()
        self.cluster.scheduler.add_plugin(self._plugin, name="hydrorig-worker-deaths")

        self.warm_s = list(self.client.run(warm_up).values())  # every worker up, warm and answering
        self.startup_s = time.perf_counter() - t0

    def _before(self, max_attempts: int) -> None:
        self.cluster.scheduler.allowed_failures = max(0, int(max_attempts) - 1)

    def _deaths(self) -> int:
        return self._plugin.n if self._plugin is not None else 0

    def _restore(self) -> None:
        if self._config is not None:
            with contextlib.suppress(Exception):
                self._config.__exit__(None, None, None)
            self._config = None

    def close(self) -> None:
        """Shut the cluster down (its workers finish what runs) and restore Dask's settings."""
        if self.cluster is None:
            return
        self._plugin = None
        with contextlib.suppress(Exception):
            self.client.close()
        with contextlib.suppress(Exception):
            self.cluster.close(timeout=10)
        self.client = self.cluster = None
        self._restore()

    def terminate(self) -> None:
        """Stop now: kill the worker processes (running items are lost), then close."""
        if self.cluster is None:
            return
        self._plugin = None
        # the scheduler logs the lost connections of the killed workers (with tracebacks, at
        # CRITICAL): expected here, so not shown; logging is restored once the cluster is down
        logging.disable(logging.CRITICAL)
        try:
            for nanny in list(getattr(self.cluster, "workers", {}).values()):
                with contextlib.suppress(Exception):
                    nanny.close_gracefully(reason="hydrorig-terminate")  # no restart of the killed worker
                    if nanny.pid:
                        os.kill(nanny.pid, signal.SIGKILL)
            self.close()
        finally:
            logging.disable(logging.NOTSET)


def executor_for(executor: Any = None, n_items: int | None = None):
    """``(executor, owned)`` for ``run_many``'s ``executor`` argument: None, 0 or 1 this process;
    an int n >= 2 a new local pool of n workers (at most one per task); a scheduler address,
    ``distributed.Client`` or cluster object a Dask executor; an executor as it is.  ``n_items``:
    the number of tasks, when known (a local pool has no more workers than that)."""
    if executor is None or (isinstance(executor, int) and not isinstance(executor, bool) and executor <= 1):
        return SerialExecutor(), True
    if isinstance(executor, bool):
        raise TypeError(f"executor={executor!r}: give a worker count, an address, a client or an executor")
    if isinstance(executor, int):
        n = executor if n_items is None else max(1, min(executor, n_items))
        return (LocalPool(n), True) if n > 1 else (SerialExecutor(), True)
    if isinstance(executor, (SerialExecutor, DaskExecutor)):
        return executor, False
    if isinstance(executor, str) or hasattr(executor, "submit") or hasattr(executor, "scheduler_address"):
        return DaskExecutor(executor), True
    raise TypeError(f"executor={executor!r}: give a worker count, an address, a client or an executor")
