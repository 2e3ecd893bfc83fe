"""The thesis's published values drawn on the figures.

Each overlay is built from a row of ``data/claims.csv`` (never from a number typed into the
plotting code), drawn in grey (bands, dashed lines, diamond markers, dotted event lines, a
note in the panel's corner) and registered on the figure, so that :func:`~hydrorig.plotting.plots.save`
writes the claim ids it shows into the PNG's metadata (``hydrorig.published``) and the report
can say, under each figure, which published values it carries.  For example::

    band("F38-range")                      # the 15-35 ms band of Figure 3.8
    hline("F38-hiP", x=(6.9, None))        # about 16 ms above 6.9 MPa
    vline("F48-delay")                     # the valve opens at 0.13 s (Figure 4.8)
    note("F38-trend", "rise time falling with pressure to 6.9 MPa")
"""

from __future__ import annotations

import json
import re
import textwrap
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np

from ..tables import load_claims

__all__ = [
    "Overlay",
    "claim",
    "value",
    "span",
    "band",
    "hline",
    "point",
    "points",
    "vline",
    "note",
    "curve",
    "xspan",
    "vticks",
    "draw",
    "register",
    "registered",
    "META_KEY",
    "published_text",
]

#: the PNG text chunk that lists the claims a figure draws (JSON: [[claim_id, what], ...])
META_KEY = "hydrorig.published"
GREY = "0.45"
BAND = "0.86"


@lru_cache(maxsize=1)
def _claims() -> dict[str, dict]:
    return {c["claim_id"]: c for c in load_claims()}


def claim(cid: str) -> dict:
    """The row of ``data/claims.csv`` with id ``cid`` (KeyError when there is none)."""
    return _claims()[cid]


def value(cid: str) -> float:
    """The published value of a 'value' claim."""
    return float(claim(cid)["published"])


def span(cid: str) -> tuple[float | None, float | None]:
    """(low, high) of a 'range' claim; None for an open end."""
    c = claim(cid)
    lo = float(c["low"]) if c.get("low") not in (None, "") else None
    hi = float(c["high"]) if c.get("high") not in (None, "") else None
    return lo, hi


def _num(x: float) -> str:
    return f"{x:g}"


def published_text(cid: str) -> str:
    """The published value as a reader wants it: '15-35 ms', '> 30 %', '0.13 s', 'decreasing'."""
    c = claim(cid)
    unit = "" if c["unit"] in ("", "-") else " " + c["unit"]
    if c["kind"] == "range":
        lo, hi = span(cid)
        if lo is not None and hi is not None:
            return f"{_num(lo)}-{_num(hi)}{unit}"
        if lo is not None:
            return f"> {_num(lo)}{unit}"
        assert hi is not None  # a range has at least one end
        return f"< {_num(hi)}{unit}"
    if c["kind"] == "value":
        return f"{c['published']}{unit}"
    return c["published"]


def condition_x(cid: str) -> float | None:
    """The operating point a claim names in its condition ('6.9 MPa' -> 6.9), if it names one."""
    m = re.match(r"\s*([-+]?\d+(?:\.\d+)?)\s*MPa\b", claim(cid).get("condition", ""))
    return float(m.group(1)) if m else None


@dataclass
class Overlay:
    """One published value to draw: ``kind`` is band, hline, point, points, vline, note, curve,
    xspan or vticks; ``claims`` the ids it shows; ``label`` the legend or note text."""

    kind: str
    claims: tuple[str, ...]
    label: str
    y: Any = None
    x: Any = None
    style: dict = field(default_factory=dict)

    def yvalues(self) -> list[float]:
        """The y values it spans (for the axis limits)."""
        if self.kind in ("band", "hline"):
            return [float(v) for v in np.atleast_1d(self.y) if v is not None]
        if self.kind in ("point", "points", "curve"):
            return [float(v) for v in np.ravel(np.asarray(self.y, float)) if np.isfinite(v)]
        return []


