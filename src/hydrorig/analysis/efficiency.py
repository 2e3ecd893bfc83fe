"""Relative efficiency of the bypass flow control, Eqs 2.3-2.5 (Sections 2.5, 5.2.2).

Convention (docs/conventions.md, efficiency): the headline value is the
mean over samples of omega_bypass(t) / omega_no_bypass(t) (Section 5.2.2's
procedure), runs paired by seed, then Eq 2.5 over repeats; the ratio of means
(Eq 2.4 read literally) alongside; the flow-based Eq 2.3 from simulated flows.
Windows are half-open, ``t0 <= t < t1`` (s), so that the transient and steady
windows split the whole one exactly. Results are fractions (1.0 = 100 %).
"""

from __future__ import annotations

import numpy as np

from ._checks import as_1d, time_series, window_mask

__all__ = [
    "relative_efficiency_pointwise",
    "relative_efficiency_ratio_of_means",
    "relative_efficiency_flow",
    "average_over_repeats",
    "efficiency_windows",
]


def _pair(t, a_name, a, b_name, b, t0, t1):
    t, a, b = time_series(t, a_name, a, b_name, b, min_len=1)
    m = window_mask(t, t0, t1)
    return t[m], a[m], b[m]


def relative_efficiency_pointwise(t, w_bypass, w_none, t0: float, t1: float) -> float:
    """Relative efficiency as the mean of pointwise ratios (Section 5.2.2, steps 1-2).

    Parameters
    ----------
    t : array_like
        Common sample times of the paired runs (s).
    w_bypass, w_none : array_like
        Motor speed with and without bypass control (rad/s), same conditions.
    t0, t1 : float
        Window ``t0 <= t < t1`` (s), e.g. from `efficiency_windows`.

    Returns
    -------
    float
        ``mean_i( w_bypass(i) / w_none(i) )`` over the window (fraction).
    """
    tw, a, b = _pair(t, "w_bypass", w_bypass, "w_none", w_none, t0, t1)
    if np.any(b == 0):
        raise ValueError(
            f"w_none is zero at t={tw[np.argmax(b == 0)]} s inside the window, so the pointwise "
            "ratio is undefined; start the window later or use the ratio of means"
        )
    return float(np.mean(a / b))


def relative_efficiency_ratio_of_means(t, w_bypass, w_none, t0: float, t1: float) -> float:
    """Eq 2.4 read literally: ``mean(w_bypass) / mean(w_none)`` over ``t0 <= t < t1``.

    Speeds in rad/s; returns a fraction.
    """
    _, a, b = _pair(t, "w_bypass", w_bypass, "w_none", w_none, t0, t1)
    if b.mean() == 0:
        raise ValueError("mean of w_none over the window is zero; Eq 2.4 is undefined")
    return float(a.mean() / b.mean())


def relative_efficiency_flow(t, q_motor, q_pump, t0: float, t1: float) -> float:
    """Eq 2.3: ``eta = mean(Q_m) / mean(Q_p)`` over ``t0 <= t < t1``.

    ``q_motor``, ``q_pump``: the motor's and the pump's flows in m^3/s (any common unit) at
    the times ``t`` [s]; returns a fraction.
    """
    _, a, b = _pair(t, "q_motor", q_motor, "q_pump", q_pump, t0, t1)
    if b.mean() == 0:
        raise ValueError("mean of q_pump over the window is zero; Eq 2.3 is undefined")
    return float(a.mean() / b.mean())


def average_over_repeats(values) -> float:
    """Eq 2.5: ``(eta_1 + ... + eta_n) / n`` over repeated tests (``values``: the fractions)."""
    return float(np.mean(as_1d("values", values)))


def efficiency_windows(t_step: float, transient: float = 0.2, total: float = 2.0) -> dict[str, tuple[float, float]]:
    """The thesis's efficiency windows (Section 5.2.2), in s.

    ``transient``: (t_step, t_step + 0.2); ``steady``: (t_step + 0.2, t_step + 2.0);
    ``whole``: (t_step, t_step + 2.0) (the thesis: step at 2000 ms, 2000-4000 ms).
    ``transient`` and ``total`` [s] are the lengths of the first window and of the whole.
    """
    if not 0 < transient < total:
        raise ValueError(f"need 0 < transient ({transient} s) < total ({total} s)")
    ts = float(t_step)
    return {"transient": (ts, ts + transient), "steady": (ts + transient, ts + total), "whole": (ts, ts + total)}
