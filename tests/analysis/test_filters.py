import numpy as np
import pytest

from hydrorig.analysis import lowpass

FS = 1000.0
t = np.arange(0, 2.0, 1 / FS)
mid = slice(300, -300)  # away from the edges


def test_passes_10_hz_without_lag():
    x = np.sin(2 * np.pi * 10 * t)
    y = lowpass(x, FS)  # 250 Hz, order 4, zero phase
    assert np.max(np.abs(y[mid] - x[mid])) < 1e-3


def test_attenuates_400_hz_as_butterworth_squared():
    x = np.sin(2 * np.pi * 400 * t)
    gain = np.sqrt(2) * np.std(lowpass(x, FS)[mid])
    # digital Butterworth (bilinear): |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi fc/fs))^(2 n)),
    # applied twice by the zero-phase filter
    w = np.tan(np.pi * 400 / FS) / np.tan(np.pi * 250 / FS)
    assert gain == pytest.approx(1 / (1 + w**8), rel=0.02)
    assert gain < 1e-3


def test_bad_input():
    with pytest.raises(ValueError, match="fs/2"):
        lowpass(np.zeros(100), FS, fc=600)
    with pytest.raises(ValueError, match="too short"):
        lowpass(np.zeros(10), FS)
    with pytest.raises(ValueError, match="non-finite"):
        lowpass([0.0, np.nan] * 50, FS)
