"""What a batch is made of and what it returns: :class:`Job`, :class:`Outcome`, and the chunk
function every executor runs (in a worker process or in this one)."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from ..analysis.registry import measure
from ..engine import simulate

__all__ = ["Job", "Outcome", "Chunk", "run_chunk", "error_text", "warm_up"]


class Job:
    """A call to run in a worker: ``Job(fn, *args, **kwargs)``; ``fn`` must be importable by
    name (a module-level function), its arguments picklable.

    With ``run_many(..., shared=obj)`` it is called ``fn(obj, *args, **kwargs)``: ``obj`` is
    sent once per task (a chunk of jobs), not with every job.  ``fn`` may return anything (the outcome's
    ``value``), a result (measured by ``run_many``'s metrics), or an :class:`Outcome` of its own
    (its status, metrics, warning and key are kept).
    """

    __slots__ = ("fn", "args", "kwargs")

    def __init__(self, fn: Callable, *args: Any, **kwargs: Any):
        self.fn, self.args, self.kwargs = fn, args, kwargs

    def __call__(self, shared: Any = None, has_shared: bool = False) -> Any:
        if has_shared:
            return self.fn(shared, *self.args, **self.kwargs)
        return self.fn(*self.args, **self.kwargs)

    def __repr__(self) -> str:
        return f"Job({getattr(self.fn, '__qualname__', self.fn)!r}, ...)"


@dataclass
class Outcome:
    """The result of one item of a batch -- the one result type of every batch run.

    ``status``: ``"ok"`` or ``"failed"`` (``error`` then holds the exception's type and
    message; a worker process that died ``max_attempts`` times gives ``WorkerDied``);
    ``value``: the job's return value (a scenario item's :class:`~hydrorig.Result` when kept);
    ``metrics``: name -> float (NaN where a metric could not be computed, with a note in
    ``warning``); ``key``: the caller's id of the item (a sweep's run id); ``series``: the
    columns a sweep keeps; ``wall_s``: seconds in the worker; ``pid``: the worker's process.
    """

    index: int
    status: str = "ok"
    value: Any = None
    metrics: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    warning: str | None = None
    key: str | None = None
    series: Any = None
    wall_s: float = 0.0
    pid: int = 0

    @property
    def ok(self) -> bool:
        """Whether the item ran and returned a value (``status == "ok"``)."""
        return self.status == "ok"

    @property
    def run_id(self) -> str | None:
        """A sweep's name for :attr:`key`."""
        return self.key


@dataclass
class Chunk:
    """Consecutive items sent to one worker as one task (they run in order, in one process)."""

    items: list  # [(index, item), ...]
    metrics: tuple = ()  # analysis.registry.MetricSpec
    keep: bool = True  # keep a scenario item's Result as the value


def error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def _one(index: int, item: Any, chunk: Chunk, shared: Any, has_shared: bool) -> Outcome:
    t0 = time.perf_counter()
    pid = os.getpid()
    try:
        if isinstance(item, Job):
            value = item(shared, has_shared)
        else:  # a scenario (or a shipped scenario's name)
            value = simulate(item)
    except Exception as exc:  # noqa: BLE001 - recorded, the batch goes on
        return Outcome(
            index,
            "failed",
            error=error_text(exc),
            metrics={m.name: float("nan") for m in chunk.metrics},
            wall_s=time.perf_counter() - t0,
            pid=pid,
        )
    if isinstance(value, Outcome):
        value.index, value.pid = index, pid
        if not value.wall_s:
            value.wall_s = time.perf_counter() - t0
        return value
    out = Outcome(index, "ok", pid=pid)
    is_result = hasattr(value, "t") and hasattr(value, "scenario")
    if chunk.metrics and is_result:
        out.metrics, notes = measure(value, chunk.metrics)
        out.warning = "; ".join(notes) or None
    out.value = value if (chunk.keep or not is_result) else None
    out.wall_s = time.perf_counter() - t0
    return out


def run_chunk(chunk: Chunk, shared: Any = None, has_shared: bool = False) -> list[Outcome]:
    """Run every item of ``chunk`` in order; never raises for a bad item."""
    return [_one(i, item, chunk, shared, has_shared) for i, item in chunk.items]


def warm_up() -> float:
    """Load the compiled engine in this process (numba cache): a very short run. Returns seconds."""
    t0 = time.perf_counter()

    try:
        simulate("standard-step", overrides={"scenario.duration": "0.01 s", "command.times": ["0 s", "0.005 s"]})
    except Exception:  # noqa: BLE001 - warm-up is best effort
        pass
    return time.perf_counter() - t0
