"""What runs in a worker process (local or Dask): build each run's scenario, simulate, measure.

:func:`run_batch` never raises for a bad run: a run whose scenario is invalid (value out of
range, impossible combination) or whose simulation blows up (:class:`SimulationError`) comes
back as ``status = "failed"`` with its error text, and the batch goes on.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .metrics import Evaluator
from .spec import RunContext

_REF_CACHE: "OrderedDict[str, Any]" = OrderedDict()
_REF_MAX = 64


@dataclass
class Task:
    """A batch of runs of one sweep, sent to a worker."""

    task_id: int
    ctx: RunContext
    runs: list[tuple[int, str, dict]]            # (index, run_id, overrides)
    attempt: int = 1


@dataclass
class Outcome:
    index: int
    run_id: str
    status: str
    error: str | None
    warning: str | None
    metrics: dict[str, float]
    series: np.ndarray | None = None
    wall_s: float = 0.0


@dataclass
class BatchResult:
    task_id: int
    outcomes: list[Outcome]
    pid: int = 0
    wall_s: float = 0.0
    extra: dict = field(default_factory=dict)


def build_scenario(ctx: RunContext, overrides: Mapping[str, Any], where: str):
    """The run's scenario: the base's raw keys plus the overrides, on the base parameter set."""
    from ..scenarios import build_scenario as _build_scenario

    raw = {**ctx.base_raw, **overrides}
    base_params = None if "scenario.params" in overrides else ctx.base_params
    return _build_scenario(raw, where, base_params)


def _ref_key(ctx: RunContext, overrides: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps([ctx.fingerprint, sorted(overrides.items())], default=repr).encode()).hexdigest()


def _simulate(ctx: RunContext, overrides: Mapping[str, Any], where: str):
    from ..engine import simulate

    sc = build_scenario(ctx, overrides, where)
    return sc, simulate(sc)


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def run_one(ctx: RunContext, index: int, rid: str, overrides: Mapping[str, Any], attempt: int = 1) -> Outcome:
    """One run: scenario, simulation, metrics. Failures are returned, not raised."""
    hooks = ctx.hooks
    if hooks:
        if index in hooks.get("die_on", ()) and attempt <= hooks.get("die_attempts", 1):
            os._exit(17)                                 # test hook: the worker process dies
        if hooks.get("sleep"):
            time.sleep(float(hooks["sleep"]))
        if index in hooks.get("raise_on", ()):
            return Outcome(index, rid, "failed", "RuntimeError: test hook", None, {m.name: float("nan") for m in ctx.metrics})
    t0 = time.perf_counter()
    where = f"run {rid}"
    try:
        sc, r = _simulate(ctx, overrides, where)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        return Outcome(index, rid, "failed", _error_text(exc), None, {m.name: float("nan") for m in ctx.metrics},
                       wall_s=time.perf_counter() - t0)

    def reference(ref_over: tuple):
        merged = {**overrides, **dict(ref_over)}
        if merged == dict(overrides):
            return r
        key = _ref_key(ctx, merged)
        if key in _REF_CACHE:
            _REF_CACHE.move_to_end(key)
            return _REF_CACHE[key]
        res = _simulate(ctx, merged, f"reference of run {rid}")[1]
        _REF_CACHE[key] = res
        while len(_REF_CACHE) > _REF_MAX:
            _REF_CACHE.popitem(last=False)
        return res

    # the run itself may be the reference of a later run of the batch
    _REF_CACHE[_ref_key(ctx, dict(overrides))] = r
    while len(_REF_CACHE) > _REF_MAX:
        _REF_CACHE.popitem(last=False)
    vals, notes = Evaluator(ctx.metrics, reference)(r, sc)
    series = None
    if ctx.series_columns:
        series = np.column_stack([r[c] for c in ctx.series_columns])
    return Outcome(index, rid, "ok", None, "; ".join(notes) or None, vals, series, time.perf_counter() - t0)


def run_batch(task: Task) -> BatchResult:
    """Run every run of ``task`` (in order); never raises for a bad run."""
    t0 = time.perf_counter()
    outs = [run_one(task.ctx, i, rid, ov, task.attempt) for i, rid, ov in task.runs]
    return BatchResult(task.task_id, outs, os.getpid(), time.perf_counter() - t0)


def warm_up() -> float:
    """Load the compiled engine in this process (numba cache): a very short run. Returns seconds."""
    t0 = time.perf_counter()
    from ..engine import simulate

    try:
        simulate("standard-step", overrides={"scenario.duration": "0.01 s", "command.times": ["0 s", "0.005 s"]})
    except Exception:  # noqa: BLE001 - warm-up is best effort
        pass
    return time.perf_counter() - t0


def worker_main(conn) -> None:
    """Loop of a local worker process: receive tasks on ``conn``, send results back.

    Exits when the parent goes away (closed pipe) or sends ``None``.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)        # the parent handles Ctrl-C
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
