"""Critical gain by simulation (bisection + limit-cycle detection) against the linearisation."""

import pytest

from hydrorig.tuning import SimulationSetup, critical_gain_simulated, pump_critical_gain

# tolerance of the agreement with friction off: 3 % on the gain and the frequency (measured:
# within 0.7 %; the bisection itself stops at 1 %)
TOL = 0.03


@pytest.mark.parametrize("p_mpa", [6.9, 13.8])
def test_simulation_agrees_with_linearisation_without_friction(pset, p_mpa):
    lin = pump_critical_gain(pset, p_mpa * 1e6)
    sim = critical_gain_simulated(pset, p_mpa * 1e6, friction=False)
    assert sim.kcr == pytest.approx(lin.kcr, rel=TOL)
    assert sim.freq_hz == pytest.approx(lin.freq_hz, rel=TOL)
    assert sim.info["lo"] < sim.info["hi"] and (sim.info["hi"] - sim.info["lo"]) / sim.info["hi"] <= 0.01
    assert sim.info["osc_hi"].unstable and not sim.info["osc_lo"].unstable


def test_friction_raises_kcr_most_at_low_pressure(pset):
    setup = SimulationSetup(rtol=0.02)
    r = {}
    for p in (0.0, 13.8):
        lin = pump_critical_gain(pset, p * 1e6)
        sim = critical_gain_simulated(pset, p * 1e6, setup, friction=True)
        r[p] = sim.kcr / lin.kcr
        assert sim.kcr > lin.kcr  # Coulomb friction stops small oscillations
    assert r[0.0] > 1.3 and r[13.8] < 1.2 and r[0.0] > r[13.8]


def test_kcr_rises_with_pressure_in_simulation(pset):
    k = [critical_gain_simulated(pset, p * 1e6, SimulationSetup(rtol=0.02)).kcr for p in (0.0, 6.9, 13.8)]
    assert k[0] < k[1] < k[2]
