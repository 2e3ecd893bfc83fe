"""Run a sweep: skip what is finished, batch the rest, execute, stream to disk, consolidate."""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import pyarrow as pa
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..batch import BatchError, DaskExecutor, Job, LocalPool, Outcome, SerialExecutor, default_workers, run_many
from ..params import load as load_params
from ..scenarios import Scenario, load_scenario
from . import keys as K
from .errors import SweepError
from .metrics import parse_metric
from .spec import RunContext, SweepSpec, load_sweep, parse_series_formats
from .store import Store, outcome_dict, table
from .worker import run_one

# seconds of one simulated second at 1 kHz control and 10 substeps, after warm-up (engine + metrics)
_RUN_COST_PER_SIM_S = 1.6e-3
_TARGET_TASK_S = 0.25


@dataclass
class SweepStats:
    """Counts and timings of one session of a sweep (also written to OUT/summary.json)."""

    name: str = ""
    total: int = 0
    reused: int = 0
    new: int = 0
    ok: int = 0
    failed: int = 0
    failed_new: int = 0
    batches: int = 0
    batch_size: int = 0
    workers: int = 0
    backend: str = ""
    wall_s: float = 0.0
    run_s: float = 0.0  # summed per-run time in the workers (engine + metrics)
    startup_s: float = 0.0  # starting and warming the workers
    compute_s: float = 0.0  # from workers ready to the last result
    worker_restarts: int = 0
    out_dir: str = ""
    errors: list = field(default_factory=list)

    @property
    def rate(self) -> float:
        """New runs per second of wall time in this session (worker start-up included)."""
        return self.new / self.wall_s if self.wall_s > 0 else math.nan

    @property
    def throughput(self) -> float:
        """New runs per second once the workers are warm (results written to disk included)."""
        return self.new / self.compute_s if self.compute_s > 0 else math.nan


@dataclass
class SweepOutcome:
    table: pa.Table
    stats: SweepStats


def auto_batch(spec_or_duration: SweepSpec | float, n_todo: int, n_workers: int) -> int:
    """Runs per task: enough to amortise the per-task overhead (~0.25 s of work a task), small
    enough that every worker gets several tasks (load balance, frequent saves).

    ``spec_or_duration``: the sweep, or the simulated duration of one run [s] (at 1 kHz and
    10 substeps, with its reference runs); ``n_todo``: the runs to do; ``n_workers``: the
    workers that share them."""
    if isinstance(spec_or_duration, SweepSpec):
        b = spec_or_duration.base
        n_ref = len({m.reference for m in spec_or_duration.metrics if m.reference})
        sim_s = b.duration * b.control_rate / 1000.0 * max(b.substeps, 10) / 10.0 * (1 + n_ref)
    else:
        sim_s = float(spec_or_duration)
    est = max(1e-4, sim_s * _RUN_COST_PER_SIM_S)
    cap = max(1, int(_TARGET_TASK_S / est))
    per = max(1, math.ceil(n_todo / (max(1, n_workers) * 4)))
    return max(1, min(cap, per, 256))


class _Bar:
    """A rich progress bar on stderr: done, failed, rate, elapsed, ETA."""

    def __init__(self, name: str, total: int, done: int, failed: int):
        self.p = Progress(
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("[red]{task.fields[failed]} failed"),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("ETA"),
            TimeRemainingColumn(),
            console=Console(stderr=True),
            transient=not sys.stderr.isatty(),
        )
        self.t0 = time.perf_counter()
        self.name = name
        self.p.start()
        self.task = self.p.add_task(name, total=total, completed=done, failed=failed, rate="starting")

    def ready(self) -> None:
        """Workers are up: the rate counts from now."""
        self.t0 = time.perf_counter()
        self.p.update(self.task, rate="")

    def update(self, new_done: int, failed: int, advance: int) -> None:
        dt = time.perf_counter() - self.t0
        rate = f"{new_done / dt:.1f} runs/s" if dt > 0 else ""
        self.p.update(self.task, advance=advance, failed=failed, rate=rate)

    def close(self) -> None:
        self.p.stop()


PRELOAD = ("hydrorig.sweep.worker",)  # what the workers of a sweep import


