"""Step halving changes metrics of settling runs by < 0.5 %; the fixed-step engine agrees with
scipy's adaptive stiff integrator on the same regularised model (the accuracy target: halving the step changes the metrics by < 0.5 %)."""

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.analysis import step_metrics
from hydrorig.engine.reference import simulate_reference


def _pump_step(thesis):
    return hr.load_scenario("pump-step", {"bench.relief_setting": "6.9 MPa"}, params=thesis)


def _small_speed_step(thesis, friction="exact"):
    return hr.make_scenario(
        **{
            "scenario.name": "small-step",
            "scenario.duration": "0.8 s",
            "command.times": ["0 s", "0.1 s"],
            "command.values": ["95 rad/s", "100 rad/s"],
            "load.backpressure": "5.18 MPa",
            "solver.friction": friction,
        },
        params=thesis,
    )


def _metrics(r, col, t_step, w0):
    m = step_metrics(r.t, r[col], t_step, final_window=(r.t[-1] - 0.2, r.t[-1] + 1e-9), initial=w0)
    return np.array([m.rise_time, m.percent_overshoot, m.final])


@pytest.mark.parametrize("case", ["pump", "speed"])
def test_step_halving(thesis, case):
    if case == "pump":
        sc, col, ts, x0 = _pump_step(thesis), "swash_deg", 0.5, 2.0
    else:
        sc, col, ts, x0 = _small_speed_step(thesis), "motor_speed_rad_s", 0.1, 95.0
    a = _metrics(hr.simulate(sc, substeps=10), col, ts, x0)
    b = _metrics(hr.simulate(sc, substeps=20), col, ts, x0)
    assert np.all(np.isfinite(a))
    assert np.all(np.abs(b - a) <= 0.005 * np.abs(b)), (a, b)


def _agrees_with_radau(pset):
    sc = _small_speed_step(pset, friction="tanh").with_(duration=0.4)
    eng = hr.simulate(sc)
    ref = simulate_reference(sc, method="Radau")
    for col in ("motor_speed_rad_s", "swash_deg", "pump_pressure_Pa"):
        scale = np.ptp(ref[col]) + 1e-12
        assert np.max(np.abs(eng[col] - ref[col])) < 1e-3 * scale, col


def test_engine_agrees_with_radau(thesis):
    _agrees_with_radau(thesis)


def test_pump_step_agrees_with_lsoda(thesis):
    # a step that stays clear of the 20 deg stop (the reference clamps stops only at samples)
    sc = _pump_step(thesis).with_(friction="tanh", duration=0.7, command_values=(0.0349, 0.1396))
    eng = hr.simulate(sc)
    ref = simulate_reference(sc, method="LSODA")
    a, b = _metrics(eng, "swash_deg", 0.5, 2.0), _metrics(ref, "swash_deg", 0.5, 2.0)
    assert np.all(np.abs(a - b) <= 0.005 * np.abs(b)), (a, b)


def test_engine_agrees_with_radau_with_the_hose_wall():
    # thesis-calibrated: the viscoelastic hose wall is a ninth state in both integrators
    # (with the wall frozen in the reference, as before, they differ by about 37 % of the swing)
    cal = hr.load_params("thesis-calibrated")
    assert cal["line.wall_compliance"] > 0
    _agrees_with_radau(cal)
