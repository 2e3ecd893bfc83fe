"""T_e(P) identification from critical gains (Section 3.1.3) and Eq 3.1."""

import math

import numpy as np
import pytest

from hydrorig.params import thesis_table
from hydrorig.tuning import (
    EQ31_PRINTED,
    SimulationSetup,
    critical_gain_simulated,
    eq31_vs_table_3_2,
    eval_eq31,
    fit_eq31,
    identify_te,
    kcr_of_te,
    linearize_pump,
    te_sensitivity,
)

PRESSURES = (0.0, 1.725, 3.45, 6.9, 10.35, 13.8)


def test_round_trip_from_simulated_critical_gains(pset):
    """Simulate with a known T_e(P) (0.7 x Table 3.2), measure K_cr and f by bisection (friction
    off), identify T_e back with the linearised model from both the gain and the frequency."""
    known = pset.derive({"amplifier.te_scale": 0.7})
    setup = SimulationSetup(rtol=0.004)
    for p in PRESSURES:
        te_true = linearize_pump(known, p * 1e6).op.te
        cg = critical_gain_simulated(known, p * 1e6, setup, friction=False)
        est = identify_te(pset, p * 1e6, cg.kcr_deg, cg.freq_hz)  # the nominal set: T_e is the unknown
        if p >= 3.45:
            assert est.te_gain == pytest.approx(te_true, rel=0.05), p
            assert est.te_freq == pytest.approx(te_true, rel=0.05), p
            assert est.te_both == pytest.approx(te_true, rel=0.05), p
        else:
            # below 3.45 MPa K_cr depends little on T_e (d ln Kcr / d ln Te: -0.21 at 0 MPa, -0.35 at
            # 1.725, against -0.59 at 6.9): a 1 % error in K_cr is a 3-5 % error in T_e there.  On the
            # noise-free simulator the round trip still lands within 3 %.
            assert abs(est.sens_gain) < 0.4, (p, est.sens_gain)
            assert est.te_both == pytest.approx(te_true, rel=0.10), p


def test_sensitivity_grows_with_pressure(pset):
    s = [
        te_sensitivity(linearize_pump(pset, p * 1e6), linearize_pump(pset, p * 1e6).op.te)[0] for p in (0.0, 3.45, 6.9)
    ]
    assert abs(s[0]) < 0.2 < abs(s[1]) < abs(s[2])


def test_identification_is_exact_on_the_model(pset):
    pl = linearize_pump(pset, 8.0e6)
    k, f = kcr_of_te(pl, 2.5e-3)
    est = identify_te(pset, 8.0e6, k, f)
    assert (est.te_gain, est.te_freq, est.te_both) == pytest.approx((2.5e-3,) * 3, rel=1e-5)


def test_unreachable_gain_gives_nan(pset):
    est = identify_te(pset, 0.0, 0.01)  # far below anything the model can do at any T_e
    assert math.isnan(est.te_gain)


def test_eq31_printed_vs_table_3_2():
    d = eq31_vs_table_3_2()
    p = d["pressure_MPa"]
    assert np.all(np.abs(d["rel_err_eq31"][p <= 6.9]) < 0.05)  # fine at low pressure
    at138 = float(eval_eq31(EQ31_PRINTED, 13.8))
    assert at138 == pytest.approx(0.25e-3, abs=0.02e-3)  # errata: ~0.24 ms, not 0.94 ms
    assert float(eval_eq31(EQ31_PRINTED, 14.3)) < 0  # negative above ~14.2 MPa
    assert np.all(np.abs(d["rel_err_refit"]) < 0.03)  # a 5th-order refit is fine


def test_fit_eq31_recovers_a_polynomial():
    x = np.linspace(0, 13.8, 9)
    c = np.array([-2e-7, 1e-5, -2e-4, 2e-3, -1e-2, 0.026])
    assert np.allclose(fit_eq31(x, np.polyval(c, x)), c, rtol=1e-6, atol=1e-12)
    t = thesis_table("3.2")
    assert len(fit_eq31(t["pressure_MPa"], t["te_s"])) == 6
