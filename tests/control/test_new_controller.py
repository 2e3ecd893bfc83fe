"""A new controller is its module and its parameters: declared and registered here, in this
file alone, it runs in the engine unchanged and does what its step says."""

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.components._jit import jit
from hydrorig.components.declare import Param
from hydrorig.control import Controller, kinds, register

BAND = 3.0  # rad/s


@jit
def deadband_step(w_cmd, w_meas, kp, band, umax, dt):
    """Proportional valve opening on the overshoot beyond a dead band [rad/s], one-sided."""
    e = w_meas - w_cmd - band
    if e <= 0.0:
        return (0.0,)
    return (min(kp * e, umax),)


def declare_deadband(opts):
    return Controller(
        "bypass",
        "deadband-p",
        "P on the overshoot beyond a dead band.",
        (Param("kp", "bypass_controller.kp", "V/(rad/s)"), Param("umax", "bypass_controller.output_limit", "V")),
        (),
        deadband_step,
        fixed={"band": BAND},
    )


def test_a_new_bypass_controller_runs_in_the_engine():
    register("bypass", "deadband-p", declare_deadband)
    assert "deadband-p" in kinds("bypass")
    sc = hr.load_scenario("standard-step", params="thesis-calibrated")
    new = hr.simulate("standard-step", params="thesis-calibrated", overrides={"bypass.controller": "deadband-p"})
    also = hr.simulate(sc, params=sc.params.derive({"bypass_controller.kind": "deadband-p"}))
    assert (new.data == also.data).all()  # chosen by the scenario or by the set
    w, cmd, u = new["motor_speed_meas_rad_s"], new["speed_cmd_rad_s"], new["valve_cmd"]
    kp = sc.params["bypass_controller.kp"]
    # the valve command is the step's law, sample by sample (the measured speed is what it read)
    expect = np.where(w - cmd - BAND > 0.0, np.minimum(kp * (w - cmd - BAND), 10.0), 0.0)
    assert np.allclose(u, expect, rtol=0, atol=1e-12)
    assert u.max() > 0.0  # it opened on the overshoot
    shut = hr.simulate(sc.with_(bypass=False))
    plain = hr.simulate(sc)

    def peak(r):
        return r["motor_speed_rad_s"].max()

    assert peak(plain) < peak(new) < peak(shut)  # opens less than the thesis's PID, more than none


def test_unknown_controller_kind_names_the_kinds():
    sc = hr.load_scenario("standard-step", params="thesis-calibrated")
    with pytest.raises(ValueError) as e:
        hr.simulate(sc.with_(bypass_controller="no-such-kind"))
    assert "resettable-pid" in str(e.value)
