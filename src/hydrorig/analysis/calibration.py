"""Transducer calibration curves (thesis Appendix A).

Appendix A gives each transducer a straight best-fit line (the "calibration
equation") and the scatter of the error about it (e.g. +/- 0.015 V for the DAQ
input, A.1.1); the flow meter follows the square root of Eq A.1 (A.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from ._checks import as_1d

__all__ = ["LinearFit", "linear_fit", "FlowmeterFit", "flowmeter_flow", "flowmeter_sqrt_fit"]


def _xy(x, y, min_len=3):
    x, y = as_1d("x", x, min_len), as_1d("y", y, min_len)
    if x.size != y.size:
        raise ValueError(f"x has {x.size} values but y has {y.size}; they must match")
    return x, y


@dataclass(frozen=True)
class LinearFit:
    """Calibration line ``y = slope x + intercept`` (Appendix A "best fit").

    r2: coefficient of determination; max_abs_error: the largest |residual|,
    the thesis's "+/- error" scatter (y units); std_error: residual standard
    deviation with n - 2 degrees of freedom. `band(x)` gives the 95 %
    prediction half-width at x.
    """

    slope: float
    intercept: float
    r2: float
    max_abs_error: float
    std_error: float
    n: int
    x_mean: float
    sxx: float

    def predict(self, x):
        """``slope x + intercept``."""
        return self.slope * np.asarray(x, dtype=float) + self.intercept

    __call__ = predict

    def band(self, x, level: float = 0.95):
        """Prediction half-width at x: ``t s sqrt(1 + 1/n + (x - xbar)^2 / Sxx)`` (y units)."""
        tq = stats.t.ppf(0.5 + level / 2, self.n - 2)
        x = np.asarray(x, dtype=float)
        return tq * self.std_error * np.sqrt(1 + 1 / self.n + (x - self.x_mean) ** 2 / self.sxx)


def linear_fit(x, y) -> LinearFit:
    """Least-squares calibration line through (x, y) (Appendix A.1-A.7).

    Parameters
    ----------
    x, y : array_like
        Reference input and transducer output (e.g. pressure in Pa and volts),
        at least 3 points, x not all equal.

    Returns
    -------
    LinearFit
    """
    x, y = _xy(x, y)
    xm = x.mean()
    sxx = float(np.sum((x - xm) ** 2))
    if sxx == 0:
        raise ValueError("x values are all equal; a calibration line needs at least two distinct x")
    slope = float(np.sum((x - xm) * (y - y.mean())) / sxx)
    intercept = float(y.mean() - slope * xm)
    res = y - (slope * x + intercept)
    syy = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / syy if syy > 0 else 1.0
    return LinearFit(
        slope,
        intercept,
        r2,
        float(np.max(np.abs(res))),
        float(np.sqrt(np.sum(res**2) / (x.size - 2))),
        int(x.size),
        float(xm),
        sxx,
    )


def flowmeter_flow(v, v_fs: float, q_fs: float):
    """Flow meter output to flow, Eq A.1: ``Q_i = sqrt(V_i / V_fs) Q_fs``.

    Parameters
    ----------
    v : array_like
        Instantaneous output voltage V_i (V).
    v_fs, q_fs : float
        Full-scale voltage (V) and full-scale flow (m^3/s).

    Returns
    -------
    ndarray or float
        Flow (m^3/s). Negative voltages (offset noise about zero flow) give
        ``-sqrt(|V_i| / V_fs) Q_fs``, so the noise stays zero-mean.
    """
    if not v_fs > 0:
        raise ValueError(f"v_fs={v_fs} V; must be > 0")
    v = np.asarray(v, dtype=float)
    return np.sign(v) * np.sqrt(np.abs(v) / v_fs) * q_fs


@dataclass(frozen=True)
class FlowmeterFit:
    """Fitted Eq A.1 ``Q = sqrt(V / v_fs) q_fs``; call it with volts to get m^3/s.

    r2 and max_abs_error (m^3/s) describe the flow residuals (Appendix A.5:
    +/- 0.15 GPM scatter).
    """

    q_fs: float
    v_fs: float
    r2: float
    max_abs_error: float

    def __call__(self, v):
        return flowmeter_flow(v, self.v_fs, self.q_fs)

    predict = __call__


def flowmeter_sqrt_fit(v, q, v_fs: float) -> FlowmeterFit:
    """Fit the full-scale flow q_fs of Eq A.1 to calibration points (Appendix A.5).

    Least squares of ``Q = k sqrt(V)`` through the origin, ``k = q_fs / sqrt(v_fs)``
    (only k is identifiable, so the meter's full-scale voltage is given).

    Parameters
    ----------
    v : array_like
        Flow meter output before the square-root amplifier (V), >= 0.
    q : array_like
        Reference flow (m^3/s), e.g. piston area times velocity of the
        calibration cylinder.
    v_fs : float
        Full-scale voltage (V).

    Returns
    -------
    FlowmeterFit
    """
    v, q = _xy(v, q, 2)
    if np.any(v < 0):
        raise ValueError("v must be >= 0 for the square-root fit of Eq A.1")
    if not v_fs > 0:
        raise ValueError(f"v_fs={v_fs} V; must be > 0")
    if np.sum(v) == 0:
        raise ValueError("all voltages are zero; Eq A.1 cannot be fitted")
    s = np.sqrt(v)
    k = float(np.sum(s * q) / np.sum(v))
    res = q - k * s
    sqq = float(np.sum((q - q.mean()) ** 2))
    r2 = 1.0 - float(np.sum(res**2)) / sqq if sqq > 0 else 1.0
    return FlowmeterFit(k * np.sqrt(v_fs), float(v_fs), r2, float(np.max(np.abs(res))))
