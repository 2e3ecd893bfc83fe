"""One batch runner for every tool that runs many simulations: :func:`run_many`.

Sweeps, experiments, calibration and the reproduction report all run their batches through
it, on one of three executors: this process (:class:`SerialExecutor`, ``executor=None`` or 1),
local worker processes (:class:`LocalPool`, a Dask ``LocalCluster``; ``executor=N``) or a Dask
cluster (:class:`DaskExecutor`, an address or a client).  Results come back in input order, one
:class:`Outcome` per item, and the same items give bitwise the same outcomes on every executor.

>>> import hydrorig as hr
>>> from hydrorig.batch import run_many, LocalPool
>>> scs = [hr.load_scenario("standard-step", {"load.backpressure": f"{p} MPa"}) for p in (2, 5, 8)]
>>> outs = run_many(scs, ["rise_time", "percent_overshoot"])           # doctest: +SKIP
>>> with LocalPool(2) as pool:                                           # doctest: +SKIP
...     outs = run_many(scs, {"rise": "rise_time", "p_max": {"recipe": "max", "column": "pump_pressure_Pa"}}, pool)
>>> [o.metrics["rise"] for o in outs]                                    # doctest: +SKIP

This package sits on the engine and the analysis toolkit and imports nothing above them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from ..analysis.registry import specs_of
from .jobs import Chunk, Job, Outcome, warm_up
from .pool import (
    BatchError,
    Cancelled,
    DaskExecutor,
    LocalPool,
    SerialExecutor,
    auto_chunk,
    default_workers,
    executor_for,
)

__all__ = [
    "run_many",
    "Job",
    "Outcome",
    "SerialExecutor",
    "LocalPool",
    "DaskExecutor",
    "Cancelled",
    "BatchError",
    "default_workers",
    "executor_for",
    "auto_chunk",
    "warm_up",
]

_NOTHING = object()


def run_many(
    items: Iterable[Any],
    metrics: Any = None,
    executor: Any = None,
    *,
    chunk: int | None = None,
    shared: Any = _NOTHING,
    keep: bool | None = None,
    on_done: Callable[[list[Outcome]], None] | None = None,
    cancel: Any = None,
    max_attempts: int = 3,
) -> list[Outcome]:
    """Run many simulations (or jobs) and return one :class:`Outcome` per item, in input order.

    Parameters
    ----------
    items : iterable
        Scenarios (:class:`~hydrorig.Scenario` or a shipped scenario's name: simulated with
        :func:`hydrorig.simulate`) and/or :class:`Job` objects (a function and its arguments).
    metrics : list, dict or None
        Named metrics of :mod:`hydrorig.analysis.registry` measured on every result
        (``["rise_time", "percent_overshoot"]``, or ``{name: metric or options}``); a metric that
        cannot be computed is NaN with a note in the outcome's ``warning``.
    executor : None, int, str, client or executor
        None or 1: this process; N >= 2: a local pool of N worker processes, started and shut
        down by this call; a Dask scheduler address, ``distributed.Client`` or cluster: that
        cluster; an executor (:class:`LocalPool`, ...): used and left open.
    chunk : int, optional
        Items per task (consecutive items run in one worker, in order); default: at least four
        tasks per worker.
    shared : object, optional
        Sent with each task (once per chunk, not per item); every :class:`Job` is then called
        ``fn(shared, *args)``.
    keep : bool, optional
        Keep each scenario's :class:`~hydrorig.Result` as the outcome's ``value`` (default:
        only when no metrics are asked for).
    on_done : callable, optional
        Called in this thread with the outcomes of every finished task as they arrive (for
        progress bars and incremental storage).
    cancel : threading.Event, optional
        When set, the queued work is cancelled and :class:`Cancelled` raised.  Ctrl-C
        (``KeyboardInterrupt``) does the same and is re-raised.
    max_attempts : int
        Tries of an item whose worker process died (the local pool; a remote cluster uses its
        own ``allowed-failures``); then it is a failed outcome (``WorkerDied``).

    Never raises for a bad item: its outcome has ``status = "failed"`` and the error.
    """
    items = list(items)
    specs = specs_of(metrics)
    keep = (not specs) if keep is None else bool(keep)
    ex, own = executor_for(executor, len(items))
    has_shared = shared is not _NOTHING
    results: list[Outcome | None] = [None] * len(items)

    def take(outs: list[Outcome]) -> None:
        for o in outs:
            results[o.index] = o
        if on_done is not None:
            on_done(outs)

    ok = False
    try:
        if items:
            ex.start()
            size = (
                max(1, int(chunk))
                if chunk
                else (1 if isinstance(ex, SerialExecutor) else auto_chunk(len(items), ex.n_workers))
            )
            indexed = list(enumerate(items))
            chunks = [Chunk(indexed[j : j + size], specs, keep) for j in range(0, len(indexed), size)]
            ex.run_chunks(
                chunks,
                take,
                shared=shared if has_shared else None,
                has_shared=has_shared,
                max_attempts=max_attempts,
                cancel=cancel,
            )
        ok = True
    finally:
        if own:
            (ex.close if ok else ex.terminate)()
    return results  # type: ignore[return-value]