def _ids(cid: str | Sequence[str]) -> tuple[str, ...]:
    ids = (cid,) if isinstance(cid, str) else tuple(cid)
    for c in ids:
        claim(c)  # a typo in an id fails loudly
    return ids


def band(
    cid: str,
    lo: float | None = None,
    hi: float | None = None,
    *,
    x=None,
    label: str | None = None,
    scale: float = 1.0,
    offset: float = 0.0,
) -> Overlay:
    """A grey band over [lo, hi] (default: the claim's range; an open end runs to the axis edge),
    optionally only over ``x = (x0, x1)``.  ``scale``/``offset`` map the published unit onto the
    axis (e.g. a percent overshoot onto rad/s)."""
    plo, phi = span(cid) if claim(cid)["kind"] == "range" else (None, None)
    lo = plo if lo is None else lo
    hi = phi if hi is None else hi

    def f(v):
        return None if v is None else offset + scale * v

    return Overlay("band", _ids(cid), label or f"thesis: {published_text(cid)}", (f(lo), f(hi)), x)


def hline(
    cid: str, y: float | None = None, *, x=None, label: str | None = None, scale: float = 1.0, offset: float = 0.0
) -> Overlay:
    """A dashed grey line at the published value (or ``y``), optionally over ``x = (x0, x1)``."""
    y = value(cid) if y is None else y
    return Overlay("hline", _ids(cid), label or f"thesis: {published_text(cid)}", offset + scale * y, x)


def point(cid: str, x: float | None = None, y: float | None = None, *, label: str | None = None) -> Overlay:
    """A grey diamond at (the claim's operating point, its published value)."""
    x = condition_x(cid) if x is None else x
    y = value(cid) if y is None else y
    return Overlay("point", _ids(cid), label or f"thesis: {published_text(cid)} at {x:g} MPa", [y], [x])


def points(cids: Sequence[str], x: Sequence[float | None], y: Sequence[float], *, label: str) -> Overlay:
    """Grey diamonds at published values (a table: Table 3.1, 3.3); an x of None is not drawn."""
    return Overlay("points", _ids(cids), label, list(y), list(x))


def curve(cid: str | Sequence[str], x, y, *, label: str) -> Overlay:
    """A grey dash-dot curve computed from a published value (e.g. 0.5 x the no-bypass overshoot)."""
    return Overlay("curve", _ids(cid), label, np.asarray(y, float), np.asarray(x, float))


def vline(
    cid: str, t: float | None = None, *, label: str | None = None, offset: float = 0.0, scale: float = 1.0
) -> Overlay:
    """A dotted grey event line at the published time (or ``t``): ``offset + scale * t``."""
    t = value(cid) if t is None else t
    return Overlay("vline", _ids(cid), label or f"thesis: {published_text(cid)}", None, offset + scale * t)


def xspan(cid: str, x0: float | None, x1: float | None, *, label: str) -> Overlay:
    """A hatched grey region over x0..x1 (e.g. 'fails below 2 MPa')."""
    return Overlay("xspan", _ids(cid), label, None, (x0, x1))


def vticks(cids: Sequence[str], freqs: Sequence[float], *, label: str) -> Overlay:
    """Grey triangles on the top edge at published frequencies (Figure 5.9's peaks)."""
    return Overlay("vticks", _ids(cids), label, None, list(freqs))


def note(cid: str | Sequence[str], text: str) -> Overlay:
    """A published statement that is not a number ('rise time falling with pressure'), written
    in the panel's corner as 'thesis: ...'."""
    return Overlay("note", _ids(cid), text if text.startswith("thesis") else f"thesis: {text}")


# --------------------------------------------------------------------------- drawing
def register(fig, ov: Overlay) -> None:
    """Record on ``fig`` that it draws ``ov`` (what :func:`registered` and the PNG metadata list)."""
    reg = fig.__dict__.setdefault("_hydrorig_published", [])
    for c in ov.claims:
        entry = (c, ov.label)
        if entry not in reg:
            reg.append(entry)


