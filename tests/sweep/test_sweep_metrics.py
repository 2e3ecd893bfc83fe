"""Metric recipes: windows, step levels, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from sweep_helpers import SHORT_BASE

import hydrorig as hr
from hydrorig.analysis import rms_ripple, step_metrics
from hydrorig.sweep import SweepError, evaluate
from hydrorig.sweep.metrics import RECIPES, _resolve, _time, _window


def test_time_and_window_parsing():
    assert _time("f", "k", "2.2 s") == ("abs", pytest.approx(2.2))
    assert _time("f", "k", "step+200 ms") == ("step", pytest.approx(0.2))
    assert _time("f", "k", "end-1 s") == ("end", -1.0)
    assert _time("f", "k", 3) == ("abs", 3.0)
    assert _window("f", "k", "transient") == (("step", 0.0), ("step", 0.2))
    t = np.arange(0, 4.0005, 1e-3)
    assert _resolve(("end", 0.0), t, 2.0) == pytest.approx(4.001)
    assert _resolve(("step", 0.2), t, 2.0) == pytest.approx(2.2)
    with pytest.raises(SweepError, match="unknown window"):
        _window("f", "k", "steadyish")


def test_recipes_match_the_toolkit():
    ov = {**SHORT_BASE, "load.backpressure": "4 MPa"}
    sc = hr.load_scenario("standard-step", ov)
    r = hr.simulate(sc)
    w = r["motor_speed_rad_s"]
    res = evaluate(
        "standard-step",
        [ov],
        {
            "rt": "rise_time",
            "po": "percent_overshoot",
            "st": {"recipe": "settling_time", "band": 0.05},
            "po_cmd": {"recipe": "percent_overshoot", "final": "command", "initial": "command"},
            "rip": {"recipe": "ripple_rms", "window": ["0.4 s", "end"]},
            "pmax": {"recipe": "max", "column": "pump_pressure_Pa"},
            "last": {"recipe": "last", "column": "swash_deg"},
            "qb": {"recipe": "volume", "which": "bypass"},
            "eta_self": {
                "recipe": "relative_efficiency",
                "method": "ratio_of_means",
                "reference": {"load.backpressure": "4 MPa"},
            },
            "bad": {"recipe": "mean", "window": ["5 s", "6 s"]},
        },
    )[0]
    m = step_metrics(r.t, w, 0.2)
    assert res["status"] == "ok"
    assert res["rt"] == pytest.approx(m.rise_time, nan_ok=True)
    assert res["po"] == pytest.approx(m.percent_overshoot)
    assert res["st"] == pytest.approx(step_metrics(r.t, w, 0.2, band=0.05).settling_time, nan_ok=True)
    assert res["po_cmd"] == pytest.approx(step_metrics(r.t, w, 0.2, final=100.0, initial=40.0).percent_overshoot)
    assert res["rip"] == pytest.approx(rms_ripple(w[r.t >= 0.4 - 1e-9]))
    assert res["pmax"] == pytest.approx(r["pump_pressure_Pa"].max())
    assert res["last"] == pytest.approx(r["swash_deg"][-1])
    assert res["qb"] == pytest.approx(r.volumes["bypass"])
    assert res["eta_self"] == pytest.approx(1.0)
    # a metric that cannot be computed is NaN with a note; the run stays ok
    assert math.isnan(res["bad"]) and "bad:" in res["warning"] and "outside the data" in res["warning"]


def _zero_crossing_hz(t, x):
    """Upward zero crossings of x minus its mean, per second (computed here, not by hydrorig)."""
    x = x - x.mean()
    up = np.nonzero((x[:-1] < 0) & (x[1:] >= 0))[0]
    return (up.size - 1) / (t[up[-1]] - t[up[0]])


def test_limit_cycle_recipe_on_a_run_with_and_one_without():
    """The literal set limit-cycles after the Chapter 5 step, the calibrated set settles: the
    recipe says 1 and 0, and its frequency is the one counted here from the zero crossings."""
    metrics = {"lc": "limit_cycle", "lcf": "limit_cycle_frequency", "lca": "limit_cycle_amplitude"}
    lit = evaluate("standard-step", [{}], metrics, params="thesis")[0]
    cal = evaluate("standard-step", [{}], metrics, params="thesis-calibrated")[0]
    assert lit["status"] == cal["status"] == "ok"
    assert lit["lc"] == 1.0 and cal["lc"] == 0.0
    r_lit = hr.simulate("standard-step", params="thesis")
    r_cal = hr.simulate("standard-step", params="thesis-calibrated")
    late = r_lit.t >= 3.0  # the last second, 1 s after the step
    ptp_lit = np.ptp(r_lit["motor_speed_rad_s"][late])
    ptp_cal = np.ptp(r_cal["motor_speed_rad_s"][late])
    assert ptp_lit > 10.0 and ptp_cal < 0.1  # rad/s: a cycle, and a settled speed
    assert lit["lcf"] == pytest.approx(_zero_crossing_hz(r_lit.t[late], r_lit["motor_speed_rad_s"][late]), rel=0.03)
    assert math.isnan(cal["lcf"])
    assert 0.25 * ptp_lit < lit["lca"] <= 0.5 * ptp_lit and cal["lca"] < 1e-3 * lit["lca"]


def test_every_recipe_is_documented():
    for rc in RECIPES.values():
        assert rc.doc and rc.family
