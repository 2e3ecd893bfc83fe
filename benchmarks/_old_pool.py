"""The hand-made process pool that ran sweeps before hydrorig.batch, kept for the benchmark only
(benchmarks/bench_sweep.py compares its throughput with the batch runner's local pool).

Taken unchanged from the last version of src/hydrorig/sweep/executors.py that had it, with the
worker protocol of src/hydrorig/sweep/worker.py (Task, BatchResult, run_batch, worker_main)
beside it; a run is hydrorig.sweep.worker.run_one, as in the batch runner.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import sys
import time
import types
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import wait

from hydrorig.batch import Outcome, warm_up
from hydrorig.sweep.errors import SweepError
from hydrorig.sweep.worker import run_one


@dataclass
class Task:
    """A batch of runs of one sweep, sent to a worker."""

    task_id: int
    ctx: object
    runs: list  # (index, run_id, overrides)
    attempt: int = 1


@dataclass
class BatchResult:
    task_id: int
    outcomes: list
    pid: int = 0
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)


def run_batch(task: Task) -> BatchResult:
    t0 = time.perf_counter()
    outs = [run_one(task.ctx, i, rid, ov) for i, rid, ov in task.runs]
    return BatchResult(task.task_id, outs, os.getpid(), time.perf_counter() - t0)


def worker_main(conn) -> None:
    """Loop of a local worker process: receive tasks on ``conn``, send results back."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent handles Ctrl-C
    warm = warm_up()
    try:
        conn.send(("ready", os.getpid(), warm))
        while True:
            msg = conn.recv()
            if msg is None:
                break
            res = run_batch(msg)
            conn.send(("done", res))
    except (EOFError, BrokenPipeError, ConnectionResetError, KeyboardInterrupt):
        pass
    finally:
        try:
            conn.close()
        except OSError:
            pass


OnResult = Callable[[BatchResult], None]


