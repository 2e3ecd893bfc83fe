"""What runs in a worker process (local or Dask) for each run of a sweep: build its scenario,
simulate, measure (a :class:`~hydrorig.batch.Job` of :func:`run_one`, run by
:func:`hydrorig.batch.run_many` with the sweep's :class:`RunContext` as the
shared object).

:func:`run_one` never raises for a bad run: a run whose scenario is invalid (value out of
range, impossible combination) or whose simulation blows up (:class:`SimulationError`) comes
back as ``status = "failed"`` with its error text, and the sweep goes on.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import time
from collections import OrderedDict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.registry import Evaluator
from ..batch import Outcome
from ..batch.jobs import error_text as _error_text
from ..batch.jobs import warm_up  # noqa: F401 - the sweep's name for it
from ..engine import simulate
from ..params import ParameterSet
from ..scenarios import build_scenario as _build_scenario
from .metrics import MetricSpec


@dataclass(frozen=True)
class RunContext:
    """Everything a worker needs to build and measure the runs of one sweep (picklable)."""

    fingerprint: str
    base_raw: Mapping[str, Any]
    base_params: ParameterSet
    metrics: tuple[MetricSpec, ...]
    series_columns: tuple[str, ...] | None = None
    hooks: Mapping[str, Any] = field(default_factory=dict)


_REF_CACHE: OrderedDict[str, Any] = OrderedDict()
_REF_MAX = 64


def build_scenario(ctx: RunContext, overrides: Mapping[str, Any], where: str):
    """The run's scenario: the base's raw keys plus the overrides, on the base parameter set."""
    raw = {**ctx.base_raw, **overrides}
    base_params = None if "scenario.params" in overrides else ctx.base_params
    return _build_scenario(raw, where, base_params)


def _ref_key(ctx: RunContext, overrides: Mapping[str, Any]) -> str:
    return hashlib.sha256(json.dumps([ctx.fingerprint, sorted(overrides.items())], default=repr).encode()).hexdigest()


def _simulate(ctx: RunContext, overrides: Mapping[str, Any], where: str):
    sc = build_scenario(ctx, overrides, where)
    return sc, simulate(sc)


def _die_hook(hooks: Mapping[str, Any], index: int) -> None:
    """Test hook: the worker process kills itself on run ``index``, the first ``die_times``
    times (counted by marker files in ``die_dir``, which outlive the process)."""
    d = Path(hooks["die_dir"])
    n = len(list(d.glob(f"died-{index}-*")))
    if n < int(hooks.get("die_times", 1)):
        (d / f"died-{index}-{n}").touch()
        os.kill(os.getpid(), signal.SIGKILL)


def _nan(ctx: RunContext) -> dict[str, float]:
    return {m.name: float("nan") for m in ctx.metrics}


def run_one(ctx: RunContext, index: int, rid: str, overrides: Mapping[str, Any]) -> Outcome:
    """One run: scenario, simulation, metrics. Failures are returned, not raised."""
    hooks = ctx.hooks
    if hooks:
        if index in hooks.get("die_on", ()):
            _die_hook(hooks, index)
        if hooks.get("sleep"):
            time.sleep(float(hooks["sleep"]))
        if index in hooks.get("raise_on", ()):
            return Outcome(index, "failed", error="RuntimeError: test hook", metrics=_nan(ctx), key=rid)
    t0 = time.perf_counter()
    where = f"run {rid}"
    try:
        sc, r = _simulate(ctx, overrides, where)
    except Exception as exc:  # noqa: BLE001 - recorded, the sweep goes on
        return Outcome(
            index, "failed", error=_error_text(exc), metrics=_nan(ctx), key=rid, wall_s=time.perf_counter() - t0
        )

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
    return Outcome(
        index,
        "ok",
        metrics=vals,
        warning="; ".join(notes) or None,
        key=rid,
        series=series,
        wall_s=time.perf_counter() - t0,
    )
