"""Running sweeps: same table on 1 worker, 2 workers and Dask; failures recorded; retries."""

from __future__ import annotations

import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from sweep_helpers import SHORT_BASE, rows, small_grid

import hydrorig as hr
from hydrorig.analysis import relative_efficiency_ratio_of_means, step_metrics
from hydrorig.sweep import LocalPool, evaluate, execute_sweep, load_sweep, read_results, run_sweep


@pytest.fixture(scope="module")
def reference_table(tmp_path_factory):
    """The small grid on one local worker process."""
    out = tmp_path_factory.mktemp("ref")
    return run_sweep(small_grid(), out, workers=1)


def test_one_worker_table_is_complete_and_right(reference_table, tmp_path):
    tab = reference_table
    assert tab.num_rows == 6
    assert tab.column("run_index").to_pylist() == list(range(6))
    assert set(tab.column("status").to_pylist()) == {"ok"}
    for c in ("load.backpressure", "load.backpressure.written", "bypass.enabled", "rise_time", "eta", "error"):
        assert c in tab.column_names
    assert tab.schema.field("load.backpressure").metadata[b"unit"] == b"Pa"
    r0 = tab.to_pylist()[0]
    assert (
        r0["load.backpressure"] == 2e6 and r0["load.backpressure.written"] == "2 MPa" and r0["bypass.enabled"] is True
    )
    # the metrics are the toolkit's, applied to the same run done by hand
    sc = hr.load_scenario("standard-step", {**SHORT_BASE, "load.backpressure": "2 MPa"})
    r = hr.simulate(sc)
    m = step_metrics(r.t, r["motor_speed_rad_s"], 0.2)
    assert r0["rise_time"] == pytest.approx(m.rise_time, nan_ok=True, rel=1e-12)
    assert r0["percent_overshoot"] == pytest.approx(m.percent_overshoot, rel=1e-12)
    assert r0["peak_pressure"] == pytest.approx(r["pump_pressure_Pa"].max(), rel=1e-12)
    rn = hr.simulate(
        hr.load_scenario("standard-step", {**SHORT_BASE, "load.backpressure": "2 MPa", "bypass.enabled": False})
    )
    eta = relative_efficiency_ratio_of_means(r.t, r["motor_speed_rad_s"], rn["motor_speed_rad_s"], 0.2, 0.601)
    assert r0["eta"] == pytest.approx(eta, rel=1e-12)
    # a run without the bypass is its own reference
    assert tab.to_pylist()[1]["eta"] == pytest.approx(1.0)


def test_two_workers_same_table(reference_table, tmp_path):
    tab = run_sweep(small_grid(), tmp_path / "w2", workers=2, batch=1)
    assert rows(tab) == rows(reference_table)
    assert rows(read_results(tmp_path / "w2")) == rows(reference_table)
    assert len(list((tmp_path / "w2" / "runs").glob("part-*.parquet"))) == 6


def test_in_process_same_table(reference_table, tmp_path):
    assert rows(run_sweep(small_grid(), tmp_path / "w0", workers=0)) == rows(reference_table)


