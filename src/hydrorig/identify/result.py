"""What an identification returns: estimates with confidence intervals, provenance, a fragment.

An :class:`Identification` holds one :class:`Estimate` per identified parameter (value,
standard error, 95 % confidence interval, the parameter-set key it maps to) and the
provenance (procedure, thesis reference, data files, date).  :meth:`Identification.to_toml`
writes a parameter-set *fragment*::

    [meta]
    name = "swashplate-friction"
    base = "thesis"                 # so the file also loads as a set (--params FILE)
    procedure = "..."
    data = ["ramp-02.csv", ...]
    date = "2025-01-01"

    [swashplate]
    coulomb = { value = "0.3601 N*m", source = "identified: ...; 95 % CI [...]", ci95 = [...] }

:func:`fragment_overrides` reads one back as overrides for ``ParameterSet.derive`` (so it
applies on any set); ``hydrorig.load_params(FILE)`` loads it as a set derived from ``base``.
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from ..io import atomic_write_text
from ..params import SPECS, ParameterError
from ..params.loader import _flatten, _suggest, read_toml
from ..units import from_si

__all__ = ["Estimate", "Identification", "fragment_overrides", "linear_regression", "IdentificationError"]


class IdentificationError(ParameterError):
    """Data that an identification cannot use (too few points, no constant-speed part, ...)."""

    def __init__(self, source: str, what: str, problem: str, allowed: str = ""):
        super().__init__(source, what, problem, allowed)
        msg = f"{source}: {what}: {problem}" + (f" ({allowed})" if allowed else "")
        self.args = (msg,)

    def __str__(self) -> str:
        return self.args[0]


@dataclass(frozen=True)
class Estimate:
    """One identified value (SI): ``value`` with standard error ``stderr`` and a 95 % interval.

    ``key``: the parameter-set key it sets (``swashplate.coulomb``), or "" for a value that is
    reported only (a sensor slope, a check).  ``unit``: SI unit; ``display``: unit to show it in.
    """

    name: str
    value: float
    stderr: float
    lo: float
    hi: float
    unit: str = ""
    key: str = ""
    display: str = ""
    symbol: str = ""
    note: str = ""

    @classmethod
    def from_fit(cls, name: str, value: float, stderr: float, dof: int, **kw) -> Estimate:
        """The estimate ``name`` of a least-squares fit: ``value`` and its standard error
        ``stderr`` (SI) with ``dof`` degrees of freedom give the Student-t 95 % interval
        (unbounded without degrees of freedom); ``kw``: the other fields."""
        q = float(stats.t.ppf(0.975, max(dof, 1))) if dof > 0 else math.inf
        se = float(stderr) if np.isfinite(stderr) else math.inf
        return cls(name, float(value), se, float(value) - q * se, float(value) + q * se, **kw)

    def shown(self, x: float | None = None) -> float:
        """The value (or ``x``, SI) in the display unit."""
        v = self.value if x is None else x
        return from_si(v, self.display, self.unit) if self.display and self.display != self.unit else v

    def text(self, digits: int = 4) -> str:
        """The value with its unit and 95 % interval, to ``digits`` significant digits."""
        u = self.display or self.unit
        if self.stderr == 0.0 and self.lo == self.hi == self.value:
            return f"{self.shown():.{digits}g} {u}".strip()
        return f"{self.shown():.{digits}g} {u} (95 % CI {self.shown(self.lo):.{digits}g} to {self.shown(self.hi):.{digits}g})".strip()

    def contains(self, x: float) -> bool:
        """Whether ``x`` (SI, the estimate's unit) lies in the 95 % interval."""
        return self.lo <= x <= self.hi


@dataclass
class Identification:
    """The result of one identification procedure."""

    procedure: str
    thesis: str
    estimates: dict[str, Estimate]
    files: tuple[str, ...] = ()
    date: str = field(default_factory=lambda: _dt.date.today().isoformat())
    details: dict[str, Any] = field(default_factory=dict)
    figure: Path | None = None
    notes: list[str] = field(default_factory=list)

    def __getitem__(self, name: str) -> Estimate:
        return self.estimates[name]

    def value(self, name: str) -> float:
        """The value (SI) of estimate ``name``."""
        return self.estimates[name].value

    def overrides(self) -> dict[str, dict[str, str]]:
        """{key: {"value": "... unit", "source": "..."}} for ``ParameterSet.derive``."""
        out = {}
        for e in self.estimates.values():
            if not e.key:
                continue
            sp = SPECS[e.key]
            out[e.key] = {"value": f"{e.value:.8g} {sp.unit}".strip(), "source": self.source_of(e)}
        return out

    def source_of(self, e: Estimate) -> str:
        """The ``source`` text of estimate ``e`` in a parameter set: procedure, data, date, interval."""
        files = ", ".join(Path(f).name for f in self.files) or "simulated data"
        return (
            f"identified: {self.procedure} ({self.thesis}) from {files} on {self.date}; "
            f"95 % CI [{e.shown(e.lo):.5g}, {e.shown(e.hi):.5g}] {e.display or e.unit}"
        )

    def to_toml(self, base: str | None = "thesis", name: str | None = None) -> str:
        """The parameter-set fragment (module docstring); ``base=None`` leaves ``[meta] base`` out."""
        lines = [
            f"# hydrorig identification fragment: {self.procedure} ({self.thesis})",
            f"# data: {', '.join(self.files) or 'simulated on the virtual rig'}",
            f"# date: {self.date}; intervals are 95 % confidence intervals of the fit",
            "# Load as a set:          hydrorig simulate SCENARIO --params THIS.toml",
            "# or apply on any set:    hydrorig.identify.fragment_overrides(THIS.toml)",
        ]
        for n in self.notes:
            lines.append(f"# note: {n}")
        lines += ["", "[meta]", f"name = {_q(name or self.procedure)}"]
        if base:
            lines.append(f"base = {_q(base)}")
        lines += [
            f"description = {_q('identified by ' + self.procedure + ' (' + self.thesis + ')')}",
            f"procedure = {_q(self.procedure)}",
            f"thesis = {_q(self.thesis)}",
            "data = [" + ", ".join(_q(f) for f in self.files) + "]",
            f"date = {_q(self.date)}",
        ]
        section = None
        reported = []
        for e in sorted((e for e in self.estimates.values() if e.key), key=lambda e: e.key):
            sec, leaf = e.key.split(".", 1)
            if sec != section:
                lines += ["", f"[{sec}]"]
                section = sec
            sp = SPECS[e.key]
            u = sp.unit
            lines.append(
                f"{leaf} = {{ value = {_q(f'{e.value:.8g} {u}'.strip())}, source = {_q(self.source_of(e))}, "
                f"ci95 = [{_q(f'{e.lo:.6g} {u}'.strip())}, {_q(f'{e.hi:.6g} {u}'.strip())}], "
                f"stderr = {_q(f'{e.stderr:.4g} {u}'.strip())} }}"
            )
        for e in self.estimates.values():
            if not e.key:
                reported.append(e)
        if reported:
            lines += ["", "# also identified (not parameter-set keys):"]
            for e in reported:
                lines.append(f"#   {e.name}: {e.text()}" + (f"  [{e.note}]" if e.note else ""))
        return "\n".join(lines) + "\n"

    def write(self, path: str | Path, base: str | None = "thesis") -> Path:
        """Write :meth:`to_toml` (``base`` as there) to ``path`` atomically; returns the path."""
        atomic_write_text(path, self.to_toml(base=base))
        return Path(path)

    def summary_rows(self, truth: Mapping[str, float] | None = None) -> list[dict]:
        """One row per estimate (name, key, value, interval, unit; display units); with ``truth``
        (name -> true value, SI), also the true value and the error in percent."""
        rows = []
        for e in self.estimates.values():
            row = {
                "name": e.name,
                "key": e.key,
                "value": e.shown(),
                "lo": e.shown(e.lo),
                "hi": e.shown(e.hi),
                "unit": e.display or e.unit,
            }
            if truth and e.name in truth:
                row["true"] = e.shown(truth[e.name])
                row["error_pct"] = 100.0 * (e.value - truth[e.name]) / truth[e.name] if truth[e.name] else math.nan
            rows.append(row)
        return rows


def _q(s: Any) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


def fragment_overrides(path: str | Path) -> dict[str, dict[str, Any]]:
    """Read the fragment at ``path`` written by :meth:`Identification.to_toml` (or any
    derived-set file) as overrides ``{key: {"value": ..., "source": ...}}`` for
    ``ParameterSet.derive``.

    Raises :class:`~hydrorig.ParameterError` naming the file and key for an unknown key.
    """
    label = str(path)

    data = read_toml(path, label, "a fragment written by hydrorig identify")
    data.pop("meta", None)
    data.pop("sensors", None)
    out: dict[str, dict[str, Any]] = {}
    for key, raw in _flatten(data).items():
        if key not in SPECS:
            raise ParameterError(label, key, "unknown key", _suggest(key))
        if isinstance(raw, Mapping):
            out[key] = {"value": raw.get("value"), "source": str(raw.get("source", label))}
        else:
            out[key] = {"value": raw, "source": label}
    return out


def linear_regression(
    x: np.ndarray, y: np.ndarray, w: np.ndarray | None = None, design: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, int, np.ndarray]:
    """Weighted least squares ``y = X b``: (b, cov(b), dof, residuals).

    ``design`` defaults to ``[1, x]`` (intercept, slope).  The covariance uses the residual
    variance (``s^2 (X'WX)^-1``), so it holds whatever the noise level; with ``w`` the weights
    are relative (e.g. 1/se^2 of binned means).
    """
    x = np.asarray(x, float)
    y = np.asarray(y, float)
    X = np.column_stack([np.ones_like(x), x]) if design is None else np.asarray(design, float)
    n, k = X.shape
    wv = np.ones(n) if w is None else np.asarray(w, float)
    sw = np.sqrt(wv)
    A = X * sw[:, None]
    b, *_ = np.linalg.lstsq(A, y * sw, rcond=None)
    res = y - X @ b
    dof = n - k
    s2 = float(np.sum(wv * res**2) / dof) if dof > 0 else math.nan
    try:
        cov = s2 * np.linalg.inv(A.T @ A)
    except np.linalg.LinAlgError:
        cov = np.full((k, k), math.nan)
    return b, cov, dof, res
