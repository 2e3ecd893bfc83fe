"""Thesis-style figures of the experiments (PNG, written atomically).

Two kinds, as in the thesis: time histories (Figures 3.7, 4.3, 4.6, 4.10, 4.11, 5.2, 5.3,
5.9, 5.11-5.13) and a metric against the operating pressure with every repeated test as a
marker and the average as a line (Figures 3.8, 3.9, 5.4-5.8, 5.10).  Points where the run
limit-cycled are drawn hollow and labelled, so a number that is not a settled response's is
never shown as if it were.  The published value or range is drawn as a grey line or band
where the thesis states one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np

from ..io import atomic_path
from .figures import _mpl

__all__ = ["save", "metric_panels", "time_panels", "COLORS"]

COLORS = ("#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#16a085", "#7f8c8d", "#2c3e50", "#b7950b")


def save(fig, path: str | Path | None) -> Path | None:
    """Write ``fig`` as PNG atomically and close it."""
    plt = _mpl()
    if path is None:
        plt.close(fig)
        return None
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return Path(path)


def _robust_limits(panel, x_size):
    """y-limits from the settled points (and the published band); limit-cycle values, which can
    be far off (a speed through zero), are clipped to the edges instead of squashing the plot."""
    good, bad = [], []
    for c in panel["curves"]:
        v = np.asarray(c["per_repeat"] if c.get("per_repeat") is not None else c["y"], float)
        v = v.reshape(x_size, -1) if v.size and v.size % max(x_size, 1) == 0 else v.reshape(-1, 1)
        lc = np.asarray(c.get("lc", np.zeros(v.shape[0], bool)), bool)
        if lc.size != v.shape[0]:
            lc = np.zeros(v.shape[0], bool)
        good.extend(v[~lc].ravel().tolist())
        bad.extend(v[lc].ravel().tolist())
    good = np.array([g for g in good if np.isfinite(g)])
    bad = np.array([b for b in bad if np.isfinite(b)])
    pub = panel.get("published")
    extra = [p for p in (pub if isinstance(pub, tuple) else (pub,)) if p is not None]
    if bad.size:                                   # robust span of the cycling values (Tukey fences)
        q1, q3 = np.percentile(bad, [25, 75])
        b_lo, b_hi = max(float(bad.min()), q1 - 1.5 * (q3 - q1)), min(float(bad.max()), q3 + 1.5 * (q3 - q1))
    if good.size:
        lo, hi = float(np.min(np.r_[good, extra])), float(np.max(np.r_[good, extra]))
        if bad.size:
            lo, hi = min(lo, b_lo), max(hi, b_hi)
    elif panel.get("fallback_ylim"):
        return panel["fallback_ylim"]
    elif bad.size:
        lo, hi = min([b_lo] + extra), max([b_hi] + extra)
    else:
        return None
    if hi <= lo:
        lo, hi = lo - 1.0, hi + 1.0
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


def metric_panels(path, x, panels: Sequence[dict], *, xlabel: str, title: str, ncols: int = 1):
    """Metric-vs-operating-point panels.

    Each panel: ``{"ylabel": str, "curves": [{"label", "per_repeat" (points x repeats) or "y",
    "lc" (bool per point), "color", "marker", "ls"}], "published": (lo, hi) or value or None,
    "published_label": str}``.  Every repeated test is a marker, the average a line; points
    where the run limit-cycled are hollow (and clipped to the plot's edge if far off).
    """
    plt = _mpl()
    n = len(panels)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(6.5 if ncols == 1 else 9.0, 2.6 * nrows + 0.6), squeeze=False)
    x = np.asarray(x, float)
    for k, panel in enumerate(panels):
        ax = axes[k // ncols][k % ncols]
        lim = panel.get("ylim") or _robust_limits(panel, x.size)
        clip = (lambda v: np.clip(v, *lim)) if lim else (lambda v: v)
        pub = panel.get("published")
        if pub is not None:
            if isinstance(pub, tuple):
                lo, hi = pub
                top = hi if hi is not None else (lim[1] if lim else lo * 2)
                ax.axhspan(lo if lo is not None else (lim[0] if lim else 0.0), top,
                           color="0.85", zorder=0, label=panel.get("published_label", "thesis"))
            else:
                ax.axhline(pub, color="0.55", lw=1.5, ls="--", zorder=0, label=panel.get("published_label", "thesis"))
        any_lc = False
        for j, c in enumerate(panel["curves"]):
            col = c.get("color", COLORS[j % len(COLORS)])
            mk = c.get("marker", "o")
            lc = np.asarray(c.get("lc", np.zeros(x.size, bool)), bool)
            if lc.size != x.size:
                lc = np.zeros(x.size, bool)
            any_lc |= bool(lc.any())
            if c.get("per_repeat") is not None:
                pr = np.asarray(c["per_repeat"], float).reshape(x.size, -1)
                for r in range(pr.shape[1]):
                    ax.plot(x[~lc], clip(pr[~lc, r]), mk, ms=3.5, color=col, alpha=0.55, ls="none")
                    if lc.any():
                        ax.plot(x[lc], clip(pr[lc, r]), mk, ms=4.5, mfc="none", color=col, alpha=0.8, ls="none")
                with np.errstate(all="ignore"):
                    cnt = np.sum(np.isfinite(pr), axis=1)
                    y = np.where(cnt > 0, np.nansum(pr, axis=1) / np.maximum(cnt, 1), np.nan)
                ax.plot(x, clip(y), c.get("ls", "-"), color=col, label=c.get("label", ""))
            else:
                y = np.asarray(c["y"], float)
                ax.plot(x[~lc], clip(y[~lc]), mk, ms=3.5, color=col, ls="none")
                if lc.any():
                    ax.plot(x[lc], clip(y[lc]), mk, ms=5, mfc="none", color=col, ls="none")
                ax.plot(x, clip(y), c.get("ls", "-"), color=col, label=c.get("label", ""))
        if any_lc:
            ax.plot([], [], "o", mfc="none", color="0.3", ls="none", label="limit cycle (hollow; clipped)")
        if lim:
            ax.set_ylim(*lim)
        ax.set_ylabel(panel["ylabel"])
        if k // ncols == nrows - 1 or n - k <= ncols:
            ax.set_xlabel(xlabel)
        if panel.get("legend", True):
            ax.legend(fontsize=7, loc=panel.get("legend_loc", "best"))
        if panel.get("title"):
            ax.set_title(panel["title"], fontsize=9)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def time_panels(path, panels: Sequence[dict], *, title: str, xlabel: str = "time (s)", ncols: int = 1,
                sharex: bool = True, width: float | None = None, height: float = 2.3):
    """Time-history panels.  Each: ``{"ylabel", "lines": [{"t", "y", "label", "color", "ls", "lw"}],
    "xlim", "ylim", "title", "legend"}``."""
    plt = _mpl()
    n = len(panels)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(width or (6.5 if ncols == 1 else 9.0), height * nrows + 0.6),
                             squeeze=False, sharex=sharex)
    for k, panel in enumerate(panels):
        ax = axes[k // ncols][k % ncols]
        for j, ln in enumerate(panel["lines"]):
            ax.plot(ln["t"], ln["y"], ln.get("ls", "-"), color=ln.get("color", COLORS[j % len(COLORS)]),
                    lw=ln.get("lw", 1.0), label=ln.get("label", ""), alpha=ln.get("alpha", 1.0))
        if panel.get("xlim"):
            ax.set_xlim(*panel["xlim"])
        if panel.get("ylim"):
            ax.set_ylim(*panel["ylim"])
        ax.set_ylabel(panel.get("ylabel", ""))
        if panel.get("xlabel") or k // ncols == nrows - 1:
            ax.set_xlabel(panel.get("xlabel", xlabel))
        if panel.get("title"):
            ax.set_title(panel["title"], fontsize=9)
        if panel.get("legend", True) and any(ln.get("label") for ln in panel["lines"]):
            ax.legend(fontsize=7, loc=panel.get("legend_loc", "best"))
        for txt in panel.get("texts", ()):
            ax.text(*txt[:2], txt[2], transform=ax.transAxes, fontsize=7, va="top")
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, path)