def test_dask_local_cluster_same_table(reference_table, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        out = execute_sweep(small_grid(), tmp_path / "dask", scheduler=cluster.scheduler_address, batch=2)
    assert out.stats.backend == "dask" and out.stats.workers == 2
    assert rows(out.table) == rows(reference_table)


def test_failing_runs_are_recorded_and_the_sweep_goes_on(tmp_path):
    d = small_grid()
    # 30 MPa is beyond the key's range (a bad combination for the scenario builder);
    # a motor inertia of 1e-9 kg m^2 makes the run blow up (SimulationError)
    d["axes"] = {"load.backpressure": ["2 MPa", "30 MPa"], "hydraulic_motor.inertia": ["1e-9 kg*m^2", "0.0113 kg*m^2"]}
    out = execute_sweep(d, tmp_path / "f", workers=1)
    by = {(r["load.backpressure.written"], r["hydraulic_motor.inertia.written"]): r for r in out.table.to_pylist()}
    assert out.table.num_rows == 4
    bad_range = by[("30 MPa", "0.0113 kg*m^2")]
    assert bad_range["status"] == "failed"
    assert "load.backpressure" in bad_range["error"] and "out of range" in bad_range["error"]
    assert "ScenarioError" in bad_range["error"]
    assert math.isnan(bad_range["rise_time"])
    blowup = by[("2 MPa", "1e-9 kg*m^2")]
    assert blowup["status"] == "failed" and blowup["error"].startswith("SimulationError")
    good = by[("2 MPa", "0.0113 kg*m^2")]
    assert good["status"] == "ok" and good["error"] is None and math.isfinite(good["peak_pressure"])
    assert out.stats.failed == 3 and out.stats.ok == 1
    # failed runs count as finished: a rerun redoes nothing, --retry-failed redoes them
    again = execute_sweep(d, tmp_path / "f", workers=0)
    assert again.stats.new == 0 and rows(again.table) == rows(out.table)
    retry = execute_sweep(d, tmp_path / "f", workers=0, retry_failed=True)
    assert retry.stats.new == 3 and rows(retry.table) == rows(out.table)


def test_worker_death_is_retried_elsewhere(reference_table, tmp_path):
    # run 3 kills its worker process (SIGKILL) on its first attempt: the worker is replaced, the
    # batch retried, and the table is the one of an undisturbed sweep
    out = execute_sweep(
        small_grid(),
        tmp_path / "die",
        workers=2,
        batch=3,
        _hooks={"die_on": [3], "die_dir": str(tmp_path), "die_times": 1},
    )
    assert len(list(tmp_path.glob("died-3-*"))) == 1
    assert out.stats.worker_restarts >= 1
    assert rows(out.table) == rows(reference_table)


def test_worker_death_is_bounded(reference_table, tmp_path):
    d = small_grid()
    out = execute_sweep(
        d, tmp_path / "die2", workers=2, batch=2, _hooks={"die_on": [1], "die_dir": str(tmp_path), "die_times": 99}
    )
    st = out.table.column("status").to_pylist()
    assert st.count("failed") == 1 and st[1] == "failed"
    assert "WorkerDied" in out.table.column("error").to_pylist()[1]
    # the batch [0, 1] is tried max_attempts times, then run 1 alone max_attempts times
    n = load_sweep(d).max_attempts
    assert len(list(tmp_path.glob("died-1-*"))) == 2 * n
    assert out.stats.worker_restarts == 2 * n
    assert rows(out.table)[0] == rows(reference_table)[0] and rows(out.table)[2:] == rows(reference_table)[2:]


def test_keep_series(tmp_path):
    d = small_grid(keep_series=True, series_columns=["motor_speed_rad_s", "pump_pressure_Pa"])
    tab = run_sweep(d, tmp_path / "s", workers=0)
    rid = tab.column("run_id").to_pylist()[2]
    s = pq.read_table(tmp_path / "s" / "series" / f"{rid}.parquet")
    assert s.column_names == ["t_s", "motor_speed_rad_s", "pump_pressure_Pa"]
    assert s.num_rows == 601
    r = hr.simulate(hr.load_scenario("standard-step", {**SHORT_BASE, "load.backpressure": "5.18 MPa"}))
    assert np.array_equal(s.column("motor_speed_rad_s").to_numpy(), r["motor_speed_rad_s"])


def test_pool_reuse_and_evaluate():
    with LocalPool(2) as pool:
        res = evaluate(
            "standard-step",
            [{**SHORT_BASE, "load.backpressure": f"{p} MPa"} for p in (1, 3, 40)],
            ["percent_overshoot", "steady_speed"],
            pool=pool,
            batch=1,
        )
    assert [r["status"] for r in res] == ["ok", "ok", "failed"]
    serial = evaluate("standard-step", [{**SHORT_BASE, "load.backpressure": "3 MPa"}], ["percent_overshoot"])
    assert serial[0]["percent_overshoot"] == res[1]["percent_overshoot"]
