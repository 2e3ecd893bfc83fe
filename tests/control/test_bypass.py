"""The one-sided valve never adds flow; the resettable integrator is zero whenever speed <= command."""

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.components.servo_valve import bypass_flow
from hydrorig.control.bypass import resettable_step


def test_valve_flow_is_never_negative():
    for q in (-3e-4, -1e-6, 0.0, 1e-5, 2e-4):
        for p in (-1e5, 0.0, 1e5, 4e6, 13.8e6):
            assert bypass_flow(q, p, 1 / np.sqrt(6.9e6), 5e4) >= 0.0
    assert bypass_flow(-1e-4, 5e6, 1 / np.sqrt(6.9e6), 5e4) == 0.0


def test_bypass_flow_in_a_run_is_one_sided():
    r = hr.simulate("standard-step", overrides={"bypass.enabled": True, "load.backpressure": "4 MPa"})
    q = r["bypass_flow_m3_s"]
    assert q.min() >= 0.0
    assert q.max() > 0.0  # it did open
    assert r["valve_cmd"].min() >= 0.0  # the signal conditioner passes positive commands only


def test_resettable_integrator_is_zero_when_speed_at_or_below_command():
    r = hr.simulate("standard-step", overrides={"bypass.enabled": True})
    w, cmd, i = r["motor_speed_rad_s"], r["speed_cmd_rad_s"], r["bypass_integrator_V"]
    below = w <= cmd
    assert below.any() and (~below).any()
    assert np.all(i[below] == 0.0)
    assert np.any(i[~below] > 0.0)


def test_resettable_step_unit():
    kp, ki, kd, tf, umax = 0.013, 0.72, 0.0, 1e-3, 10.0
    i = e_prev = d = started = 0.0
    for _ in range(50):  # overshoot (2 rad/s above the command): integrator winds up
        u, i, e_prev, d, started = resettable_step(100.0, 102.0, kp, ki, kd, tf, umax, 1e-3, i, e_prev, d, started)
    assert i == pytest.approx(0.72 * 2.0 * 50e-3)
    assert u == pytest.approx(0.013 * 2.0 + i)
    u, i, e_prev, d, started = resettable_step(100.0, 99.0, kp, ki, kd, tf, umax, 1e-3, i, e_prev, d, started)
    assert i == 0.0 and u == 0.0  # undershoot: reset, valve closed
