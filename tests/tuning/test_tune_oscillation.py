"""Limit-cycle detection: decaying, growing, sustained and no oscillation are told apart."""

import numpy as np
import pytest

from hydrorig.tuning import classify_oscillation

FS = 1000.0
T = np.arange(0, 3.0, 1 / FS)
F = 25.0


def sig(sigma, amp=1.0, offset=8.0, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    return offset + amp * np.exp(sigma * T) * np.sin(2 * np.pi * F * T) + noise * rng.standard_normal(T.size)


@pytest.mark.parametrize("sigma,kind", [(-1.5, "decaying"), (1.5, "growing"), (0.0, "sustained")])
def test_kinds(sigma, kind):
    o = classify_oscillation(T, sig(sigma), 0.5, 3.0, floor=1e-3)
    assert o.kind == kind
    assert o.frequency == pytest.approx(F, rel=0.01)
    assert o.unstable == (kind in ("sustained", "growing"))


def test_sustained_with_noise_and_psd_peak():
    o = classify_oscillation(T, sig(0.0, amp=0.5, noise=0.05), 0.5, 3.0, floor=1e-2)
    assert o.kind == "sustained"
    assert o.psd_peak_hz == pytest.approx(F, abs=1.0)


def test_saturated_clipped_cycle_is_sustained():
    x = np.clip(sig(0.0, amp=3.0), 6.0, 10.0)  # a limit cycle between stops
    assert classify_oscillation(T, x, 0.5, 3.0).kind == "sustained"


def test_settled_is_none():
    x = 8.0 + 1e-6 * np.sin(2 * np.pi * F * T)
    assert classify_oscillation(T, x, 0.5, 3.0, floor=1e-3).kind == "none"
    assert not classify_oscillation(T, np.full(T.size, 8.0), 0.5, 3.0).unstable


def test_non_finite_is_growing():
    x = sig(0.0)
    x[-10:] = np.nan
    assert classify_oscillation(T, x, 0.5, 3.0).kind == "growing"
