import numpy as np
import pytest

from hydrorig.analysis import (
    has_limit_cycle,
    overshoot,
    percent_overshoot,
    rise_time,
    rms_ripple,
    settling_time,
    steady_state,
    steady_state_window,
    step_metrics,
    undershoot,
    zero_crossing_frequency,
)

FS = 1000.0
DT = 1 / FS
ZETA, WN, T_STEP = 0.3, 2 * np.pi * 10, 0.5
WD = WN * np.sqrt(1 - ZETA**2)
PHI = np.arccos(ZETA)


def second_order(t_end=3.0):
    t = np.arange(0, t_end, DT)
    tau = np.clip(t - T_STEP, 0, None)
    y = 1 - np.exp(-ZETA * WN * tau) / np.sqrt(1 - ZETA**2) * np.sin(WD * tau + PHI)
    return t, np.where(t >= T_STEP, y, 0.0)


PO = 100 * np.exp(-np.pi * ZETA / np.sqrt(1 - ZETA**2))
US = 100 * np.exp(-2 * np.pi * ZETA / np.sqrt(1 - ZETA**2))  # depth of the first trough
T_CROSS = (np.pi - PHI) / WD


def test_second_order_step_analytic():
    t, y = second_order()
    m = step_metrics(t, y, T_STEP, final=1.0, initial=0.0)
    assert m.rise_time == pytest.approx(T_CROSS, abs=DT)
    assert m.percent_overshoot == pytest.approx(PO, abs=0.05)
    assert m.overshoot == pytest.approx(PO / 100, abs=5e-4)
    assert m.peak_time == pytest.approx(np.pi / WD, abs=DT)
    assert m.undershoot_percent == pytest.approx(US, abs=0.05)
    t_env = -np.log(0.02 * np.sqrt(1 - ZETA**2)) / (ZETA * WN)  # envelope hits the 2 % band
    assert t_env - np.pi / WD <= m.settling_time <= t_env + DT
    assert rise_time(t, y, T_STEP, 1.0, 0.0) == m.rise_time
    assert percent_overshoot(t, y, T_STEP, 1.0, 0.0) == m.percent_overshoot
    assert overshoot(t, y, T_STEP, 1.0, 0.0) == m.overshoot
    assert undershoot(t, y, T_STEP, 1.0, 0.0) == m.undershoot_percent
    assert settling_time(t, y, T_STEP, 1.0, 0.0) == m.settling_time


def test_defaults_estimate_initial_and_final():
    t, y = second_order()
    y = 40 + 60 * y
    m = step_metrics(t, y, T_STEP)
    assert m.initial == pytest.approx(40, abs=1e-9)
    assert m.final == pytest.approx(100, abs=1e-6)
    assert m.percent_overshoot == pytest.approx(PO, abs=0.05)
    assert m.overshoot == pytest.approx(0.6 * PO, abs=0.05)
    assert m.peak == pytest.approx(100 + 0.6 * PO, abs=0.05)


def test_decreasing_step_mirrors():
    t, y = second_order()
    x = 5 - 3 * y
    m = step_metrics(t, x, T_STEP)
    assert (m.initial, m.final) == (pytest.approx(5), pytest.approx(2))
    assert m.rise_time == pytest.approx(T_CROSS, abs=DT)
    assert m.percent_overshoot == pytest.approx(PO, abs=0.05)
    assert m.overshoot == pytest.approx(-3 * PO / 100, abs=2e-3)  # peak - final < 0
    assert m.peak == pytest.approx(2 - 3 * PO / 100, abs=2e-3)
    assert m.undershoot_percent == pytest.approx(US, abs=0.05)


def test_first_order_10_90_and_no_crossing():
    tau = 0.05
    t = np.arange(0, 1.0, DT)
    y = np.where(t >= 0.1, 1 - np.exp(-(t - 0.1) / tau), 0.0)
    assert rise_time(t, y, 0.1, final=1.0, initial=0.0, method="10-90") == pytest.approx(tau * np.log(9), abs=1e-4)
    assert np.isnan(rise_time(t, y, 0.1, final=1.0, initial=0.0))
    assert np.isnan(undershoot(t, y, 0.1, final=1.0, initial=0.0))
    assert percent_overshoot(t, y, 0.1, final=1.0, initial=0.0) == 0.0
    # 2 % band entered at tau ln 50
    assert settling_time(t, y, 0.1, 1.0, 0.0) == pytest.approx(tau * np.log(50), abs=1e-4)


