"""Gain schedules in the forms of Eqs 3.2-3.4, and their hand-off to the swashplate controller."""

import numpy as np
import pytest

from hydrorig.control.schedule import scheduled_gains
from hydrorig.params import thesis_table
from hydrorig.tuning import compare_curves, fit_schedule, schedule_from_pset, thesis_schedule
from hydrorig.units import DEG, MPA


def table_fit():
    t = thesis_table("3.3")
    return t, fit_schedule(t["pressure_MPa"], t["kp_V_per_deg"], t["ki_V_per_deg_s"], t["kd_V_s_per_deg"])


def test_fit_of_table_3_3_gives_eqs_3_2_to_3_4_back():
    t, s = table_fit()
    diff = compare_curves(s, thesis_schedule(), t["pressure_MPa"])
    for k in ("kp", "ki", "kd"):
        assert np.all(np.abs(diff[k]) < 0.05), (k, diff[k])
    # the exponents, which are well conditioned, agree closely
    assert s.kp_b == pytest.approx(0.142, rel=0.01)
    assert s.ki_b == pytest.approx(0.251, rel=0.03)


def test_exact_recovery_of_known_curves():
    p = np.linspace(0, 13.8, 7)
    kp, ki, kd = 0.05 * np.exp(0.2 * p), 3.0 * np.exp(0.1 * p), 1e-5 * p**2 - 1e-4 * p + 1e-3
    s = fit_schedule(p, kp, ki, kd)
    assert (s.kp_a, s.kp_b, s.ki_a, s.ki_b) == pytest.approx((0.05, 0.2, 3.0, 0.1), rel=1e-9)
    assert (s.kd_c2, s.kd_c1, s.kd_c0) == pytest.approx((1e-5, -1e-4, 1e-3), rel=1e-6)


def test_handoff_to_the_swashplate_controller(pset):
    _, s = table_fit()
    over = s.overrides()
    assert over["swash_controller.kind"] == "scheduled"
    assert all(v.split()[-1] != v for k, v in over.items() if k != "swash_controller.kind")  # every value has a unit
    p2 = s.apply(pset)
    back = schedule_from_pset(p2)
    for name in ("kp_a", "kp_b", "ki_a", "ki_b", "kd_c2", "kd_c1", "kd_c0"):
        assert getattr(back, name) == pytest.approx(getattr(s, name), rel=1e-5)
    for p in (0.0, 6.9, 13.8):
        kp, ki, kd = scheduled_gains(p * MPA, p2)  # what the engine's controller computes (V/rad)
        assert kp * DEG == pytest.approx(float(s.kp(p)), rel=1e-5)
        assert ki * DEG == pytest.approx(float(s.ki(p)), rel=1e-5)
        assert kd * DEG == pytest.approx(float(s.kd(p)), rel=1e-4)


def test_thesis_set_carries_eqs_3_2_to_3_4(pset):
    s = schedule_from_pset(pset)
    d = compare_curves(s, thesis_schedule(), [0, 6.9, 13.8])
    assert all(np.allclose(v, 0, atol=1e-9) for v in d.values())


def test_fit_needs_three_points_and_positive_gains():
    with pytest.raises(ValueError):
        fit_schedule([0, 1], [1, 2], [1, 2], [1, 2])
    with pytest.raises(ValueError):
        fit_schedule([0, 1, 2], [1, -2, 3], [1, 2, 3], [1, 2, 3])
