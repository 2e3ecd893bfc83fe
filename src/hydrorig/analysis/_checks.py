"""Input validation shared by the analysis functions (private)."""

from __future__ import annotations

import numpy as np


def as_1d(name: str, x, min_len: int = 1) -> np.ndarray:
    """Return `x` as a finite 1-D float array, or raise ValueError."""
    a = np.asarray(x, dtype=float)
    if a.ndim != 1:
        raise ValueError(f"{name} must be a 1-D array; got shape {a.shape}")
    if a.size < min_len:
        raise ValueError(f"{name} needs at least {min_len} samples; got {a.size}")
    bad = ~np.isfinite(a)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"{name} contains {int(bad.sum())} non-finite value(s) (first at index {i}: "
            f"{a[i]}); only finite numbers are allowed"
        )
    return a


def time_series(t, *named, min_len: int = 2) -> tuple[np.ndarray, ...]:
    """Validate a time vector and signals of the same length.

    `named` alternates names and arrays: ``time_series(t, "x", x, "y", y)``.
    """
    ta = as_1d("t", t, min_len)
    if np.any(np.diff(ta) <= 0):
        i = int(np.argmax(np.diff(ta) <= 0))
        raise ValueError(f"t must be strictly increasing; t[{i}]={ta[i]} >= t[{i + 1}]={ta[i + 1]}")
    out = [ta]
    for name, x in zip(named[::2], named[1::2]):
        xa = as_1d(name, x, min_len)
        if xa.size != ta.size:
            raise ValueError(f"{name} has {xa.size} samples but t has {ta.size}; they must match")
        out.append(xa)
    return tuple(out)


def sample_period(t: np.ndarray) -> float:
    """Median sampling period of `t` (s)."""
    return float(np.median(np.diff(t)))


def window_mask(t: np.ndarray, t0: float, t1: float, min_len: int = 1) -> np.ndarray:
    """Boolean mask of the half-open window t0 <= t < t1 (s).

    The window must lie inside [t[0], t[-1] + dt] (dt the median sampling period:
    the last sample stands for the interval up to t[-1] + dt). Times are compared
    with a tolerance of 1e-6 dt so that windows built by float arithmetic
    (e.g. 2.0 + 0.2) split the samples exactly.
    """
    t0, t1 = float(t0), float(t1)
    if not (np.isfinite(t0) and np.isfinite(t1)) or t1 <= t0:
        raise ValueError(f"window ({t0}, {t1}) s is invalid: need finite t0 < t1")
    dt = sample_period(t)
    tol = 1e-6 * dt
    if t0 < t[0] - tol or t1 > t[-1] + dt + tol:
        raise ValueError(f"window [{t0}, {t1}) s is outside the data; allowed is within [{t[0]}, {t[-1] + dt}] s")
    m = (t >= t0 - tol) & (t < t1 - tol)
    if m.sum() < min_len:
        raise ValueError(f"window [{t0}, {t1}) s holds {int(m.sum())} samples; at least {min_len} needed")
    return m