def test_steady_state_and_ripple():
    t = np.arange(0, 1.0, DT)
    x = 100 + 2 * np.sin(2 * np.pi * 30 * t)
    assert steady_state(x) == pytest.approx(100, abs=1e-12)
    assert rms_ripple(x) == pytest.approx(2 / np.sqrt(2), rel=1e-10)
    assert steady_state_window(t, np.where(t < 0.5, 0, x), 0.5, 1.0) == pytest.approx(100, abs=1e-9)


def test_bad_input():
    t, y = second_order(1.0)
    with pytest.raises(ValueError, match="samples but t has"):
        step_metrics(t, y[:-1], T_STEP)
    with pytest.raises(ValueError, match="non-finite"):
        rms_ripple([1.0, np.nan])
    with pytest.raises(ValueError, match="t_step"):
        rise_time(t, y, 5.0)
    with pytest.raises(ValueError, match="method"):
        rise_time(t, y, T_STEP, 1.0, 0.0, method="63%")
    with pytest.raises(ValueError, match="non-zero"):
        step_metrics(t, y, T_STEP, final=0.0, initial=0.0)
    with pytest.raises(ValueError, match="outside the data"):
        steady_state_window(t, y, 0.5, 2.0)
    with pytest.raises(ValueError, match="strictly increasing"):
        steady_state_window(t[::-1], y, 0.1, 0.2)


def test_limit_cycle_detector():
    rng = np.random.default_rng(1)
    t = np.arange(0, 2.0, DT)
    noise = 0.5 * rng.standard_normal(t.size)
    sustained = 100 + 10 * np.sin(2 * np.pi * 11 * t) + noise
    lc = has_limit_cycle(t, sustained, 0.0, 2.0)
    assert lc and lc.flag
    assert lc.frequency == pytest.approx(11, abs=0.1)
    assert lc.amplitude == pytest.approx(10, rel=0.05)
    assert lc.decay_ratio == pytest.approx(1, abs=0.1)
    decaying = 100 + 10 * np.exp(-t / 0.5) * np.sin(2 * np.pi * 11 * t) + noise
    lc = has_limit_cycle(t, decaying, 0.0, 2.0)
    assert not lc and lc.decay_ratio < 0.5
    growing = 100 + 10 * np.exp((t - 2) / 0.5) * np.sin(2 * np.pi * 11 * t)
    assert not has_limit_cycle(t, growing, 0.0, 2.0)
    ripple = 100 + 1.0 * np.sin(2 * np.pi * 30 * t) + 0.2 * noise  # ripple, below 5 % of 100
    assert not has_limit_cycle(t, ripple, 0.0, 2.0)
    white = 100 + 10 * rng.standard_normal(t.size)  # broadband, not periodic
    assert not has_limit_cycle(t, white, 0.0, 2.0)


def test_zero_crossing_frequency():
    rng = np.random.default_rng(2)
    t = np.arange(0, 3.0, DT)
    x = 3 + np.sin(2 * np.pi * 7.3 * t + 0.4) + 0.05 * rng.standard_normal(t.size)
    assert zero_crossing_frequency(t, x) == pytest.approx(7.3, abs=0.02)
    assert np.isnan(zero_crossing_frequency(t, t))  # a ramp has one crossing


def test_ripple_band_times_the_transient_not_the_ripple():
    """A second-order step with a steady sine ripple of RMS 0.03 (peak a = 0.042): a 2 % band
    is left by the ripple until the end of the record (last 50 ms); the ripple band (3 RMS = 9 %) times the
    transient, bracketed by the clean response's settling in the bands 9 % -/+ a."""
    from hydrorig.analysis import ripple_band

    t, y = second_order()
    a = 0.03 * np.sqrt(2)
    yr = y + np.where(t >= T_STEP, a * np.sin(2 * np.pi * 47 * t), 0.0)
    assert settling_time(t, yr, T_STEP, 1.0, 0.0, band=0.02) > t[-1] - T_STEP - 0.05  # the ripple
    rms = rms_ripple(yr[t > 2.0])
    assert rms == pytest.approx(0.03, rel=0.02)
    band = ripple_band(0.02, rms, 1.0, factor=3.0)
    assert band == pytest.approx(0.09, rel=0.02)
    ts = settling_time(t, yr, T_STEP, 1.0, 0.0, band=band)
    assert (
        settling_time(t, y, T_STEP, 1.0, 0.0, band=band + a)
        <= ts
        <= settling_time(t, y, T_STEP, 1.0, 0.0, band=band - a)
    )
    # a band already wider than the ripple is kept; a negative increment works; bad input refused
    assert ripple_band(0.2, rms, -1.0) == 0.2
    assert ripple_band(0.05, np.nan, 1.0) == 0.05
    with pytest.raises(ValueError, match="factor"):
        ripple_band(0.05, rms, 1.0, factor=-1)
