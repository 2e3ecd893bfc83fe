"""The linearisation sees the hose wall's state (circuit/plant.py): with a compliant wall the
linearised bypass-loop critical gain agrees with the simulated one."""

import pytest

import hydrorig as hr
from hydrorig.tuning import bypass_critical_gain_linear, bypass_critical_gain_simulated
from hydrorig.tuning.linear import PLANT_STATES, bypass_operating_point


def test_wall_state_is_in_equilibrium_at_the_operating_point():
    p = hr.load_params("thesis-calibrated")
    op = bypass_operating_point(p)
    assert PLANT_STATES[7] == "hose_wall_volume_m3"
    assert op.x[7] == pytest.approx(p["line.wall_compliance"] * op.x[3])
    assert abs(op.residual()[7]) < 1e-12


def test_linear_and_simulated_bypass_kcr_agree_with_a_hose_wall():
    p = hr.load_params("thesis-calibrated")
    assert p["line.wall_compliance"] > 0
    lin = bypass_critical_gain_linear(p)
    sim = bypass_critical_gain_simulated(p)
    assert lin.kcr == pytest.approx(sim.kcr, rel=0.05)
