"""The one metric vocabulary: sweeps, calibration, the experiments and the batch runner name the
registry's metrics, and get the toolkit's Section 2.5 values."""

from __future__ import annotations

import math

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.analysis import has_limit_cycle, step_metrics
from hydrorig.analysis.registry import ALIASES, METRICS, MetricSpec, measure, metric, step_values, value_as

SHORT = {"scenario.duration": "0.6 s", "command.times": ["0 s", "0.2 s"]}


@pytest.fixture(scope="module")
def run():
    return hr.simulate(hr.load_scenario("standard-step", {**SHORT, "load.backpressure": "5.18 MPa"}))


def test_every_metric_has_a_unit_a_definition_and_options():
    for name, m in METRICS.items():
        assert m.name == name and m.doc and m.family and isinstance(m.unit, str)
        assert "column" in m.options or m.family in ("volume", "flow_efficiency")
    assert metric("rise_time_ms") is METRICS["rise_time"]
    with pytest.raises(KeyError, match="did you mean 'rise_time'"):
        metric("rise_tme")


def test_the_tools_name_the_registry():
    from hydrorig.calibration import METRICS as CAL
    from hydrorig.sweep.metrics import RECIPES

    assert RECIPES is METRICS
    assert set(CAL) <= set(METRICS)
    for base, scale, unit in ALIASES.values():
        assert base in METRICS and scale > 0 and unit


def test_measure_gives_the_toolkit_values(run):
    vals, notes = measure(
        run, ["rise_time", "percent_overshoot", "settling_time", "final", "peak_time", "limit_cycle", "steady_speed"]
    )
    m = step_metrics(run.t, run["motor_speed_rad_s"], 0.2)
    assert not notes
    assert vals["rise_time"] == m.rise_time and vals["percent_overshoot"] == m.percent_overshoot
    assert vals["settling_time"] == m.settling_time and vals["final"] == m.final and vals["peak_time"] == m.peak_time
    lc = has_limit_cycle(run.t, run["motor_speed_rad_s"], 0.4, run.t[-1] + (run.t[-1] - run.t[-2]))
    assert vals["limit_cycle"] == float(lc.flag)
    # a metric that cannot be computed is NaN with a note
    vals, notes = measure(run, {"bad": {"recipe": "mean", "window": (("abs", 5.0), ("abs", 6.0))}})
    assert math.isnan(vals["bad"]) and "outside the data" in notes[0]


def test_experiment_names_are_registry_aliases(run):
    x = run["motor_speed_rad_s"]
    m = step_values(run.t, x, 0.2, band=0.05)
    assert value_as("rise_time_ms", m) == m.rise_time * 1e3
    assert value_as("percent_overshoot", m) == m.percent_overshoot
    assert value_as("settling_time_ms", {"settling_time": 0.5}) == 500.0


def test_calibration_metric_targets_keep_their_definitions(run):
    """metric_of through the registry gives what its own formulas gave (windows, final value)."""
    from hydrorig.calibration import MetricTarget, metric_of

    t, y = run.t, run["pump_pressure_Pa"]
    w0 = 0.2 + 0.5 * (t[-1] - 0.2)
    for name in ("mean", "max", "min"):
        mt = MetricTarget(name, "standard-step", {}, name, "pump_pressure_Pa", 1.0, 0.1)
        assert metric_of(run, mt) == float(getattr(np, name)(y[(t >= w0) & (t < t[-1] + 1e-9)]))
    mt = MetricTarget("x", "standard-step", {}, "max", "pump_pressure_Pa", 1.0, 0.1, window=(0.3, 0.5))
    assert metric_of(run, mt) == float(np.max(y[(t >= 0.3) & (t < 0.5 + 1e-9)]))
    for name in ("rise_time", "percent_overshoot", "final", "peak"):
        mt = MetricTarget(name, "standard-step", {}, name, "motor_speed_rad_s", 1.0, 0.1)
        want = getattr(step_metrics(t, run["motor_speed_rad_s"], 0.2, final_window=(w0, t[-1] + 1e-9)), name)
        assert metric_of(run, mt) == want
    mt = MetricTarget("lc", "standard-step", {}, "limit_cycle", "motor_speed_rad_s", 0.0, 0.1)
    assert metric_of(run, mt) == float(has_limit_cycle(t, run["motor_speed_rad_s"], w0, t[-1]).flag)


def test_metric_spec_fingerprint_is_that_of_the_older_definitions():
    # the sweeps' run ids hash the metric definitions: a new option at its default changes none
    assert "final_window" not in MetricSpec("r", "rise_time").fingerprint()
    assert MetricSpec("r", "rise_time", final_window=(1.0, 2.0)).fingerprint()["final_window"] == (1.0, 2.0)