def registered(fig) -> list[tuple[str, str]]:
    return list(fig.__dict__.get("_hydrorig_published", []))


def encode(entries: Sequence[tuple[str, str]]) -> str:
    return json.dumps([list(e) for e in entries])


def decode(text: str | None) -> list[tuple[str, str]]:
    if not text:
        return []
    try:
        return [(str(a), str(b)) for a, b in json.loads(text)]
    except (ValueError, TypeError):
        return []


def draw(ax, ov: Overlay, notes: list[str] | None = None) -> None:
    """Draw ``ov`` on ``ax`` and register it on the figure.  Notes are collected in ``notes``
    (the caller writes them once per panel) or written at once when ``notes`` is None."""
    register(ax.figure, ov)

    def kw(**defaults):
        return {**defaults, "label": ov.label, **ov.style}

    if ov.kind == "band":
        lo, hi = ov.y
        ylo, yhi = ax.get_ylim()
        lo = ylo if lo is None else lo
        hi = yhi if hi is None else hi
        if ov.x is None:
            ax.axhspan(lo, hi, **kw(color=BAND, zorder=0))
        else:
            x0, x1 = _xrange(ax, ov.x)
            ax.fill_between([x0, x1], [lo, lo], [hi, hi], **kw(color=BAND, zorder=0, lw=0))
    elif ov.kind == "hline":
        if ov.x is None:
            ax.axhline(ov.y, **kw(color=GREY, lw=1.5, ls="--", zorder=1))
        else:
            x0, x1 = _xrange(ax, ov.x)
            ax.plot([x0, x1], [ov.y, ov.y], **kw(color=GREY, lw=1.8, ls="--", zorder=1))
    elif ov.kind in ("point", "points"):
        ax.plot(ov.x, ov.y, **kw(marker="D", ms=6, mfc="none", mec="0.2", mew=1.3, ls="none", zorder=5))
    elif ov.kind == "curve":
        ax.plot(ov.x, ov.y, **kw(color=GREY, lw=1.4, ls="-.", zorder=1))
    elif ov.kind == "vline":
        ax.axvline(ov.x, **kw(color="0.3", lw=1.2, ls=":", zorder=1))
    elif ov.kind == "xspan":
        x0, x1 = _xrange(ax, ov.x)
        ax.axvspan(x0, x1, **kw(facecolor="none", edgecolor="0.6", hatch="///", lw=0, zorder=0))
    elif ov.kind == "vticks":
        ax.plot(
            ov.x,
            [0.985] * len(ov.x),
            **kw(
                marker="v", color="0.25", ms=6, transform=ax.get_xaxis_transform(), ls="none", clip_on=False, zorder=6
            ),
        )
    elif ov.kind == "note":
        if notes is None:
            write_notes(ax, [ov.label])
        else:
            notes.append(ov.label)
    else:  # pragma: no cover - a programming error
        raise ValueError(f"unknown overlay kind {ov.kind!r}")


def write_notes(ax, texts: Sequence[str], loc: str = "lower right") -> None:
    """The published statements of a panel, one per line, in a light box."""
    if not texts:
        return

    body = "\n".join(textwrap.fill(t, 52) for t in texts)
    x, ha = (0.99, "right") if "right" in loc else (0.01, "left")
    y, va = (0.03, "bottom") if "lower" in loc else (0.97, "top")
    ax.text(
        x,
        y,
        body,
        transform=ax.transAxes,
        fontsize=6.5,
        ha=ha,
        va=va,
        color="0.15",
        zorder=8,
        bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="0.6", alpha=0.85),
    )


def _xrange(ax, x) -> tuple[float, float]:
    x0, x1 = ax.get_xlim()
    a = x0 if x[0] is None else x[0]
    b = x1 if x[1] is None else x[1]
    return float(a), float(b)
