import numpy as np
import pytest

from hydrorig.analysis import flowmeter_flow, flowmeter_sqrt_fit, linear_fit


def test_linear_fit_recovers_line_and_band_coverage():
    rng = np.random.default_rng(5)
    sigma = 0.01
    x = np.linspace(0, 13.8e6, 200)  # Pa
    y = 0.4e-6 * x - 0.02 + sigma * rng.standard_normal(x.size)  # V
    fit = linear_fit(x, y)
    se_slope = sigma / np.sqrt(np.sum((x - x.mean()) ** 2))
    assert fit.slope == pytest.approx(0.4e-6, abs=4 * se_slope)
    assert fit.intercept == pytest.approx(-0.02, abs=4 * sigma / np.sqrt(50))
    assert fit.r2 > 0.999
    assert fit.std_error == pytest.approx(sigma, rel=0.15)
    assert 2 * sigma < fit.max_abs_error < 5 * sigma
    assert fit(7e6) == fit.predict(7e6) == pytest.approx(fit.slope * 7e6 + fit.intercept)
    xn = rng.uniform(0, 13.8e6, 4000)
    yn = 0.4e-6 * xn - 0.02 + sigma * rng.standard_normal(xn.size)
    cover = np.mean(np.abs(yn - fit(xn)) <= fit.band(xn))
    assert 0.92 < cover < 0.98


def test_linear_fit_bad_input():
    with pytest.raises(ValueError, match="distinct"):
        linear_fit([1, 1, 1], [1, 2, 3])
    with pytest.raises(ValueError, match="at least 3"):
        linear_fit([1, 2], [1, 2])
    with pytest.raises(ValueError, match="must match"):
        linear_fit([1, 2, 3], [1, 2, 3, 4])


def test_flowmeter_eq_a1():
    q_fs, v_fs = 19 / 60000, 5.0  # 19 l/min full scale, 5 V
    assert flowmeter_flow(v_fs, v_fs, q_fs) == pytest.approx(q_fs)
    assert flowmeter_flow(v_fs / 4, v_fs, q_fs) == pytest.approx(q_fs / 2)
    rng = np.random.default_rng(6)
    v = np.linspace(0.05, 5.0, 40)
    q = q_fs * np.sqrt(v / v_fs) * (1 + 0.005 * rng.standard_normal(v.size))
    fit = flowmeter_sqrt_fit(v, q, v_fs)
    assert fit.q_fs == pytest.approx(q_fs, rel=0.005)
    assert fit.r2 > 0.999
    assert fit(2.0) == pytest.approx(q_fs * np.sqrt(2.0 / v_fs), rel=0.005)
    with pytest.raises(ValueError, match=">= 0"):
        flowmeter_sqrt_fit([-1.0, 1.0], [0.0, 1.0], v_fs)
