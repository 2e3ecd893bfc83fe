"""Zero-phase low-pass filtering (thesis Section 5.2.1: speed filtered at 250 Hz)."""

from __future__ import annotations

import numpy as np
from scipy import signal

__all__ = ["lowpass"]


def lowpass(x, fs: float, fc: float = 250.0, order: int = 4, axis: int = -1) -> np.ndarray:
    """Zero-phase Butterworth low-pass (``butter`` as SOS, then ``sosfiltfilt``).

    Parameters
    ----------
    x : array_like
        Signal (any unit), filtered along `axis`.
    fs : float
        Sampling frequency (Hz).
    fc : float
        Cut-off frequency (Hz), ``0 < fc < fs/2``; 250 Hz as in the thesis.
    order : int
        Butterworth order of one pass. Forward-backward filtering squares the
        magnitude response: -6 dB at `fc`, no phase shift.

    Returns
    -------
    ndarray
        Filtered signal, same shape as `x`.
    """
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        raise ValueError("x contains non-finite values; only finite numbers are allowed")
    if not (fs > 0 and 0 < fc < fs / 2):
        raise ValueError(f"fc={fc} Hz with fs={fs} Hz; allowed is 0 < fc < fs/2 = {fs / 2} Hz")
    if int(order) != order or order < 1:
        raise ValueError(f"order={order}; allowed is an integer >= 1")
    sos = signal.butter(int(order), fc, btype="low", fs=fs, output="sos")
    try:
        return signal.sosfiltfilt(sos, x, axis=axis)
    except ValueError as e:
        raise ValueError(f"x is too short for a zero-phase order-{order} filter: {e}") from None