def _executor(workers: int | None, scheduler: Any, pool: Any, n_tasks: int, max_attempts: int = 3):
    """(executor, owned, backend) of a sweep: the pool given, a Dask cluster, this process
    (``workers`` 0 or 1) or a new local pool (at most one worker per task)."""
    if pool is not None:
        return pool, False, getattr(pool, "backend", type(pool).__name__)
    if scheduler is not None:
        return DaskExecutor(scheduler), True, "dask"
    n = min(int(default_workers() if workers is None else workers), max(1, n_tasks))
    if n <= 1:
        return SerialExecutor(), True, "in-process"
    return LocalPool(n, max_attempts=max_attempts, preload=PRELOAD), True, "local"


def _start(ex, where: str = "--scheduler"):
    try:
        return ex.start()
    except BatchError as exc:
        raise SweepError(
            where,
            str(getattr(ex, "_scheduler", "-")),
            str(exc),
            "a running scheduler address such as tcp://127.0.0.1:8786",
        ) from None


def _jobs(runs) -> list[Job]:
    """One job per run: (index, run id, overrides) for :func:`~hydrorig.sweep.worker.run_one`."""
    return [Job(run_one, i, rid, ov) for i, rid, ov in runs]


def _n_workers(workers: int | None, scheduler: Any, pool: Any) -> int:
    if pool is not None:
        return pool.n_workers
    if scheduler is not None:
        if hasattr(scheduler, "nthreads"):
            return max(1, sum(scheduler.nthreads().values()))
        return 4
    return max(1, int(default_workers() if workers is None else workers))


