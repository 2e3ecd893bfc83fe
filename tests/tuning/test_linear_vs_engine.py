"""The linearisation and the engine describe the same circuit: the dominant closed-loop pole of
the linearised, sampled P loop (pump against its relief valve) predicts the frequency and the
decay of the engine's small-step response, Coulomb friction off (the linearisation leaves the
constant sliding term out)."""

import math

import numpy as np
import pytest
from scipy.signal import find_peaks

import hydrorig as hr
from hydrorig.tuning.linear import _closed_loop, critical_gain_linear, linearize_pump
from hydrorig.tuning.simulation import SimulationSetup, run_pump_p


@pytest.mark.parametrize("pressure, fraction", [(3.45e6, 0.5), (6.9e6, 0.6)])
def test_dominant_pole_predicts_the_engine_step(pressure, fraction):
    p = hr.load_params("thesis-calibrated")
    pl = linearize_pump(p, pressure)
    k = fraction * critical_gain_linear(pl).kcr
    Ad, Bd, Cd, Dd = pl.discrete()
    ev = np.linalg.eigvals(_closed_loop(Ad, Bd, Cd, Dd, k, pl.sign))
    osc = ev[np.abs(ev.imag) > 1e-9]
    z = osc[np.argmax(np.abs(osc))]
    f_lin = abs(np.angle(z)) / (2 * math.pi * pl.dt)
    sigma_lin = math.log(abs(z)) / pl.dt

    setup = SimulationSetup()
    r, _ = run_pump_p(p, pressure, k, setup, friction=False)
    m = r.t > setup.t_step
    t, y = r.t[m], r["swash_deg"][m] - r["swash_deg"][-1]
    pk, _ = find_peaks(np.abs(y))
    pk = pk[:6]
    f_sim = 1.0 / (2.0 * np.mean(np.diff(t[pk])))
    sigma_sim = np.polyfit(t[pk], np.log(np.abs(y[pk])), 1)[0]
    assert f_sim == pytest.approx(f_lin, rel=0.01)
    assert sigma_sim == pytest.approx(sigma_lin, rel=0.05)
