"""Is an oscillation decaying, growing or sustained?  (The critical-gain test of Section 3.1.2.)

Built on the analysis toolkit (``has_limit_cycle``, ``zero_crossing_frequency``,
``psd_welch``/``find_peaks_psd``); nothing here re-implements them.

Classification of a window ``t0 <= t < t1`` of a signal (a swashplate angle, a motor speed):

- ``none``: the oscillation amplitude (sine-equivalent, last third of the window) is below
  ``floor``: the loop settled, or friction stopped it;
- ``sustained``: ``has_limit_cycle`` says so: amplitude neither decaying nor growing by more
  than ``decay_tol`` between the first and last thirds, at least ``min_cycles`` periods,
  periodic (autocorrelation at one period);
- ``growing`` / ``decaying``: otherwise, by the sign of the amplitude change (last third
  over first third above or below 1).

For the bisection a gain is *unstable* when its run is ``sustained`` or ``growing``.  Near the
critical gain a linear loop decays or grows slowly, so the classification is only as sharp
as the window is long: ``decay_tol`` of 0.25 over a 2.5 s window at 25 Hz is a growth rate of
about 0.4 % per cycle, well inside a 1 % gain tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis import find_peaks_psd, has_limit_cycle, psd_welch, zero_crossing_frequency

__all__ = ["Oscillation", "classify_oscillation", "bisect_critical_gain", "KINDS"]

KINDS = ("none", "decaying", "sustained", "growing")


@dataclass(frozen=True)
class Oscillation:
    """kind (one of KINDS), amplitude (last third, signal units), frequency [Hz] (zero
    crossings), psd_peak_hz (strongest Welch peak, a cross-check), decay_ratio (last third
    over first third amplitude)."""

    kind: str
    amplitude: float
    frequency: float
    decay_ratio: float
    psd_peak_hz: float = math.nan
    periodicity: float = math.nan

    @property
    def unstable(self) -> bool:
        """True for a sustained or growing oscillation (the loop is at or past critical)."""
        return self.kind in ("sustained", "growing")


def classify_oscillation(
    t,
    x,
    t0: float,
    t1: float,
    *,
    floor: float = 1e-3,
    decay_tol: float = 0.25,
    min_cycles: float = 3.0,
    min_periodicity: float = 0.5,
) -> Oscillation:
    """Classify the oscillation of ``x`` in ``t0 <= t < t1`` (see module docstring).

    ``floor`` is an absolute amplitude in the signal's unit (e.g. 1e-3 deg): below it there is
    no oscillation to speak of.

    ``t`` [s], ``x`` (any unit); ``decay_tol``: the relative decay of the peaks over the window that
    still counts as sustained; ``min_cycles``: the fewest cycles a limit cycle needs;
    ``min_periodicity``: the least regularity (0-1) of its period.
    """
    t = np.asarray(t, float)
    x = np.asarray(x, float)
    if not np.all(np.isfinite(x)):
        return Oscillation("growing", math.inf, math.nan, math.inf)
    lc = has_limit_cycle(
        t, x, t0, t1, min_amplitude=floor, decay_tol=decay_tol, min_cycles=min_cycles, min_periodicity=min_periodicity
    )
    m = (t >= t0) & (t < t1)
    freq = lc.frequency
    if not math.isfinite(freq) and m.sum() > 12:
        freq = zero_crossing_frequency(t[m], x[m])
    peak = math.nan
    if m.sum() >= 256 and lc.amplitude > floor:
        fs = 1.0 / float(np.median(np.diff(t[m])))
        nper = int(2 ** math.floor(math.log2(min(m.sum(), 2048))))
        f, p = psd_welch(x[m], fs=fs, nperseg=nper)
        try:
            fp, _ = find_peaks_psd(f, p, n=1, min_prominence_db=3.0)
            peak = float(fp[0]) if fp.size else math.nan
        except ValueError:
            peak = math.nan
    ratio = lc.decay_ratio
    if not (lc.amplitude > floor):
        kind = "none"
    elif lc.flag:
        kind = "sustained"
    elif math.isfinite(ratio) and ratio > 1.0:
        kind = "growing"
    else:
        kind = "decaying"
    return Oscillation(kind, float(lc.amplitude), float(freq), float(ratio), peak, float(lc.periodicity))


def bisect_critical_gain(
    run, guess: float, *, rtol: float, max_runs: int, k_max_factor: float = 64.0, raise_if_always_unstable: bool = True
):
    """Bracket then bisect the gain at which ``run(k) -> Oscillation`` turns unstable.

    Starts from ``[0.8, 1.25] x guess``, halves the lower end while it oscillates and grows the
    upper end by 1.6 while it does not (up to ``k_max_factor`` x guess or ``max_runs`` runs),
    then bisects until ``(hi - lo)/hi <= rtol``.  Returns ``(lo, hi, test)`` with ``test`` the
    cached ``run``; ``hi`` is nan when no gain in range oscillates.  Shared by the swashplate
    (tuning.simulation) and bypass (tuning.bypass) critical-gain searches.
    """
    cache: dict[float, Oscillation] = {}

    def test(k: float) -> Oscillation:
        if k not in cache:
            cache[k] = run(k)
        return cache[k]

    lo, hi = 0.8 * guess, 1.25 * guess
    while test(lo).unstable:
        hi, lo = lo, 0.5 * lo
        if lo < guess / k_max_factor:
            if raise_if_always_unstable:
                raise RuntimeError(f"the loop oscillates at every gain down to {lo:.3g} (SI): open-loop unstable?")
            break
    while not test(hi).unstable:
        lo, hi = hi, 1.6 * hi
        if hi > k_max_factor * guess or len(cache) >= max_runs:
            return lo, math.nan, test
    while (hi - lo) / hi > rtol and len(cache) < max_runs:
        mid = 0.5 * (lo + hi)
        if test(mid).unstable:
            hi = mid
        else:
            lo = mid
    return lo, hi, test
