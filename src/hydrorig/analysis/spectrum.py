"""Power spectral density (Appendix E) and ripple-peak attribution (Section 5.2.3).

Eq E.3 with the normalisation of docs/conventions.md, PSD: mean removed, the first N = L samples
(N = 4096 at fs = 1 kHz in the thesis), ``P_k = |X_k|^2 / (fs L)`` in (unit)^2/Hz,
two-sided as printed, ``f_k = k fs / N`` for ``k = 0 .. N-1``. Parseval:
``sum(P) * fs / N`` equals the mean square of the mean-removed data.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from ._checks import as_1d

__all__ = [
    "psd_e3",
    "one_sided_view",
    "psd_welch",
    "find_peaks_psd",
    "PeakAttribution",
    "attribute_peaks",
    "SOURCES",
]


def _db(p):
    with np.errstate(divide="ignore"):
        return 10.0 * np.log10(p)


def psd_e3(x, fs: float = 1000.0, n: int = 4096, db: bool = False):
    """Periodogram PSD exactly as Eq E.3 (Appendix E listing: ``fft(x, N)``, ``|Y|^2/(N Fs)``).

    Parameters
    ----------
    x : array_like
        Steady-state samples (signal units), at least `n` of them; the first
        `n` are used (L = N = n), their mean removed.
    fs : float
        Sampling frequency (Hz).
    n : int
        Number of samples and FFT points.
    db : bool
        Return ``10 log10(P)`` in dB/Hz (relative to 1 (unit)^2/Hz).

    Returns
    -------
    f : ndarray
        ``k fs / n``, k = 0 .. n-1 (Hz), two-sided.
    P : ndarray
        PSD, (signal unit)^2/Hz, or dB/Hz if `db`.
    """
    if int(n) != n or n < 2:
        raise ValueError(f"n={n}; allowed is an integer >= 2 (the thesis uses 4096)")
    n = int(n)
    if not fs > 0:
        raise ValueError(f"fs={fs} Hz; must be > 0")
    x = as_1d("x", x)
    if x.size < n:
        raise ValueError(f"x has {x.size} samples; Eq E.3 with N = L = {n} needs at least {n}")
    seg = x[:n] - x[:n].mean()
    p = np.abs(np.fft.fft(seg)) ** 2 / (fs * n)
    f = np.arange(n) * fs / n
    return f, (_db(p) if db else p)


def one_sided_view(f, P):
    """The first N/2 bins (0 .. fs/2 - fs/N) of the frequencies ``f`` [Hz] and the PSD ``P``,
    as the Appendix E listing plots them.

    A view, not a one-sided density: values are not doubled, so Parseval holds
    only for the full two-sided spectrum.
    """
    f, P = np.asarray(f), np.asarray(P)
    if f.shape != P.shape or f.ndim != 1:
        raise ValueError(f"f and P must be 1-D of equal length; got {f.shape} and {P.shape}")
    h = f.size // 2
    return f[:h], P[:h]


def psd_welch(x, fs: float = 1000.0, nperseg: int = 1024, db: bool = False, **kwargs):
    """Welch PSD (option to Eq E.3): ``scipy.signal.welch``, Hann window, mean removed.

    One-sided density ((signal unit)^2/Hz, doubled except DC/Nyquist), so
    ``sum(P) * df`` is the mean square. ``x``: the samples (any unit); ``fs``: the sample
    rate [Hz]; ``nperseg``: samples per segment. Extra keyword arguments go to welch.

    Returns
    -------
    f : ndarray (Hz); P : ndarray ((unit)^2/Hz, or dB/Hz if `db`)
    """
    x = as_1d("x", x)
    if x.size < nperseg:
        raise ValueError(f"x has {x.size} samples; nperseg={nperseg} needs at least that many")
    f, p = signal.welch(x, fs=fs, nperseg=nperseg, detrend="constant", **kwargs)
    return f, (_db(p) if db else p)


def find_peaks_psd(
    f, P, n: int = 6, min_prominence_db: float = 3.0, is_db: bool = False, f_range: tuple[float, float] | None = None
):
    """The `n` strongest spectral peaks, via ``scipy.signal.find_peaks`` on the dB curve.

    Parameters
    ----------
    f, P : array_like
        Frequencies (Hz) and PSD (linear, or dB/Hz if `is_db`). A two-sided
        Eq E.3 spectrum (recognised by its mirror symmetry) is cut at N/2.
    n : int
        Number of peaks to return (the thesis names six, Section 5.2.3).
    min_prominence_db : float
        Minimum prominence of a peak (dB).
    f_range : (float, float), optional
        Only peaks with ``f_range[0] <= f <= f_range[1]`` (Hz). The DC bin is
        never a peak.

    Returns
    -------
    f_peaks, P_peaks : ndarray
        Peak frequencies (Hz) and PSD values (in the input's unit), strongest first.
    """
    f, P = as_1d("f", f, 3), np.asarray(P, dtype=float)
    if P.shape != f.shape:
        raise ValueError(f"f has {f.size} values but P has shape {P.shape}; they must match")
    pdb = P if is_db else _db(P)
    if np.isnan(pdb).any() or np.isposinf(pdb).any():
        raise ValueError("P must be finite and, unless is_db, non-negative")
    if f.size > 3 and np.allclose(P[1:], P[:0:-1], rtol=1e-9, atol=0):
        f, P, pdb = f[: f.size // 2 + 1], P[: f.size // 2 + 1], pdb[: f.size // 2 + 1]
    if not np.isfinite(pdb).any():  # an all-zero PSD (a perfectly settled signal): no peaks
        return np.array([]), np.array([])
    pdb = np.where(np.isneginf(pdb), np.min(pdb[np.isfinite(pdb)]) - 100.0, pdb)
    idx, props = signal.find_peaks(pdb, prominence=min_prominence_db)
    keep = f[idx] > 0
    if f_range is not None:
        keep &= (f[idx] >= f_range[0]) & (f[idx] <= f_range[1])
    idx = idx[keep]
    idx = idx[np.argsort(pdb[idx])[::-1][:n]]
    return f[idx], P[idx]


#: Source names used by `attribute_peaks` (thesis Section 5.2.3, f1..f6).
SOURCES = (
    "motor shaft",
    "pump shaft",
    "motor 2nd harmonic",
    "motor 4th harmonic",
    "piston passing",
    "tachometer commutator",
)


@dataclass(frozen=True)
class PeakAttribution:
    """A spectral peak (Hz), its source (one of `SOURCES` or "unattributed"),
    and the source's expected frequency (Hz; NaN if unattributed)."""

    frequency: float
    source: str
    expected: float


def attribute_peaks(
    peaks_hz,
    pump_speed_rad_s: float = 183.3,
    motor_speed_rad_s: float = 100.0,
    n_pistons: int = 9,
    n_commutator: int = 22,
    tol_hz: float = 1.0,
    rel_tol: float = 0.03,
) -> list[PeakAttribution]:
    """Name each peak's physical source (thesis Section 5.2.3).

    Expected frequencies (Hz), with ``f_m = motor / 2 pi`` and ``f_p = pump / 2 pi``:
    motor shaft f_m (f1 = 16 Hz), pump shaft f_p (f2 = 30 Hz), motor 2nd
    harmonic 2 f_m (f3 = 32 Hz), motor 4th harmonic 4 f_m (f4 = 64 Hz), piston
    passing ``n_pistons f_p`` (f5 = 270 Hz), tachometer commutator
    ``n_commutator f_m`` (f6 = 352 Hz).

    A peak matches a source when within ``tol_hz + rel_tol * f_expected``; the
    relative part absorbs the AC motor's slip under load (the thesis: pump
    rotation 29.8 to 28.8 Hz, against 29.2 Hz for 183.3 rad/s). Among several
    matches the closest (in tolerances) wins; otherwise "unattributed".

    Parameters
    ----------
    peaks_hz : array_like
        Peak frequencies (Hz).
    pump_speed_rad_s, motor_speed_rad_s : float
        Pump and motor shaft speeds (rad/s).

    Returns
    -------
    list of PeakAttribution, in the order of `peaks_hz`.
    """
    peaks = as_1d("peaks_hz", peaks_hz, 0)
    fp, fm = pump_speed_rad_s / (2 * np.pi), motor_speed_rad_s / (2 * np.pi)
    expected = np.array([fm, fp, 2 * fm, 4 * fm, n_pistons * fp, n_commutator * fm])
    tol = tol_hz + rel_tol * expected
    out = []
    for f in peaks:
        score = np.abs(f - expected) / tol
        k = int(np.argmin(score))
        if score[k] <= 1.0:
            out.append(PeakAttribution(float(f), SOURCES[k], float(expected[k])))
        else:
            out.append(PeakAttribution(float(f), "unattributed", np.nan))
    return out