def execute_sweep(
    spec_or_path: SweepSpec | str | Path | Mapping[str, Any],
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: Any = None,
    *,
    pool: Any = None,
    batch: int | None = None,
    retry_failed: bool = False,
    keep_series: bool | None = None,
    series_format: str | Sequence[str] | None = None,
    progress: bool | Callable[[int, int, int], None] = False,
    _hooks: Mapping[str, Any] | None = None,
) -> SweepOutcome:
    """Like :func:`run_sweep`, returning the table and the session's :class:`SweepStats`.

    ``spec_or_path``, ``out_dir``, ``workers``, ``scheduler``, ``pool``, ``batch``,
    ``retry_failed``, ``keep_series``, ``series_format`` and ``progress`` as there.
    """
    t_start = time.perf_counter()
    spec = spec_or_path if isinstance(spec_or_path, SweepSpec) else load_sweep(spec_or_path)
    if keep_series is not None and keep_series != spec.keep_series:
        spec = replace(spec, keep_series=bool(keep_series))
    if series_format is not None:
        spec = replace(spec, series_formats=parse_series_formats(spec.source, "--series-format", series_format))
    if workers is not None and (isinstance(workers, bool) or int(workers) < 0):
        raise SweepError(spec.source, "--workers", f"invalid worker count {workers!r}", "0 (this process) or more")
    runs = spec.runs()
    by_id = {r.run_id: r for r in runs}
    if len(by_id) != len(runs):
        raise SweepError(spec.source, "axes", "two runs have the same inputs", "distinct runs")
    stats = SweepStats(name=spec.name, total=len(runs), out_dir=str(out_dir))
    names = [m.name for m in spec.metrics]
    with Store(out_dir) as store:
        if spec.text is not None:
            store.write_text("sweep.toml", spec.text)
        prev, problems = store.finished(names)
        done = {rid: o for rid, o in prev.items() if rid in by_id and (o["status"] == "ok" or not retry_failed)}
        if spec.keep_series:
            done = {
                rid: o
                for rid, o in done.items()
                if o["status"] != "ok" or all(p.exists() for p in store.series_paths(rid, spec.series_formats))
            }
        stats.reused = len(done)
        todo = [r for r in runs if r.run_id not in done]
        n_w = _n_workers(workers, scheduler, pool)
        bsize = batch or spec.batch or auto_batch(spec, len(todo), n_w)
        ctx = spec.context(_hooks)
        jobs = _jobs([(r.index, r.run_id, dict(r.overrides)) for r in todo])
        n_tasks = math.ceil(len(jobs) / bsize)
        stats.batches, stats.batch_size = n_tasks, bsize
        failed0 = sum(1 for o in done.values() if o["status"] != "ok")
        counters = {"new": 0, "failed": failed0, "failed_new": 0}
        bar = None
        if progress is True:
            bar = _Bar(spec.name, len(runs), len(done), failed0)
        cb = progress if callable(progress) else None

        def on_result(res: list[Outcome]) -> None:
            outs = {}
            part_runs = []
            for o in res:
                if o.key is None:  # an outcome made by the runner (WorkerDied)
                    o.key = todo[o.index].run_id
                rid = o.key
                if o.series is not None:
                    run = by_id[rid]
                    assert spec.series_columns is not None  # a worker keeps series only for these columns
                    store.write_series(
                        rid,
                        spec.series_columns,
                        o.series,
                        {
                            "run_id": rid,
                            "run_index": run.index,
                            "sweep": spec.name,
                            "inputs": json.dumps(run.written),
                            "params": spec.base.params.name,
                        },
                        spec.series_formats,
                    )
                    o.series = None  # on disk: not kept in memory
                outs[rid] = outcome_dict(o)
                part_runs.append(by_id[rid])
                stats.run_s += o.wall_s
            store.write_part(spec, part_runs, outs)
            done.update(outs)
            nf = sum(1 for o in res if o.status != "ok")
            counters["new"] += len(res)
            counters["failed"] += nf
            counters["failed_new"] += nf
            if bar is not None:
                bar.update(counters["new"], counters["failed"], len(res))
            if cb is not None:
                cb(len(done), counters["failed"], len(runs))

        try:
            if jobs:
                ex, own, backend = _executor(workers, scheduler, pool, n_tasks, spec.max_attempts)
                t_w = time.perf_counter()
                ok = False
                try:
                    _start(ex)
                    stats.backend, stats.workers = backend, ex.n_workers
                    stats.startup_s = time.perf_counter() - t_w
                    if bar is not None:
                        bar.ready()
                    r0 = ex.restarts
                    try:
                        run_many(
                            jobs,
                            executor=ex,
                            chunk=bsize,
                            shared=ctx,
                            on_done=on_result,
                            max_attempts=spec.max_attempts,
                        )
                    except BatchError as exc:
                        raise SweepError("dask", "-", str(exc), "rerun the same command to resume") from exc
                    stats.worker_restarts = ex.restarts - r0
                    ok = True
                finally:
                    if own:
                        (ex.close if ok else ex.terminate)()
                stats.compute_s = time.perf_counter() - t_w - stats.startup_s
        finally:
            if bar is not None:
                bar.close()
        stats.new = counters["new"]
        stats.failed_new = counters["failed_new"]
        tab = table(spec, runs, done)
        store.write_results(tab)
        stats.ok = sum(1 for o in done.values() if o["status"] == "ok")
        stats.failed = len(runs) - stats.ok
        stats.errors = [
            f"run {by_id[rid].index} ({rid}): {o['error']}"
            for rid, o in sorted(done.items(), key=lambda kv: by_id[kv[0]].index)
            if o["status"] != "ok"
        ][:20]
        stats.errors += [f"unreadable part file skipped: {p}" for p in problems]
        stats.wall_s = time.perf_counter() - t_start
        store.write_text("summary.json", json.dumps(asdict(stats), indent=2) + "\n")
    return SweepOutcome(tab, stats)