def default_workers() -> int:
    """Worker processes by default: all the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@contextlib.contextmanager
def _without_main():
    """Hide the caller's ``__main__`` while a worker is spawned.

    A spawned child re-imports the parent's main script unless told otherwise; a worker needs
    nothing from it (its code is in hydrorig), and re-running a script that calls
    ``run_sweep`` at top level (no ``if __name__ == "__main__"`` guard), or stdin, would fail.
    """
    main = sys.modules.get("__main__")
    sys.modules["__main__"] = types.ModuleType("__main__")
    try:
        yield
    finally:
        if main is not None:
            sys.modules["__main__"] = main


def _died(task: Task, attempts: int) -> BatchResult:
    outs = [
        Outcome(
            i,
            "failed",
            error=f"WorkerDied: the worker process died while running this run ({attempts} attempts)",
            metrics={m.name: float("nan") for m in task.ctx.metrics},
            key=rid,
        )
        for i, rid, _ in task.runs
    ]
    return BatchResult(task.task_id, outs)


def _retry(task: Task, queue: deque, on_result: OnResult, max_attempts: int, next_id: list[int]) -> None:
    """Requeue a batch whose worker died: split into single runs, bounded attempts."""
    attempt = task.attempt + 1
    if attempt > max_attempts:
        on_result(_died(task, task.attempt))
        return
    if len(task.runs) > 1:
        for run in task.runs:
            next_id[0] += 1
            queue.appendleft(Task(next_id[0], task.ctx, [run], attempt))
    else:
        queue.appendleft(Task(task.task_id, task.ctx, task.runs, attempt))


class LocalPool:
    """A pool of local worker processes, warmed up once, reusable across sweeps.

    Workers are forked from a fork server that has loaded the engine once (``forkserver``
    start method where available, else ``spawn``), so starting or replacing a worker is cheap;
    the caller's ``__main__`` is never re-imported in a worker.

    >>> with LocalPool(2) as pool:                     # doctest: +SKIP
    ...     run_sweep("constant-load-campaign", "out/c5", pool=pool)
    """

    def __init__(self, workers: int | None = None, start_method: str | None = None):
        self.n_workers = max(1, int(workers or default_workers()))
        if start_method is None:
            start_method = "forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"
        self._ctx = mp.get_context(start_method)
        if start_method == "forkserver":
            # the fork server imports hydrorig and warms the engine once; workers fork from it warm
            self._ctx.set_forkserver_preload(["hydrorig.batch._preload"])
        self._procs: dict[int, tuple] = {}  # slot -> (process, conn)
        self._ready: dict[int, bool] = {}
        self.warm_s: list[float] = []
        self.restarts = 0
        self._started = False

    # -------------------------------------------------------------- lifecycle
    def _spawn(self, slot: int) -> None:
        parent, child = self._ctx.Pipe(duplex=True)
        p = self._ctx.Process(target=worker_main, args=(child,), daemon=True, name=f"hydrorig-sweep-{slot}")
        if self._ctx.get_start_method() == "fork":
            p.start()
        else:
            with _without_main():
                p.start()
        child.close()
        self._procs[slot] = (p, parent)
        self._ready[slot] = False

    def start(self) -> LocalPool:
        if not self._started:
            for s in range(self.n_workers):
                self._spawn(s)
            self._started = True
        return self

    def wait_ready(self, timeout: float = 120.0) -> None:
        """Block until every worker has loaded the engine."""
        t_end = time.monotonic() + timeout
        while not all(self._ready.values()):
            conns = {c: s for s, (p, c) in self._procs.items() if not self._ready[s]}
            sentinels = {p.sentinel: s for s, (p, c) in self._procs.items() if not self._ready[s]}
            left = t_end - time.monotonic()
            if left <= 0:
                raise SweepError("local workers", "-", "workers did not start in time", f"start within {timeout:g} s")
            for obj in wait(list(conns) + list(sentinels), timeout=left):
                if obj in conns:
                    s = conns[obj]
                    try:
                        msg = obj.recv()
                    except (EOFError, OSError):
                        continue
                    if msg[0] == "ready":
                        self._ready[s] = True
                        self.warm_s.append(msg[2])
                elif obj in sentinels:
                    raise SweepError(
                        "local workers",
                        "-",
                        "a worker process died while starting",
                        "a working installation: try `hydrorig sweep ... --workers 0` to see the error",
                    )

    def close(self) -> None:
        for _s, (_p, c) in list(self._procs.items()):
            try:
                c.send(None)
            except (OSError, BrokenPipeError, ValueError):
                pass
        for _s, (p, c) in list(self._procs.items()):
            p.join(timeout=2.0)
            if p.is_alive():
                p.terminate()
                p.join(timeout=2.0)
            try:
                c.close()
            except OSError:
                pass
        self._procs.clear()
        self._ready.clear()
        self._started = False

    def terminate(self) -> None:
        for _s, (p, _c) in list(self._procs.items()):
            if p.is_alive():
                p.terminate()
        self.close()

    def __enter__(self) -> LocalPool:
        return self.start()

    def __exit__(self, exc_type, *exc) -> bool:
        if exc_type is not None:
            self.terminate()
        else:
            self.close()
        return False

    # -------------------------------------------------------------- running
    def run(self, tasks: list[Task], on_result: OnResult, max_attempts: int = 3) -> None:
        """Run ``tasks``; ``on_result`` is called in this thread as each batch finishes."""
        self.start()
        queue: deque[Task] = deque(tasks)
        busy: dict[int, Task] = {}
        next_id = [max((t.task_id for t in tasks), default=0) + 1_000_000]
        idle_deaths = 0
        while queue or busy:
            for s in list(self._procs):
                if s not in busy and self._ready[s] and queue:
                    task = queue.popleft()
                    try:
                        self._procs[s][1].send(task)
                    except (OSError, BrokenPipeError):
                        queue.appendleft(task)  # the sentinel will show the death below
                        continue
                    busy[s] = task
            conns = {c: s for s, (p, c) in self._procs.items()}
            sentinels = {p.sentinel: s for s, (p, c) in self._procs.items()}
            ready = wait(list(conns) + list(sentinels), timeout=1.0)
            dead: set[int] = set()
            for obj in ready:
                if obj in conns:
                    s = conns[obj]
                    try:
                        msg = obj.recv()
                    except (EOFError, OSError):
                        dead.add(s)
                        continue
                    if msg[0] == "ready":
                        self._ready[s] = True
                        self.warm_s.append(msg[2])
                    elif msg[0] == "done":
                        busy.pop(s, None)
                        on_result(msg[1])
            for obj in ready:
                if obj in sentinels:
                    dead.add(sentinels[obj])
            for s in dead:
                p, c = self._procs[s]
                if p.is_alive():
                    continue
                p.join(timeout=1.0)
                try:
                    c.close()
                except OSError:
                    pass
                task = busy.pop(s, None)
                self.restarts += 1
                if task is None:
                    idle_deaths += 1
                    if idle_deaths > 3 * self.n_workers:
                        raise SweepError(
                            "local workers",
                            "-",
                            "worker processes keep dying before taking work",
                            "a working installation: try `--workers 0` to see the error",
                        )
                self._spawn(s)
                if task is not None:
                    _retry(task, queue, on_result, max_attempts, next_id)
