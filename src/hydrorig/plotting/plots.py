"""Thesis-style figures of the experiments (palette PNG, written atomically).

Two kinds, as in the thesis: time histories (Figures 3.7, 4.3, 4.6, 4.10, 4.11, 5.2, 5.3,
5.9, 5.11-5.13) and a metric against the operating pressure with every repeated test as a
marker and the average as a line (Figures 3.8, 3.9, 5.4-5.8, 5.10).  Points where the run
limit-cycled are drawn hollow and labelled, so a number that is not a settled response's is
never shown as if it were.  The thesis's published values are drawn in grey from
``data/claims.csv`` (:mod:`hydrorig.plotting.published`: bands, dashed lines, diamonds, event
lines, notes); each PNG carries its caption (``Description``) and the claims it draws
(``hydrorig.published``) as text metadata, which the report reads.
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..io import atomic_path
from . import published as pub
from .backend import pyplot

__all__ = [
    "save",
    "metric_panels",
    "time_panels",
    "COLORS",
    "PALETTE_COLORS",
    "read_meta",
    "wrap_title",
    "place_legend",
]

COLORS = ("#1f4e9c", "#c0392b", "#2e8b57", "#8e44ad", "#d35400", "#16a085", "#7f8c8d", "#2c3e50", "#b7950b")
#: colours of the palette PNG (adaptive); line plots need few, and 128 keeps every curve's hue
PALETTE_COLORS = 128


def wrap_title(text: str, width: int = 78) -> str:
    """A suptitle broken into lines that fit the figure (no title is clipped)."""
    return "\n".join(textwrap.wrap(text, width, break_on_hyphens=False)) if len(text) > width else text


def place_legend(ax, where: str = "best", **kw) -> None:
    """A legend inside (``where`` a matplotlib location) or outside to the right (``'outside'``)."""
    h, lab = ax.get_legend_handles_labels()
    if not h:
        return
    if where == "outside":
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)
    elif where == "below":
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=min(4, len(h)), **kw)
    else:
        ax.legend(fontsize=7, loc=where, **kw)


def save(fig, path: str | Path | None, *, caption: str = "") -> Path | None:
    """Write ``fig`` as a palette PNG atomically and close it.

    The image is rendered by matplotlib, then reduced to an adaptive palette of
    :data:`PALETTE_COLORS` colours (about a third of the RGBA file's size).  Text metadata:
    ``Title`` (the suptitle), ``Description`` (``caption``: what the figure shows) and
    ``hydrorig.published`` (the claims it draws, :func:`hydrorig.plotting.published.draw`).
    Returns ``path``; with ``path`` None the figure is only closed (and None returned).
    """
    # lazy: Pillow (with matplotlib) only when a figure is written; import hydrorig does not pay
    from PIL import Image
    from PIL.PngImagePlugin import PngInfo

    plt = pyplot()
    if path is None:
        plt.close(fig)
        return None

    title = fig._suptitle.get_text() if getattr(fig, "_suptitle", None) is not None else ""
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    drawn = pub.registered(fig)
    plt.close(fig)
    buf.seek(0)
    img = (
        Image.open(buf)
        .convert("RGB")
        .convert("P", palette=Image.Palette.ADAPTIVE, colors=PALETTE_COLORS, dither=Image.Dither.NONE)
    )
    info = PngInfo()
    info.add_text("Title", " ".join(title.split()))
    info.add_text("Description", " ".join(caption.split()))
    info.add_text(pub.META_KEY, pub.encode(drawn))
    info.add_text("Software", "hydrorig")
    with atomic_path(path) as tmp:
        img.save(tmp, format="PNG", optimize=True, pnginfo=info)
    return Path(path)


def read_meta(path: str | Path) -> dict:
    """(title, description, published) of the figure at ``path`` written by :func:`save`."""
    from PIL import Image

    with Image.open(path) as im:
        text = dict(getattr(im, "text", {}) or {})
    return {
        "title": text.get("Title", ""),
        "description": text.get("Description", ""),
        "published": pub.decode(text.get(pub.META_KEY)),
    }


def _robust_limits(panel, x_size):
    """y-limits from the settled points (and the published values); limit-cycle values, which can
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
    extra = [y for ov in panel.get("overlays", ()) for y in ov.yvalues()]
    if bad.size:  # robust span of the cycling values (Tukey fences)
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
    elif extra:
        lo, hi = min(extra), max(extra)
    else:
        return None
    if hi <= lo:
        lo, hi = lo - 1.0, hi + 1.0
    pad = 0.08 * (hi - lo)
    return lo - pad, hi + pad


def _overlays(ax, panel) -> None:
    notes: list[str] = []
    for ov in panel.get("overlays", ()):
        pub.draw(ax, ov, notes)
    pub.write_notes(ax, notes, panel.get("notes_loc", "lower right"))


def metric_panels(
    path, x, panels: Sequence[dict], *, xlabel: str, title: str, ncols: int = 1, caption: str = "", sharey: bool = False
):
    """Metric-vs-operating-point panels.

    Each panel: ``{"ylabel": str, "curves": [{"label", "per_repeat" (points x repeats) or "y",
    "lc" (bool per point), "color", "marker" (None: a line only), "ls"}], "overlays": [published
    values, :mod:`hydrorig.plotting.published`], "legend": bool, "legend_loc": a location or
    'outside', "title", "ylim", "fallback_ylim"}``.  Every repeated test is a marker, the
    average a line; points where the run limit-cycled are hollow (and clipped to the plot's
    edge if far off).  ``x``: the operating points (display unit), labelled ``xlabel``; the
    panels in ``ncols`` columns (``sharey``: one y range); ``title`` above, ``caption`` in the
    file's metadata; written to ``path`` by :func:`save`.
    """
    plt = pyplot()
    n = len(panels)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows, ncols, figsize=(7.0 if ncols == 1 else 9.5, 2.7 * nrows + 0.8), squeeze=False, layout="constrained"
    )
    x = np.asarray(x, float)
    lims = [panel.get("ylim") or _robust_limits(panel, x.size) for panel in panels]
    if sharey and any(lims):
        lo = min(lm[0] for lm in lims if lm)
        hi = max(lm[1] for lm in lims if lm)
        lims = [(lo, hi)] * n
    for k, panel in enumerate(panels):
        ax = axes[k // ncols][k % ncols]
        lim = lims[k]

        def clip(v, lim=lim):
            return np.clip(v, *lim) if lim else v

        if lim:
            ax.set_ylim(*lim)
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
                    if mk:
                        ax.plot(x[~lc], clip(pr[~lc, r]), mk, ms=3.5, color=col, alpha=0.55, ls="none")
                        if lc.any():
                            ax.plot(x[lc], clip(pr[lc, r]), mk, ms=4.5, mfc="none", color=col, alpha=0.8, ls="none")
                with np.errstate(all="ignore"):
                    cnt = np.sum(np.isfinite(pr), axis=1)
                    y = np.where(cnt > 0, np.nansum(pr, axis=1) / np.maximum(cnt, 1), np.nan)
                ax.plot(x, clip(y), c.get("ls", "-"), color=col, label=c.get("label", ""))
            else:
                y = np.asarray(c["y"], float)
                if mk:
                    ax.plot(x[~lc], clip(y[~lc]), mk, ms=3.5, color=col, ls="none")
                    if lc.any():
                        ax.plot(x[lc], clip(y[lc]), mk, ms=5, mfc="none", color=col, ls="none")
                ax.plot(x, clip(y), c.get("ls", "-"), color=col, label=c.get("label", ""))
        if any_lc:
            ax.plot([], [], "o", mfc="none", color="0.3", ls="none", label="limit cycle (hollow; clipped)")
        if lim:
            ax.set_ylim(*lim)
        fx = x[np.isfinite(x)]
        if fx.size:  # every operating point on the axis, valued or not
            pad = 0.04 * (float(fx.max() - fx.min()) or 1.0)
            ax.set_xlim(float(fx.min()) - pad, float(fx.max()) + pad)
        _overlays(ax, panel)
        if lim:
            ax.set_ylim(*lim)
        ax.set_ylabel(panel["ylabel"])
        ax.set_xlabel(xlabel)
        if panel.get("legend", True):
            place_legend(ax, panel.get("legend_loc", "best"))
        if panel.get("title"):
            ax.set_title(panel["title"], fontsize=9)
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(wrap_title(title, 92 if ncols > 1 else 74), fontsize=10)
    return save(fig, path, caption=caption)


def time_panels(
    path,
    panels: Sequence[dict],
    *,
    title: str,
    xlabel: str = "time (s)",
    ncols: int = 1,
    sharex: bool = True,
    sharey: bool = False,
    width: float | None = None,
    height: float = 2.3,
    caption: str = "",
):
    """Time-history panels.  Each: ``{"ylabel", "lines": [{"t", "y", "label", "color", "ls", "lw"}],
    "xlim", "ylim", "title", "legend", "legend_loc" (a location or 'outside'), "xlabel",
    "overlays": [published values]}``.  Every panel's x axis is labelled (``xlabel`` unless the
    panel names its own); with ``sharex`` only the bottom row.  The panels in ``ncols`` columns
    (``sharey``: one y range), ``width`` wide (default by the columns) and ``height`` per row
    [in]; ``title`` above, ``caption`` in the file's metadata; written to ``path`` by
    :func:`save`."""
    plt = pyplot()
    n = len(panels)
    nrows = int(np.ceil(n / ncols))
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(width or (7.0 if ncols == 1 else 9.5), height * nrows + 0.8),
        squeeze=False,
        sharex=sharex,
        sharey=sharey,
        layout="constrained",
    )
    for k, panel in enumerate(panels):
        ax = axes[k // ncols][k % ncols]
        for j, ln in enumerate(panel["lines"]):
            ax.plot(
                ln["t"],
                ln["y"],
                ln.get("ls", "-"),
                color=ln.get("color", COLORS[j % len(COLORS)]),
                lw=ln.get("lw", 1.0),
                label=ln.get("label", ""),
                alpha=ln.get("alpha", 1.0),
            )
        if panel.get("xlim"):
            ax.set_xlim(*panel["xlim"])
        if panel.get("ylim"):
            ax.set_ylim(*panel["ylim"])
        _overlays(ax, panel)
        if panel.get("xlim"):
            ax.set_xlim(*panel["xlim"])
        ax.set_ylabel(panel.get("ylabel", ""))
        last_row = k // ncols == nrows - 1 or k + ncols >= n
        if panel.get("xlabel") or not sharex or last_row:
            ax.set_xlabel(panel.get("xlabel", xlabel))
        if panel.get("title"):
            ax.set_title(panel["title"], fontsize=9)
        if panel.get("legend", True):
            place_legend(ax, panel.get("legend_loc", "best"))
        for txt in panel.get("texts", ()):
            ax.text(*txt[:2], txt[2], transform=ax.transAxes, fontsize=7, va="top")
    for k in range(n, nrows * ncols):
        axes[k // ncols][k % ncols].set_visible(False)
    fig.suptitle(wrap_title(title, 92 if ncols > 1 else 74), fontsize=10)
    return save(fig, path, caption=caption)
