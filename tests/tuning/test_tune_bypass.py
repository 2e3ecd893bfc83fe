"""The bypass valve loop of Section 4.3.1 (4 MPa, pump at full stroke, no flywheel)."""

import pytest

from hydrorig.tuning import (
    bypass_critical_gain_linear,
    bypass_critical_gain_simulated,
    bypass_designs,
    bypass_operating_point,
)


def test_operating_point(pset):
    op = bypass_operating_point(pset, 4e6, 100.0)
    r = op.residual()
    ix = op.circuit.state_index
    assert abs(r[ix("line.pressure")]) < 1.0 and abs(r[ix("motor.omega")]) < 1e-6
    assert op.u[1] > 0  # the valve is open: the one-sided conditioner is inactive
    assert op.pressure > 4e6  # RV2 setting + motor friction and damping


def test_linear_and_simulated_agree(pset):
    # the simulation runs the engine's flow-source configuration (see tuning.bypass): compare
    # like with like (measured: 0.05 %), and the held pump differs from it by its leakage slope
    lin = bypass_critical_gain_linear(pset, source=True)
    sim = bypass_critical_gain_simulated(pset)
    assert sim.kcr == pytest.approx(lin.kcr, rel=0.02)
    assert sim.freq_hz == pytest.approx(lin.freq_hz, rel=0.02)
    held = bypass_critical_gain_linear(pset)
    assert held.kcr == pytest.approx(lin.kcr, rel=0.10)


def test_model_kcr_against_table_4_1(pset):
    # Table 4.1 (corrected): Kcr 0.021 V/(rad/s), Pcr 0.035 s.  With Appendix C's valve gains the
    # model's loop goes critical at about half that gain, with a ~20 % longer period.
    cg = bypass_critical_gain_linear(pset)
    assert 0.3 < cg.kcr / 0.021 < 0.7
    assert 1.0 < cg.pcr / 0.035 < 1.4
    kinds = [d.kind for d in bypass_designs(cg)]
    assert kinds == ["p", "pi", "pid"]


def test_not_enough_pump_flow_is_an_error(pset):
    # refused when the scenario is built: the speed is above what the pump delivers (docs/keys.md, relations)
    with pytest.raises(ValueError, match="pump can deliver|nothing left for the bypass"):
        bypass_operating_point(pset, 4e6, 170.0)
