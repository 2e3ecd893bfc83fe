"""One log's Section 2.5 metrics at once: steady value, ripple and step response.

:func:`summarize` applies the thesis's Section 2.5 definitions to one signal of a measured or
simulated log (what ``hydrorig analyze`` prints):

* steady-state value, Eq 2.1: the mean over the steady window;
* RMS ripple, Eq 2.2: the RMS about that mean over the same window;
* rise time (first crossing of the final value), overshoot and percent overshoot (relative to
  the increment), undershoot (final value minus the lowest value after the first peak,
  Figure 3.9), settling time (Section 2.5, Figure 2.8), all from :func:`step_metrics`, with
  the steady value as the final value.

The steady window defaults to the last 25 % of the record after the step (the final-value
window of :mod:`hydrorig.analysis.metrics`).  A record whose increment is not larger than three
RMS ripples has no step to measure: the step metrics are then NaN.  :func:`detect_step` finds
the step time when none is given.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._checks import sample_period, time_series, window_mask
from .metrics import ripple_band, rms_ripple, steady_state, step_metrics

__all__ = ["SignalSummary", "summarize", "detect_step"]


@dataclass(frozen=True)
class SignalSummary:
    """Section 2.5 metrics of one signal (signal units, times in s from the step).

    NaN where a metric is undefined: no step (``has_step`` False), a response that never
    reaches its final value (rise time, undershoot), one still outside the band at the end
    (settling time).
    """

    steady_value: float  #: Eq 2.1 mean over ``steady_window`` (signal units)
    rms_ripple: float  #: Eq 2.2 over ``steady_window`` (signal units)
    rise_time: float  #: s, first crossing of the final value after ``t_step``
    overshoot: float  #: peak minus final value (signal units, sign of the increment)
    percent_overshoot: float  #: % of the increment
    undershoot: float  #: final value minus the lowest value after the first peak (signal units, >= 0)
    undershoot_percent: float  #: the same in % of the increment (Figure 3.9)
    settling_time: float  #: s, last exit from final +/- ``band`` |increment|
    t_step: float  #: s, the step time used
    initial: float  #: Eq 2.1 mean before the step, or the value at the step (signal units)
    steady_window: tuple[float, float]  #: s, half-open window of the steady value and ripple
    band: float  #: settling band used, fraction of |increment| (widened past the ripple)
    has_step: bool  #: |increment| > 3 RMS ripples
    peak: float  #: extreme value after the step in the step's direction (signal units)
    peak_time: float  #: s from the step

    @property
    def increment(self) -> float:
        """Final minus initial value (signal units)."""
        return self.steady_value - self.initial


def detect_step(t, x) -> float:
    """Step time (s) of a record: the last sample at its initial level before it moves.

    The final value is the Eq 2.1 mean of the record's last 25 %; the response first reaches
    10 % of the increment at sample ``i10``.  The samples before ``i10 / 2`` are the candidate
    pre-step record: when a straight line through them drifts by more than twice their scatter
    about it (plus 0.2 % of the increment), the record is already moving at its start and the
    step is the start of the record, ``t[0]``.  Otherwise the initial level is their Eq 2.1 mean
    and the step is the last sample before ``i10`` within ``max(1.1 max|pre - level|, 0.2 %
    |increment|)`` of it (the band the pre-step noise and ripple filled).  Also ``t[0]`` when
    fewer than 3 samples precede ``i10`` or the record has no increment.
    """
    t, x = time_series(t, "x", x, min_len=4)
    n = x.size
    final = float(np.mean(x[int(0.75 * n) :]))

    def first_10(level: float) -> int:
        inc = final - level
        if inc == 0.0:
            return -1
        above = np.nonzero((x - level) / inc >= 0.1)[0]
        return int(above[0]) if above.size else -1

    i10 = first_10(float(x[0]))
    if i10 < 3:
        return float(t[0])
    m = max(2, i10 // 2)
    tp, pre = t[:m], x[:m]
    line = np.polyfit(tp - tp[0], pre, 1)
    resid = pre - np.polyval(line, tp - tp[0])
    drift = abs(line[0]) * float(tp[-1] - tp[0])
    x0 = float(np.mean(pre))
    inc = final - x0
    if inc == 0.0 or drift > 2.0 * float(np.std(resid)) + 2e-3 * abs(inc):
        return float(t[0])
    i10 = first_10(x0)
    if i10 < 3:
        return float(t[0])
    tol = max(1.1 * float(np.max(np.abs(pre - x0))), 2e-3 * abs(inc))
    inside = np.nonzero(np.abs(x[:i10] - x0) <= tol)[0]
    return float(t[int(inside[-1])]) if inside.size else float(t[0])


def summarize(
    t,
    x,
    t_step: float | None = None,
    *,
    steady_window: tuple[float, float] | None = None,
    band: float = 0.02,
    min_step: float = 3.0,
) -> SignalSummary:
    """The Section 2.5 metrics of signal ``x`` (signal units) against time ``t`` (s).

    Parameters
    ----------
    t, x : array_like
        Time (s, strictly increasing) and the signal (its own units; the results are in them).
    t_step : float, optional
        Step time (s); default :func:`detect_step`.
    steady_window : (float, float), optional
        Window ``t0 <= t < t1`` (s) of the steady value (Eq 2.1) and ripple (Eq 2.2); default the
        last 25 % of the record after the step.
    band : float
        Settling band, fraction of |increment| (2 %), widened to three RMS ripples where the
        ripple is larger (:func:`ripple_band`), so that a steady ripple does not count as unsettled.
    min_step : float
        The increment must exceed ``min_step`` RMS ripples for the step metrics to be defined.

    Returns
    -------
    SignalSummary

    Raises
    ------
    ValueError
        Bad arrays (non-finite, non-increasing time), a step time or window outside the record.
    """
    t, x = time_series(t, "x", x, min_len=4)
    ts = detect_step(t, x) if t_step is None else float(t_step)
    if not (t[0] <= ts < t[-1]):
        raise ValueError(f"step time {ts:g} s is outside the record [{t[0]:g}, {t[-1]:g}) s")
    dt = sample_period(t)
    w = steady_window or (ts + 0.75 * (t[-1] - ts), float(t[-1] + dt))
    steady = x[window_mask(t, w[0], w[1], min_len=2)]
    xss, sig = steady_state(steady), rms_ripple(steady)
    i0 = int(np.searchsorted(t, ts - 1e-9 * dt, side="left"))
    if i0 == 0:
        initial = float(x[0])
    else:
        pre = t[:i0] >= ts - 0.25 * (ts - t[0])
        pre[-1] = True
        initial = float(np.mean(x[:i0][pre]))
    inc = xss - initial
    scale = max(abs(xss), abs(initial), 1e-300)
    has_step = bool(abs(inc) > min_step * sig and abs(inc) > 1e-9 * scale)
    nan = float("nan")
    if not has_step:
        return SignalSummary(
            xss,
            sig,
            nan,
            nan,
            nan,
            nan,
            nan,
            nan,
            ts,
            initial,
            (float(w[0]), float(w[1])),
            float(band),
            False,
            nan,
            nan,
        )
    b = ripple_band(band, sig, inc)
    m = step_metrics(t, x, ts, final=xss, initial=initial, band=b)
    us = m.undershoot_percent
    return SignalSummary(
        xss,
        sig,
        m.rise_time,
        m.overshoot,
        m.percent_overshoot,
        us / 100.0 * abs(inc) if np.isfinite(us) else nan,
        us,
        m.settling_time,
        ts,
        initial,
        (float(w[0]), float(w[1])),
        b,
        True,
        m.peak,
        m.peak_time,
    )
