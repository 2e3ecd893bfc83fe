"""The batch runner: same outcomes in this process, on the local pool and on Dask; a killed
worker's items are retried; Ctrl-C and cancel stop the queued work."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from batch_jobs import die_once, slow_mark, square_plus

import hydrorig as hr
from hydrorig.batch import Cancelled, Job, LocalPool, Outcome, run_many

SHORT = {"scenario.duration": "0.6 s", "command.times": ["0 s", "0.2 s"]}
METRICS = {
    "rise": "rise_time",
    "po": "percent_overshoot",
    "settle": "settling_time",
    "steady": "steady_speed",
    "ripple": {"recipe": "ripple_rms", "column": "motor_speed_rad_s"},
    "lc": "limit_cycle",
    "p_max": {"recipe": "max", "column": "pump_pressure_Pa", "window": "whole"},
    "q_bypass": "volume",
}


def _scenarios():
    scs = [
        hr.load_scenario("standard-step", {**SHORT, "load.backpressure": f"{p} MPa", "bypass.enabled": by})
        for p in (2, 5.18, 8)
        for by in (True, False)
    ]
    # a run that blows up: a failed outcome, the batch goes on
    scs.insert(3, hr.load_scenario("standard-step", {**SHORT, "hydraulic_motor.inertia": "1e-9 kg*m^2"}))
    return scs


def _key(o: Outcome):
    return (
        o.index,
        o.status,
        (o.error or "").split(":")[0],
        o.warning,
        {k: ("NaN" if math.isnan(v) else v) for k, v in o.metrics.items()},
    )


@pytest.fixture(scope="module")
def pool():
    with LocalPool(2) as p:
        yield p


@pytest.fixture(scope="module")
def serial():
    return run_many(_scenarios(), METRICS, keep=True)


def test_serial_outcomes_in_order_with_failures(serial):
    assert [o.index for o in serial] == list(range(7))
    assert [o.status for o in serial] == ["ok"] * 3 + ["failed"] + ["ok"] * 3
    assert serial[3].error.startswith("SimulationError") and math.isnan(serial[3].metrics["rise"])
    r = hr.simulate(_scenarios()[0])
    m = hr.analysis.step_metrics(r.t, r["motor_speed_rad_s"], 0.2)
    assert serial[0].metrics["rise"] == m.rise_time and serial[0].metrics["po"] == m.percent_overshoot
    assert serial[0].metrics["q_bypass"] == r.volumes["bypass"]
    assert np.array_equal(serial[0].value["motor_speed_rad_s"], r["motor_speed_rad_s"])


def test_local_pool_is_bitwise_the_serial_run(pool, serial):
    for chunk in (1, 3):
        got = run_many(_scenarios(), METRICS, pool, chunk=chunk, keep=True)
        assert [_key(o) for o in got] == [_key(o) for o in serial]
        for a, b in zip(got, serial):
            if a.ok:
                for c in ("motor_speed_rad_s", "pump_pressure_Pa", "swash_deg", "bypass_flow_m3_s"):
                    assert np.array_equal(a.value[c], b.value[c])
    assert len({o.pid for o in got}) == 2


def test_dask_cluster_is_bitwise_the_serial_run(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as cluster:
        got = run_many(_scenarios(), METRICS, cluster.scheduler_address, chunk=2, keep=True)
    assert [_key(o) for o in got] == [_key(o) for o in serial]
    for a, b in zip(got, serial):
        if a.ok:
            assert np.array_equal(a.value["motor_speed_rad_s"], b.value["motor_speed_rad_s"])


def test_jobs_with_a_shared_object_come_back_in_order(pool):
    jobs = [Job(square_plus, x) for x in range(20)]
    here = run_many(jobs, shared=100)
    there = run_many(jobs, executor=pool, shared=100, chunk=3)
    assert [o.value[0] for o in here] == [o.value[0] for o in there] == [x * x + 100 for x in range(20)]
    assert {o.value[1] for o in there} == {o.pid for o in there} and len({o.pid for o in there}) == 2


def test_a_killed_worker_is_replaced_and_its_items_retried(pool, tmp_path):
    r0 = pool.restarts
    jobs = [Job(die_once, str(tmp_path), x, 5) for x in range(12)]
    outs = run_many(jobs, executor=pool, chunk=4)
    assert [o.status for o in outs] == ["ok"] * 12
    assert [o.value for o in outs] == [x * x for x in range(12)]
    assert len(list(tmp_path.glob("died-5-*"))) == 1
    assert pool.restarts - r0 >= 1
    # the pool goes on with its replacement worker
    assert [o.value for o in run_many([Job(die_once, str(tmp_path), 3, -1)], executor=pool)] == [9]


def test_an_item_that_always_kills_its_worker_fails_alone(pool, tmp_path):
    jobs = [Job(die_once, str(tmp_path), x, 2, 99) for x in range(6)]
    outs = run_many(jobs, executor=pool, chunk=3, max_attempts=2)
    assert [o.status for o in outs] == ["ok", "ok", "failed", "ok", "ok", "ok"]
    assert outs[2].error.startswith("WorkerDied")
    assert [o.value for o in outs if o.ok] == [0, 1, 9, 16, 25]
    # chunk [0, 1, 2] lost twice, then item 2 alone twice
    assert len(list(tmp_path.glob("died-2-*"))) == 4


@pytest.mark.parametrize("where", ["serial", "pool"])
def test_cancel_stops_the_queued_work(pool, tmp_path, where):
    ev = threading.Event()
    jobs = [Job(slow_mark, str(tmp_path), x, 0.1) for x in range(40)]
    t0 = time.monotonic()
    with pytest.raises(Cancelled):
        run_many(jobs, executor=pool if where == "pool" else None, chunk=1, cancel=ev, on_done=lambda outs: ev.set())
    assert time.monotonic() - t0 < 5
    time.sleep(0.5)
    started = len(list(tmp_path.glob("started-*")))
    assert started <= 10, started  # of 40: the queued ones never ran
    if where == "pool":  # the pool is still usable
        assert [o.value for o in run_many([Job(slow_mark, str(tmp_path), 99, 0)], executor=pool)] == [99]


@pytest.mark.parametrize("where", ["serial", "pool"])
def test_ctrl_c_stops_the_queued_work(pool, tmp_path, where):
    def interrupt(outs):
        raise KeyboardInterrupt

    jobs = [Job(slow_mark, str(tmp_path), x, 0.1) for x in range(40)]
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_many(jobs, executor=pool if where == "pool" else None, chunk=1, on_done=interrupt)
    assert time.monotonic() - t0 < 5
    time.sleep(0.5)
    assert len(list(tmp_path.glob("started-*"))) <= 10


def test_ctrl_c_shuts_down_a_pool_the_call_started(tmp_path):
    def interrupt(outs):
        raise KeyboardInterrupt

    jobs = [Job(slow_mark, str(tmp_path), x, 0.5) for x in range(40)]
    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        run_many(jobs, executor=2, chunk=1, on_done=interrupt)
    assert time.monotonic() - t0 < 15
    n = len(list(tmp_path.glob("started-*")))
    time.sleep(1.0)
    assert len(list(tmp_path.glob("started-*"))) == n <= 10