def run_sweep(
    spec_or_path: SweepSpec | str | Path | Mapping[str, Any],
    out_dir: str | Path,
    workers: int | None = None,
    scheduler: Any = None,
    *,
    pool: Any = None,
    batch: int | None = None,
    retry_failed: bool = False,
    keep_series: bool | None = None,
    series_format: str | Sequence[str] | None = None,
    progress: bool | Callable[[int, int, int], None] = False,
) -> pa.Table:
    """Run a sweep into ``out_dir`` and return its table (one row per run, sorted by run index).

    Parameters
    ----------
    spec_or_path : SweepSpec, str, Path or dict
        A loaded sweep, a sweep TOML file, a shipped sweep name (``"constant-load-campaign"``),
        or the TOML content as a dict.
    out_dir : path
        The result folder. Rerunning into the same folder skips the finished runs (resume).
    workers : int, optional
        Local worker processes (default: all cores); 0 or 1 runs everything in this process.
    scheduler : str or distributed.Client, optional
        A Dask scheduler address (``"tcp://host:port"``) or client: run on that cluster.
    pool : LocalPool, optional
        A started pool to reuse (its workers stay warm across sweeps).
    batch : int, optional
        Runs per task (default: automatic, about 0.25 s of work per task).
    retry_failed : bool
        Redo runs recorded as failed in ``out_dir`` (default: keep them).
    keep_series : bool, optional
        Keep each run's time series in ``out_dir/series/<run_id>.parquet`` (default: the file's).
    series_format : str or list of str, optional
        Files of the kept series: ``"parquet"``, ``"csv"``, ``"mat"`` (MATLAB, one variable per
        column with a ``units`` struct) or several (``"parquet,mat"``); default: the file's
        ``series_format``, else Parquet.
    progress : bool or callable
        True: a progress bar on stderr; a callable gets ``(done, failed, total)`` after each batch.

    Returns
    -------
    pyarrow.Table
        Also written to ``out_dir/results.parquet``.
    """
    return execute_sweep(
        spec_or_path,
        out_dir,
        workers,
        scheduler,
        pool=pool,
        batch=batch,
        retry_failed=retry_failed,
        keep_series=keep_series,
        series_format=series_format,
        progress=progress,
    ).table


# ---------------------------------------------------------------------------- in memory
def evaluate(
    scenario: Scenario | str | Path,
    overrides: Sequence[Mapping[str, Any]],
    metrics: Mapping[str, Any] | Iterable[str],
    *,
    params: Any = None,
    workers: int | None = 0,
    scheduler: Any = None,
    pool: Any = None,
    batch: int | None = None,
) -> list[dict[str, Any]]:
    """Run many variants of one scenario and return their metrics, in order (no files).

    For tools that need many evaluations (calibration, tuning). Each element of
    ``overrides`` is a dict of dotted keys (units allowed); ``metrics`` as in a sweep file's
    ``[metrics]`` (a dict of name -> recipe or table, or a list of recipe names). Returns one
    dict per variant: ``status``, ``error``, ``warning`` and the metrics. ``workers=0``
    (default) runs in this process; pass a :class:`LocalPool` as ``pool`` or a ``scheduler``
    for parallel runs; ``batch``: runs per task (default automatic).  ``params`` replaces the
    scenario's parameter set (a set, a name or a path).
    """
    where = "evaluate()"
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, params=params)
    if params is not None and isinstance(scenario, Scenario):
        base = base.with_(params=load_params(params) if isinstance(params, (str, Path)) else params)
    m_raw = {m: m for m in metrics} if not isinstance(metrics, Mapping) else metrics

    def ref_parser(label: str, raw: Any):
        items = []
        for k, v in dict(raw).items():
            info = K.key_info(where, k, base, f"{label}.{k}")
            items.append((k, K.for_worker(info, K.convert(where, f"{label}.{k}", info, v))))
        return tuple(sorted(items)), tuple(sorted((k, K.written(v)) for k, v in dict(raw).items()))

    specs = tuple(parse_metric(where, n, v, ref_parser) for n, v in m_raw.items())
    dummy = SweepSpec(name="evaluate", source=where, base=base, metrics=specs)
    ctx = RunContext(dummy.fingerprint, dict(base.raw), base.params, specs)
    runs = []
    for i, ov in enumerate(overrides):
        conv = {}
        for k, v in ov.items():
            info = K.key_info(where, k, base, f"overrides[{i}].{k}")
            conv[k] = K.for_worker(info, K.convert(where, f"overrides[{i}].{k}", info, v))
        runs.append((i, f"eval-{i}", conv))
    n_w = _n_workers(workers, scheduler, pool)
    bsize = batch or auto_batch(base.duration, len(runs), n_w)
    ex, own, _ = _executor(workers, scheduler, pool, math.ceil(len(runs) / bsize) if runs else 1)
    ok = False
    try:
        _start(ex)
        outs = run_many(_jobs(runs), executor=ex, chunk=bsize, shared=ctx)
        ok = True
    finally:
        if own:
            (ex.close if ok else ex.terminate)()
    return [{"status": o.status, "error": o.error, "warning": o.warning, **o.metrics} for o in outs]
