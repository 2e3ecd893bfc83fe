"""The linearisation sees the hose wall's state (components/hose_wall.py): with a compliant wall the
linearised bypass-loop critical gain agrees with the simulated one."""

import pytest

import hydrorig as hr
from hydrorig.tuning import bypass_critical_gain_linear, bypass_critical_gain_simulated
from hydrorig.tuning.linear import bypass_operating_point, linearize_bypass


def test_wall_state_is_in_equilibrium_at_the_operating_point():
    p = hr.load_params("thesis-calibrated")
    op = bypass_operating_point(p)
    iw = op.circuit.state_index("wall.v")
    assert op.x[iw] == pytest.approx(p["line.wall_compliance"] * op.pressure)
    assert abs(op.residual()[iw]) < 1e-12
    assert "wall.v" in linearize_bypass(p).states


def test_linear_and_simulated_bypass_kcr_agree_with_a_hose_wall():
    p = hr.load_params("thesis-calibrated")
    assert p["line.wall_compliance"] > 0
    lin = bypass_critical_gain_linear(p)
    sim = bypass_critical_gain_simulated(p)
    assert lin.kcr == pytest.approx(sim.kcr, rel=0.05)
