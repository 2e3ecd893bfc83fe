"""Sweep benchmark: throughput of the standard test on 1 and 2 local workers, one-run
latency, the batch runner's pool against the hand-made pool it replaced, the Chapter 5
campaign's wall time, and the ratio to the plain scipy approach.

Prints, all in one run:
  1. one-run latency: median wall time of one standard test (4 s, 5.18 MPa, bypass on) after
     warm-up, in this process: engine alone, and engine + scenario build + metrics (what a
     worker does per run, without storage);
  2a. the pools compared, in this process, on the same runs in the same batches, alternating,
     medians of --pool-repeats: runs per second of hydrorig.batch's local pool (a Dask
     LocalCluster) against the hand-made pool that sweeps used before it
     (benchmarks/_old_pool.py), and loky's reusable executor when loky is installed; start-up
     time of each;
  2. runs per second of a sweep of the standard test (backpressure x bypass x seeds) on a warm
     local pool of 1 and of 2 workers, results streamed to disk included; the scaling ratio and
     the efficiency against cores x single-run rate (target: >= 80 %);
  3. the full Chapter 5 campaign (48 runs, `hydrorig sweep constant-load-campaign`) from a cold
     start in a fresh process (interpreter, imports, workers, all of it) and on a warm pool
     (target: < 60 s on 2 cores);
  4. the plain approach, scipy solve_ivp RK45 restarted at every 1 ms sample
     (benchmarks/bench_engine.py: scipy_baseline_run), and its ratio to one engine run.

Run:  python benchmarks/bench_sweep.py [--runs N] [--repeats M]
"""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import hydrorig as hr
from hydrorig.batch import Job, LocalPool, default_workers, run_many
from hydrorig.batch.jobs import Chunk, run_chunk
from hydrorig.sweep import auto_batch, execute_sweep, load_sweep
from hydrorig.sweep.worker import run_one

HERE = Path(__file__).resolve().parent

METRICS = {
    "rise_time": "rise_time",
    "percent_overshoot": "percent_overshoot",
    "steady_speed": "steady_speed",
    "ripple_rms": {"recipe": "ripple_rms", "column": "motor_speed_rad_s"},
    "limit_cycle": "limit_cycle",
    "peak_pressure": {"recipe": "max", "column": "pump_pressure_Pa", "window": "whole"},
}


