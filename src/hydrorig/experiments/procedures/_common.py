"""Helpers shared by the procedures: signals in display units, step metrics with the
experiment's windows, limit-cycle flags, aggregation over repeats."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.signal import medfilt

from ...analysis import has_limit_cycle, lowpass, ripple_band, rms_ripple
from ...analysis._checks import sample_period
from ...analysis.registry import step_values, value_as
from ...engine import COLUMNS
from ..context import column_unit, to_display
from ..spec import Field

NAN = math.nan


def column_field(required: bool = False, default: str | None = None, doc: str = "") -> Field:
    return Field("choice", choices=tuple(COLUMNS), required=required, default=default, doc=doc)


def signal(r, column: str, unit: str = "", filter_hz: float = 0.0) -> np.ndarray:
    """Result column in a display unit, optionally zero-phase low-passed (the thesis: 250 Hz)."""
    x = np.asarray(to_display(r[column], column, unit), float)
    if filter_hz and filter_hz > 0:
        fs = r.scenario.control_rate
        if filter_hz < fs / 2:
            x = lowpass(x, fs, filter_hz)
    return x


def command_in(column: str, unit: str, value_si: float) -> float:
    """A command value (SI: rad, rad/s, m^3/s) in the display unit of ``column``."""
    v = value_si * 180.0 / math.pi if column_unit(column) == "deg" else value_si
    return float(to_display(np.array([v]), column, unit)[0])


def window_mean(t, x, w) -> float:
    m = (t >= w[0]) & (t < w[1] + 1e-9)
    return float(np.mean(x[m])) if m.any() else NAN


# the step metrics of a run in metrics.csv: registry names or their aliases (analysis.registry.ALIASES)
STEP_NAMES = (
    "rise_time_ms",
    "rise_time_10_90_ms",
    "percent_overshoot",
    "undershoot_percent",
    "settling_time_ms",
    "peak",
    "peak_time_ms",
)


def step_measure(r, sc, cfg: dict[str, Any]) -> dict[str, Any]:
    """Section 2.5 metrics of one step response, per the experiment's ``[measure]`` keys, by the
    metric registry's definitions (:mod:`hydrorig.analysis.registry`) on the measured signal.

    cfg: signal, unit, filter_hz, step_at, initial ("command"|"window"), initial_window,
    final ("command"|"window"), final_window, band, band_ripple_factor, despike_s, steady_window, lc_signal, lc_window,
    lc_min_amplitude, reached_fraction.  Times in the result: ms; percentages: %.
    """
    t = r.t
    col, unit = cfg["signal"], cfg.get("unit", "")
    x = signal(r, col, unit, cfg.get("filter_hz", 0.0))
    ts = cfg["step_at"]
    if cfg.get("initial", "window") == "command":
        x0 = command_in(col, unit, sc.command_values[0])
    else:
        w = cfg.get("initial_window") or (max(t[0], ts - 0.2), ts)
        x0 = window_mean(t, x, w)
    if cfg.get("final", "window") == "command":
        x1 = command_in(col, unit, sc.command_values[-1])
    else:
        w = cfg.get("final_window") or (ts + 0.75 * (t[-1] - ts), t[-1] + 1e-3)
        x1 = window_mean(t, x, w)
    out: dict[str, Any] = {"initial": x0, "final": x1}
    sw = cfg.get("steady_window")
    ripple = NAN
    if sw:
        m_ = (t >= sw[0]) & (t < sw[1] + 1e-9)
        out["steady_mean"] = float(np.mean(x[m_])) if m_.any() else NAN
        ripple = out["rms_ripple"] = rms_ripple(x[m_]) if m_.sum() > 1 else NAN
    band = cfg.get("band", 0.02)
    if cfg.get("band_ripple_factor", 0.0) > 0 and sw:
        # the band widened to clear the steady ripple (analysis.ripple_band, Section 5.2.1)
        band = ripple_band(band, ripple, x1 - x0, cfg["band_ripple_factor"])
    out["settling_band"] = band
    try:
        # the registry's step metrics (Section 2.5), under the metrics.csv names (registry.ALIASES)
        m = step_values(t, x, ts, final=x1, initial=x0, band=band)
        out.update({k: value_as(k, m) for k in STEP_NAMES})
        k = int(round(cfg.get("despike_s", 0.0) / sample_period(t))) if cfg.get("despike_s", 0.0) > 0 else 0
        if k >= 2:
            # isolated single-sample spurts (the tachometer's PWM spurts, Section 5.2.3) are not
            # motion: the band test runs on a running median of k samples (odd)
            xs = medfilt(x, k + 1 - k % 2)
            out["settling_time_ms"] = value_as(
                "settling_time_ms", step_values(t, xs, ts, final=x1, initial=x0, band=band)
            )
        rr = (x[t >= ts - 1e-9] - x0) / (x1 - x0)
        tt = t[t >= ts - 1e-9]
        above = np.nonzero(rr >= 1.0)[0]
        if above.size:
            back = np.nonzero(rr[above[0] :] < 1.0)[0]
            out["overshoot_duration_ms"] = ((tt[above[0] + back[0]] if back.size else tt[-1]) - tt[above[0]]) * 1e3
        else:
            out["overshoot_duration_ms"] = NAN
    except ValueError:
        out.update(
            rise_time_ms=NAN,
            rise_time_10_90_ms=NAN,
            percent_overshoot=NAN,
            undershoot_percent=NAN,
            settling_time_ms=NAN,
            peak=NAN,
            peak_time_ms=NAN,
            overshoot_duration_ms=NAN,
        )
    post = x[t >= ts]
    out["max_value"] = float(np.max(post)) if post.size else NAN
    frac = cfg.get("reached_fraction", 0.98)
    out["reached"] = (
        bool(np.isfinite(x1) and post.size and (np.max(post) - x0) >= frac * (x1 - x0)) if x1 > x0 else True
    )
    lw = cfg.get("lc_window")
    if lw:
        lcol = cfg.get("lc_signal") or col
        y = signal(r, lcol, unit if lcol == col else "")
        kw = {}
        if cfg.get("lc_min_amplitude") is not None:
            kw["min_amplitude"] = cfg["lc_min_amplitude"]
        flag, lc = unsettled(t, y, lw[0], min(lw[1], t[-1]), **kw)
        out.update(limit_cycle=flag, lc_frequency_Hz=lc.frequency if flag else NAN, lc_amplitude=lc.amplitude)
    return out


def stop_fraction(r, pset, t0: float = 0.0, tol_deg: float = 1e-3) -> float:
    """The fraction of the samples from ``t0`` on with the swashplate at one of its hard stops
    (``swashplate.min_angle``, ``max_angle``; the stops are inelastic, so contact is exact)."""
    th = np.asarray(r["swash_deg"], float)
    m = np.asarray(r.t) >= t0 - 1e-9
    if not m.any():
        return NAN
    lo, hi = math.degrees(pset["swashplate.min_angle"]), math.degrees(pset["swashplate.max_angle"])
    at = (th[m] <= lo + tol_deg) | (th[m] >= hi - tol_deg)
    return float(np.mean(at))


def unsettled(t, y, t0: float, t1: float, min_amplitude: float | None = None):
    """(flag, LimitCycle): a sustained oscillation in ``[t0, t1)``.

    ``analysis.has_limit_cycle`` (periodic, neither decaying nor growing, amplitude >= 5 % of
    the mean or ``min_amplitude``), or an oscillation at least twice that threshold in the
    window's last third whatever its regularity (a chaotic swing between the stops is no
    settled response either).
    """
    kw = {} if min_amplitude is None else {"min_amplitude": min_amplitude}
    lc = has_limit_cycle(t, y, t0, t1, **kw)
    m = (t >= t0) & (t < t1)
    thr = min_amplitude if min_amplitude is not None else 0.05 * abs(float(np.mean(y[m]))) if m.any() else np.inf
    return bool(lc.flag or (np.isfinite(lc.amplitude) and lc.amplitude >= 2.0 * thr)), lc


def failed_measure(keys) -> dict[str, Any]:
    return {k: NAN for k in keys}


def aggregate(values: np.ndarray) -> np.ndarray:
    """Mean over repeats (axis 1), nan where no repeat has a value."""
    v = np.asarray(values, float)
    if v.ndim == 1:
        return v
    with np.errstate(all="ignore"):
        cnt = np.sum(np.isfinite(v), axis=1)
        s = np.nansum(v, axis=1)
        return np.where(cnt > 0, s / np.maximum(cnt, 1), np.nan)


def fmt_point(exp, i: int) -> str:
    return exp.points_raw[i] if exp.points_raw else ""


def tag(*parts: Any) -> str:
    """A file-name-safe run tag."""
    s = "_".join(str(p) for p in parts if p not in (None, ""))
    return "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in s.replace(" ", ""))
