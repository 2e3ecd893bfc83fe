"""Linearisation of the compiled plant with the 1 kHz sample-and-hold: known discrete loops
by hand, the thesis set's critical gains, the amplifier calibration, python-control export."""

import math

import numpy as np
import pytest

from hydrorig.tuning import (
    LinearPlant,
    calibrate_amplifier_gain,
    critical_gain_discrete,
    critical_gain_linear,
    linearize_pump,
    pump_critical_gain,
    pump_operating_point,
)
from hydrorig.tuning.linear import expm, jacobian, stable_range_discrete

DT = 1e-3


def lag_plant(tau, delay=0):
    return LinearPlant(
        np.array([[-1 / tau]]), np.array([[1 / tau]]), np.array([[1.0]]), np.zeros((1, 1)), ("x",), "u", "y", DT, delay
    )


def test_first_order_lag_with_zoh_by_hand():
    # x+ = a x + (1-a) u, u = -K x: pole a - K(1-a) leaves through z = -1 at K = (1+a)/(1-a), 500 Hz
    tau = 5e-3
    a = math.exp(-DT / tau)
    cg = critical_gain_linear(lag_plant(tau))
    assert cg.kcr == pytest.approx((1 + a) / (1 - a), rel=1e-8)
    assert cg.freq_hz == pytest.approx(500.0)


def test_first_order_lag_with_one_sample_delay_by_hand():
    # z^2 - a z + K(1-a) = 0: complex pair on |z| = 1 at K = 1/(1-a), angle arccos(a/2)
    tau = 5e-3
    a = math.exp(-DT / tau)
    cg = critical_gain_linear(lag_plant(tau, delay=1))
    assert cg.kcr == pytest.approx(1 / (1 - a), rel=1e-8)
    assert cg.freq_hz == pytest.approx(math.acos(a / 2) / (2 * math.pi * DT), rel=1e-8)


def test_integrator_with_zoh_by_hand():
    # x+ = x + T u: pole 1 - K T, critical at K = 2/T (an open loop on the unit circle is accepted)
    kcr, f = critical_gain_discrete([[1.0]], [[DT]], [[1.0]], [[0.0]], DT)
    assert kcr == pytest.approx(2 / DT, rel=1e-8)
    assert f == pytest.approx(500.0)


def test_unstable_open_loop_stabilised_by_a_gain():
    # x+ = 1.01 x + T u: pole 1.01 - K T is inside the unit circle for 0.01/T < K < 2.01/T
    kmin, kcr, f = stable_range_discrete([[1.01]], [[DT]], [[1.0]], [[0.0]], DT)
    assert kmin == pytest.approx(0.01 / DT, rel=1e-8)
    assert kcr == pytest.approx(2.01 / DT, rel=1e-8)
    assert f == pytest.approx(500.0)


def test_no_stabilising_gain_is_refused():
    # an unstable mode the input cannot reach
    A = [[1.01, 0.0], [0.0, 0.5]]
    with pytest.raises(ValueError, match="no P gain"):
        critical_gain_discrete(A, [[0.0], [DT]], [[0.0, 1.0]], [[0.0]], DT)


def test_expm_matches_series_definition():
    M = np.array([[0.0, 1.0], [-4.0, -0.4]])
    e = expm(M)
    w = math.sqrt(4 - 0.04)
    # closed form of a damped oscillator at t = 1
    x11 = math.exp(-0.2) * (math.cos(w) + 0.2 / w * math.sin(w))
    assert e[0, 0] == pytest.approx(x11, rel=1e-12)


def test_operating_point_is_a_steady_state(pset):
    op = pump_operating_point(pset, 6.9e6)
    ix = op.circuit.state_index
    th, w, i, pr = ix("plate.theta"), ix("plate.omega"), ix("drive.i"), ix("line.pressure")
    res = op.residual()
    assert np.all(np.abs(res[[th, w, i, pr]]) < 1e-6 * np.array([1, 1, 1, 1e6]))
    A, B = jacobian(op)
    # swashplate row: -(S2 + Kp2 P)/J stiffness and -(Bp + Bd)/J damping (Eq B.7 linearised)
    j = pset["swashplate.inertia"] + pset["dc_motor.inertia"]
    stiff = pset["swashplate.s2"] + pset["swashplate.kp2"] * op.pressure
    assert A[w, th] == pytest.approx(-stiff / j, rel=1e-5)
    assert A[w, w] == pytest.approx(-(pset["swashplate.viscous"] + pset["dc_motor.viscous"]) / j, rel=1e-6)
    assert B[i, 0] == pytest.approx(pset["amplifier.gain"] / op.te, rel=1e-6)


def test_kcr_at_0_mpa_near_table_3_1(pset):
    # Table 3.1: 0.14 V/deg at 0 MPa, the point amplifier.gain was calibrated on
    cg = pump_critical_gain(pset, 0.0)
    assert cg.kcr_deg == pytest.approx(0.14, rel=0.04)
    assert 10.0 < cg.freq_hz < 12.5  # Table 3.3 (the thesis's model): 10.6 Hz


def test_kcr_and_frequency_rise_with_pressure(pset):
    cgs = [pump_critical_gain(pset, p * 1e6) for p in (0, 3.45, 6.9, 10.35, 13.8)]
    k = [c.kcr_deg for c in cgs]
    f = [c.freq_hz for c in cgs]
    assert all(np.diff(k) > 0) and all(np.diff(f) > 0)
    assert k[-1] / k[0] > 4.0


def test_sample_and_hold_lowers_kcr_at_high_pressure(pset):
    pl = linearize_pump(pset, 13.8e6)
    s, c = critical_gain_linear(pl), critical_gain_linear(pl, sampled=False)
    assert s.kcr < 0.8 * c.kcr
    # the continuous loop reproduces Table 3.1's 1.05 V/deg within 5 % (see docs/tuning.md)
    assert c.kcr_deg == pytest.approx(1.05, rel=0.05)


def test_calibrate_amplifier_gain(pset):
    g = calibrate_amplifier_gain(pset, 0.14, 0.0)
    assert g == pytest.approx(pset["amplifier.gain"], rel=0.05)
    assert pump_critical_gain(pset.derive({"amplifier.gain": g}), 0.0).kcr_deg == pytest.approx(0.14, rel=1e-6)


def test_delay_lowers_kcr(pset):
    a = critical_gain_linear(linearize_pump(pset, 6.9e6))
    b = critical_gain_linear(linearize_pump(pset, 6.9e6, delay=1))
    assert b.kcr < a.kcr and b.freq_hz < a.freq_hz


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_python_control_export_agrees(pset):
    control = pytest.importorskip("control")
    pl = linearize_pump(pset, 6.9e6)
    cg = critical_gain_linear(pl)
    sysd = pl.to_control()
    assert isinstance(sysd, control.StateSpace) and sysd.dt == pytest.approx(DT)
    gm, pm, wcg, wcp = control.margin(sysd)
    assert gm == pytest.approx(cg.kcr, rel=1e-4)
    assert wcg / (2 * math.pi) == pytest.approx(cg.freq_hz, rel=1e-4)
    tf = pl.to_tf()
    assert isinstance(tf, control.TransferFunction)
    f = np.array([5.0, 27.0, 100.0])
    assert np.allclose(pl.frequency_response(f), tf(np.exp(2j * np.pi * f * DT)), rtol=1e-6)
    sysc = pl.to_control(discrete=False)
    assert sysc.dt in (0, None) and sysc.nstates == 4