def throughput_spec(n_runs: int) -> dict:
    """The standard test over backpressure x bypass x seeds: about n_runs runs, single-run metrics."""
    seeds = max(1, n_runs // 50)
    return {
        "sweep": {"name": "bench-standard", "scenario": "standard-step"},
        "axes": {
            "load.backpressure": {"start": "0 MPa", "stop": "12.11 MPa", "num": 25},
            "scenario.seed": list(range(seeds)),
            "bypass.enabled": [True, False],
        },
        "metrics": METRICS,
    }


def median_time(fn, repeats: int) -> float:
    """The engine benchmark's median timer (benchmarks/bench_engine.py)."""
    from bench_engine import median_time as _mt

    return _mt(fn, repeats)


def sweep_rate(spec, pool: LocalPool, tmp: Path, tag: str) -> tuple[float, object]:
    out = tmp / tag
    t0 = time.perf_counter()
    res = execute_sweep(spec, out, pool=pool)
    wall = time.perf_counter() - t0
    assert res.stats.failed == 0, res.stats.errors[:3]
    return res.stats.new / wall, res


def compare_pools(spec, ctx, runs, n: int, repeats: int) -> None:
    """Section 2a: the same runs, in the same batches, on each pool in turn (results in memory)."""
    from _old_pool import LocalPool as OldPool
    from _old_pool import Task

    items = [(r.index, r.run_id, dict(r.overrides)) for r in runs]
    bsize = auto_batch(spec, len(items), n)
    jobs = [Job(run_one, *it) for it in items]
    tasks = [Task(i, ctx, items[j : j + bsize]) for i, j in enumerate(range(0, len(items), bsize))]
    chunks = [Chunk([(k, jobs[k]) for k in range(j, min(j + bsize, len(jobs)))]) for j in range(0, len(jobs), bsize)]
    pools, starts, closers = {}, {}, []

    t0 = time.perf_counter()
    new = LocalPool(n).start()
    starts["batch (Dask LocalCluster)"] = time.perf_counter() - t0
    closers.append(new.close)
    pools["batch (Dask LocalCluster)"] = lambda: run_many(jobs, executor=new, chunk=bsize, shared=ctx)

    t0 = time.perf_counter()
    old = OldPool(n).start()
    old.wait_ready()
    starts["old hand-made pool"] = time.perf_counter() - t0
    closers.append(old.close)

    def run_old():
        got = []
        old.run(tasks, got.append)
        return got

    pools["old hand-made pool"] = run_old

    try:
        import loky

        t0 = time.perf_counter()
        lk = loky.get_reusable_executor(max_workers=n, timeout=600, initializer=_loky_warm)
        list(lk.map(_loky_ready, range(n)))
        starts["loky reusable executor"] = time.perf_counter() - t0
        closers.append(lambda: lk.shutdown(wait=True))
        pools["loky reusable executor"] = lambda: list(
            lk.map(run_chunk, chunks, [ctx] * len(chunks), [True] * len(chunks))
        )
    except ImportError:
        pass
    try:
        for fn in pools.values():  # warm every worker of every pool
            fn()
        rates: dict[str, list[float]] = {k: [] for k in pools}
        for _ in range(max(1, repeats)):
            for name, fn in pools.items():  # alternating: the same load for each
                t0 = time.perf_counter()
                fn()
                rates[name].append(len(jobs) / (time.perf_counter() - t0))
    finally:
        for c in closers:
            c()
    print(
        f"\n2a. pools compared: {len(jobs)} runs of the standard test in batches of {bsize}, {n} workers, "
        f"results in memory; median of {max(1, repeats)} alternating repeats (min-max)"
    )
    base = statistics.median(rates["old hand-made pool"])
    for name, r in rates.items():
        med = statistics.median(r)
        print(
            f"   {name:28s} {med:7.1f} runs/s ({min(r):.1f}-{max(r):.1f}); {med / base:5.2f}x the old pool; "
            f"start-up {starts[name]:.2f} s"
        )
    if "loky reusable executor" not in rates:
        print("   (loky is not installed: pip install loky to compare it too)")


def _loky_warm() -> None:
    from hydrorig.batch import warm_up

    warm_up()


def _loky_ready(i: int) -> int:
    time.sleep(0.2)
    return i


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=400, help="runs in the throughput sweep (default 400)")
    ap.add_argument("--repeats", type=int, default=50, help="repeats for the one-run latency (default 50)")
    ap.add_argument(
        "--sweep-repeats", type=int, default=3, help="repeats of each throughput sweep (default 3, best kept)"
    )
    ap.add_argument(
        "--plain-repeats", type=int, default=1, help="repeats of the scipy baseline (default 1; 0 skips it)"
    )
    ap.add_argument(
        "--pool-repeats", type=int, default=5, help="repeats of each pool in the comparison (default 5, medians)"
    )
    ap.add_argument("--only-pools", action="store_true", help="print sections 1 and 2a only")
    args = ap.parse_args()
    cores = default_workers()
    print(f"hydrorig {hr.__version__} sweep benchmark; {cores} cores usable; python {sys.version.split()[0]}")

    # ------------------------------------------------------------------ 1. latency
    sc = hr.load_scenario("standard-step")
    hr.simulate(sc)  # warm-up (numba cache)
    t_engine = median_time(lambda: hr.simulate(sc), args.repeats)
    spec = load_sweep(throughput_spec(args.runs))
    ctx = spec.context()
    runs = spec.runs()
    probe = runs[len(runs) // 2]
    run_one(ctx, probe.index, probe.run_id, dict(probe.overrides))
    t_run = median_time(lambda: run_one(ctx, probe.index, probe.run_id, dict(probe.overrides)), args.repeats)
    single_rate = 1.0 / t_run
    print("\n1. one-run latency (standard test, 4 s at 1 kHz, median after warm-up)")
    print(f"   engine alone (hr.simulate):                 {t_engine * 1e3:7.2f} ms")
    print(
        f"   run as a worker does it (build + metrics):  {t_run * 1e3:7.2f} ms  -> {single_rate:.1f} runs/s on one core"
    )

    # ------------------------------------------------------------------ 2a. pools compared
    compare_pools(spec, ctx, runs, min(2, cores), args.pool_repeats)
    if args.only_pools:
        return

    # ------------------------------------------------------------------ 2. throughput
    with tempfile.TemporaryDirectory(prefix="hydrorig-bench-") as td:
        tmp = Path(td)
        rates, info = {}, {}
        for n in (1, 2):
            with LocalPool(n) as pool:
                execute_sweep(throughput_spec(8 * n * 2), tmp / f"warm{n}", pool=pool)  # warm the pool
                got = [sweep_rate(spec, pool, tmp, f"w{n}-{k}") for k in range(args.sweep_repeats)]
            rates[n] = max(g[0] for g in got)
            res = max(got, key=lambda g: g[0])[1]
            info[n] = (
                statistics.median(g[0] for g in got),
                res.stats.batch_size,
                1.0 - res.stats.run_s / (n * res.stats.wall_s),
            )
        print(
            f"\n2. sweep throughput: standard test, {len(runs)} runs, warm local pool, results written to disk "
            f"(best of {args.sweep_repeats})"
        )
        for n in (1, 2):
            eff = rates[n] / (n * single_rate)
            med, bsz, over = info[n]
            print(
                f"   {n} worker{'s' if n > 1 else ' '}: {rates[n]:7.1f} runs/s  (median {med:.1f}; batches of {bsz}; "
                f"{eff * 100:5.1f} % of {n} x single-run rate; orchestration + storage {over * 100:.1f} % of the wall)"
            )
        print(
            f"   scaling 2 workers / 1 worker: {rates[2] / rates[1]:.2f}x"
            + ("" if cores >= 2 else f"   (only {cores} core usable here)")
        )

        # -------------------------------------------------------------- 3. campaign
        out_cold = tmp / "campaign-cold"
        t0 = time.perf_counter()
        cp = subprocess.run(
            [
                sys.executable,
                "-m",
                "hydrorig.cli.main",
                "sweep",
                "constant-load-campaign",
                "--out",
                str(out_cold),
                "--quiet",
            ],
            capture_output=True,
            text=True,
        )
        t_cold = time.perf_counter() - t0
        if cp.returncode != 0:
            print(cp.stdout, cp.stderr)
        with LocalPool() as pool:
            execute_sweep(throughput_spec(8), tmp / "warm-c", pool=pool)
            t0 = time.perf_counter()
            res = execute_sweep("constant-load-campaign", tmp / "campaign-warm", pool=pool)
            t_warm = time.perf_counter() - t0
        print(
            f"\n3. Chapter 5 constant-load campaign ({res.stats.total} runs, 12 metrics incl. paired efficiency, "
            f"{pool.n_workers} workers)"
        )
        print(f"   cold, fresh process (`hydrorig sweep constant-load-campaign`): {t_cold:6.2f} s wall")
        print(f"   warm pool (in-process API):                                   {t_warm:6.2f} s wall")

    # ------------------------------------------------------------------ 4. scipy baseline
    print("\n4. plain scipy approach (solve_ivp RK45 restarted at every 1 ms sample)")
    path = HERE / "bench_engine.py"
    fn = None
    if args.plain_repeats <= 0:
        print("   skipped (--plain-repeats 0)")
        return
    if path.exists():
        spec_m = importlib.util.spec_from_file_location("bench_engine", path)
        mod = importlib.util.module_from_spec(spec_m)
        try:
            spec_m.loader.exec_module(mod)
            fn = getattr(mod, "scipy_baseline_run", None)
        except Exception as exc:  # noqa: BLE001 - the other benchmark may be work in progress
            print(f"   skipped: benchmarks/bench_engine.py did not load ({type(exc).__name__}: {exc})")
    if fn is None:
        if not path.exists():
            print("   skipped: benchmarks/bench_engine.py (scipy_baseline_run) not found")
    else:
        try:
            t_plain = median_time(fn, args.plain_repeats)
            print(
                f"   one run: {t_plain:.3f} s; engine run {t_engine * 1e3:.2f} ms -> ratio {t_plain / t_engine:.0f}x "
                f"(target >= 200x); per sweep run {t_run * 1e3:.2f} ms -> {t_plain / t_run:.0f}x"
            )
        except Exception as exc:  # noqa: BLE001
            print(f"   skipped: scipy_baseline_run failed ({type(exc).__name__}: {exc})")


if __name__ == "__main__":
    main()
