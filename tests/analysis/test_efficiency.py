import numpy as np
import pytest

from hydrorig.analysis import (
    average_over_repeats,
    efficiency_windows,
    relative_efficiency_flow,
    relative_efficiency_pointwise,
    relative_efficiency_ratio_of_means,
)

t = np.arange(0, 4.0, 1e-3)


def test_identical_and_scaled():
    rng = np.random.default_rng(0)
    w = 100 + rng.standard_normal(t.size)
    for f in (relative_efficiency_pointwise, relative_efficiency_ratio_of_means):
        assert f(t, w, w, 2.0, 4.0) == pytest.approx(1.0, abs=1e-12)
        assert f(t, 0.97 * w, w, 2.0, 4.0) == pytest.approx(0.97, abs=1e-12)


def test_pointwise_vs_ratio_of_means():
    w_no = np.where(t < 3.0, 2.0, 1.0)
    w_by = np.ones_like(t)
    assert relative_efficiency_pointwise(t, w_by, w_no, 2.0, 4.0) == pytest.approx(0.75)
    assert relative_efficiency_ratio_of_means(t, w_by, w_no, 2.0, 4.0) == pytest.approx(1 / 1.5)


def test_thesis_windows_partition_whole():
    win = efficiency_windows(2.0)
    assert win["transient"] == pytest.approx((2.0, 2.2))
    assert win["steady"] == pytest.approx((2.2, 4.0))
    assert win["whole"] == pytest.approx((2.0, 4.0))
    w_no = np.full_like(t, 100.0)
    w_by = np.where(t < 2.2 - 1e-9, 96.0, 99.0)
    e = {k: relative_efficiency_pointwise(t, w_by, w_no, *v) for k, v in win.items()}
    assert e["transient"] == pytest.approx(0.96)
    assert e["steady"] == pytest.approx(0.99)
    assert e["whole"] == pytest.approx((200 * 0.96 + 1800 * 0.99) / 2000)


def test_flow_eq_2_3_and_repeats():
    q_p = np.full_like(t, 3e-4)
    q_m = q_p - 6e-6  # 2 % bypassed
    assert relative_efficiency_flow(t, q_m, q_p, 2.0, 4.0) == pytest.approx(0.98)
    assert average_over_repeats([0.95, 0.97, 0.99]) == pytest.approx(0.97)


def test_bad_input():
    w = np.ones_like(t)
    with pytest.raises(ValueError, match="zero"):
        relative_efficiency_pointwise(t, w, np.where(t < 2.1, 0.0, 1.0), 2.0, 4.0)
    with pytest.raises(ValueError, match="outside the data"):
        relative_efficiency_pointwise(t, w, w, 2.0, 6.0)
    with pytest.raises(ValueError, match="must match"):
        relative_efficiency_flow(t, w[:10], w, 2.0, 4.0)
    with pytest.raises(ValueError, match="non-finite"):
        average_over_repeats([0.9, np.inf])
