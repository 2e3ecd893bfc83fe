"""What a procedure works with (:class:`Context`) and what an experiment returns (:class:`ExperimentResult`).

A procedure builds each run's scenario from the experiment's ``[rig]`` keys plus the
operating point, the variant and the repeat's seed (:meth:`Context.scenario`), runs it
(:meth:`Context.simulate`: a run that leaves the physical domain is recorded, not fatal),
and records what it measured:

- ``rows``: one dict per run (or per operating point), written as the metrics CSV;
- ``series``: named curves over the operating points (display units, with a limit-cycle
  mask), what the report's claims and the figures read;
- ``scalars``: single named values (a design gain, a frequency, a flag);
- ``notes``: sentences for the report (modelling choices, failures).
"""

from __future__ import annotations

import csv
import math
import os
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..batch import Job, run_many
from ..engine import SimulationError, simulate
from ..io import atomic_path
from ..scenarios import make_scenario
from ..units import to_si
from .spec import Experiment

__all__ = ["Series", "ExperimentResult", "Context", "column_unit", "to_display"]


DATA_FORMATS = ("parquet", "csv", "mat", "none")


def data_formats(data: str) -> tuple[str, ...]:
    """``"parquet"``, ``"csv,mat"``, ``"none"`` -> the time-series formats to write (``()`` for none)."""
    items = tuple(dict.fromkeys(s.strip().lower() for s in str(data).split(",") if s.strip()))
    if items == ("none",):
        return ()
    if not items or any(s not in DATA_FORMATS[:-1] for s in items):
        raise ValueError(f"data={data!r}; allowed: parquet, csv, mat, a comma-separated list of them, or none")
    return items


@dataclass
class Series:
    """A measured quantity over the operating points (display units).

    ``x``: operating points in the experiment's display unit; ``y``: the value at each
    (mean over repeats; nan where no repeat gave one); ``per_repeat``: (points, repeats)
    array or None; ``lc``: True where a run at that point limit-cycled (the value is then
    not that of a settled response); ``failed``: True where every run failed.
    """

    x: np.ndarray
    y: np.ndarray
    unit: str = ""
    lc: np.ndarray | None = None
    failed: np.ndarray | None = None
    per_repeat: np.ndarray | None = None
    label: str = ""

    def __post_init__(self):
        self.x = np.asarray(self.x, float)
        self.y = np.asarray(self.y, float)
        n = self.x.size
        self.lc = np.zeros(n, bool) if self.lc is None else np.asarray(self.lc, bool)
        self.failed = np.zeros(n, bool) if self.failed is None else np.asarray(self.failed, bool)

    def at(self, x0: float, tol: float | None = None) -> int | None:
        """Index of the operating point nearest ``x0`` (within ``tol``, default 2 % of the span or 0.05)."""
        if self.x.size == 0:
            return None
        i = int(np.argmin(np.abs(self.x - x0)))
        span = float(np.ptp(self.x)) if self.x.size > 1 else abs(x0)
        t = tol if tol is not None else max(0.05, 0.02 * span)
        return i if abs(self.x[i] - x0) <= t else None


@dataclass
class ExperimentResult:
    """Everything one experiment run for one parameter set produced (not to be confused with a batch
    item's :class:`hydrorig.batch.Outcome`)."""

    experiment: Experiment
    params: str
    rows: list[dict] = field(default_factory=list)
    series: dict[str, Series] = field(default_factory=dict)
    scalars: dict[str, Any] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    data_files: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    runs: int = 0
    failed_runs: int = 0
    elapsed_s: float = 0.0
    metrics_csv: Path | None = None

    @property
    def name(self) -> str:
        """The experiment's name."""
        return self.experiment.name

    def write_metrics(self, path: str | Path) -> Path:
        """The metrics CSV: one row per run (or operating point), the union of the keys as columns."""
        cols: list[str] = []
        for r in self.rows:
            for k in r:
                if k not in cols:
                    cols.append(k)
        with atomic_path(path) as tmp:
            with open(tmp, "w", newline="") as fh:
                w = csv.DictWriter(fh, fieldnames=cols or ["experiment"])
                w.writeheader()
                for r in self.rows:
                    w.writerow({c: _fmt(r.get(c, "")) for c in cols})
        self.metrics_csv = Path(path)
        return Path(path)


def _fmt(v: Any) -> Any:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (float, np.floating)):
        return "" if not math.isfinite(v) else f"{float(v):.6g}"
    return v


_COLUMN_SI = {"_Pa": "Pa", "_m3_s": "m^3/s", "_rad_s": "rad/s", "_deg": "deg", "_A": "A", "_V": "V", "_rad": "rad"}


def column_unit(column: str) -> str:
    """The unit a result column is stored in (docs/conventions.md, columns: SI, the two angle columns in degrees)."""
    for suffix, unit in _COLUMN_SI.items():
        if column.endswith(suffix):
            return unit
    if column == "valve_cmd":
        return "V"
    return ""


def to_display(x, column: str, unit: str):
    """Column values in a display ``unit`` (``"l/min"``, ``"MPa"``); ``unit=""`` leaves them."""
    if not unit:
        return x
    base = column_unit(column)
    if base == unit:
        return x
    xs = np.asarray(x, float)
    if base == "deg":
        xs, base = xs * (math.pi / 180.0), "rad"
    return xs / _factor(unit, base or "dimensionless")


def _factor(unit: str, si: str) -> float:
    return to_si(f"1 {unit}", si)


class Context:
    """The handle a procedure runs an experiment through (scenarios, runs, records, files)."""

    def __init__(
        self,
        exp: Experiment,
        pset,
        out: Path | None = None,
        *,
        data: str = "parquet",
        figures: bool = True,
        advance: Callable[[int], None] | None = None,
        executor: Any = None,
        energy: bool = True,
    ):
        self.exp = exp
        self.executor = executor
        self.energy = energy  # False: the runs skip the energy account (a calibration's metrics need none)
        self.pset = pset
        self.out = Path(out) if out is not None else None
        self.data = data
        self.draw = figures and out is not None
        self._advance = advance
        self.outcome = ExperimentResult(exp, pset.name)
        self._t0 = time.perf_counter()

    # ------------------------------------------------------------------ scenarios and runs
    def point_over(self, i: int | None) -> dict[str, Any]:
        """The scenario override of operating point ``i`` (as written in the file)."""
        if i is None or self.exp.points_key is None:
            return {}
        return {self.exp.points_key: self.exp.points_raw[i]}

    def x(self) -> np.ndarray:
        """Operating points in the display unit."""
        return np.array([self.exp.display_point(v) for v in self.exp.points])

    def scenario(self, *overrides: Mapping[str, Any], name: str | None = None, base: Mapping[str, Any] | None = None):
        """A scenario: ``[rig]`` (or ``base``) + overrides, on this context's parameter set."""
        flat = dict(self.exp.rig if base is None else base)
        for o in overrides:
            flat.update(o)
        flat["scenario.name"] = name or flat.get("scenario.name") or self.exp.name
        return make_scenario(params=self.pset, **flat)

    def simulate(self, sc, tag: str | None = None, **kw):
        """Run ``sc``; a :class:`~hydrorig.SimulationError` is recorded and gives None."""
        self.outcome.runs += 1
        kw.setdefault("energy", self.energy)
        try:
            r = simulate(sc, **kw)
        except SimulationError as exc:
            self._failed(str(exc))
            return None
        self._write(r, tag)
        return r

    def simulate_many(self, runs) -> list[tuple[Any, str | None]]:
        """Run many ``(scenario, tag)`` pairs through the batch runner (:func:`hydrorig.batch.run_many`,
        on this context's executor: this process by default); ``[(result or None, error or None)]``
        in order, recorded as :meth:`simulate` records one run."""
        runs = list(runs)
        outs = run_many([Job(_simulate_job, sc, self.energy) for sc, _ in runs], executor=self.executor)
        got = []
        for (sc, tag), o in zip(runs, outs):
            self.outcome.runs += 1
            if not o.ok:  # not a SimulationError: a bug, as in simulate()
                raise RuntimeError(f"run of {sc.name!r}: {o.error}")
            r, err = o.value
            if r is None:
                self._failed(err)
            else:
                self._write(r, tag)
            got.append((r, err))
        return got

    def _failed(self, err: str) -> None:
        self.outcome.failed_runs += 1
        self.outcome.errors.append(err)

    def _write(self, r, tag: str | None) -> None:
        if tag and self.out is not None:
            for fmt in data_formats(self.data):
                path = self.out / "data" / f"{tag}.{fmt}"
                {"parquet": r.write_parquet, "csv": r.write_csv, "mat": r.write_mat}[fmt](path, extra=True)
                self.outcome.data_files.append(path)

    def advance(self, n: int = 1) -> None:
        """Report ``n`` more steps done to the progress callback (if any)."""
        if self._advance is not None:
            self._advance(n)

    # ------------------------------------------------------------------ records
    def row(self, **values: Any) -> dict:
        """Add a row of the outcome's table (experiment and set names, then ``values``); returns it."""
        r = {"experiment": self.exp.name, "params": self.pset.name}
        r.update(values)
        self.outcome.rows.append(r)
        return r

    def series(self, name: str, x, y, unit: str = "", lc=None, failed=None, per_repeat=None, label: str = "") -> Series:
        """Record quantity ``name`` over the operating points as a :class:`Series` (``x``, ``y``,
        ``unit``, ``lc``, ``failed``, ``per_repeat`` as there; ``label``: its legend, default
        ``name``); returns it."""
        s = Series(np.asarray(x, float), np.asarray(y, float), unit, lc, failed, per_repeat, label or name)
        self.outcome.series[name] = s
        return s

    def scalar(self, name: str, value: Any) -> None:
        """Record a single result ``value`` under ``name`` (display units)."""
        self.outcome.scalars[name] = value

    def note(self, text: str) -> None:
        """Add ``text`` to the outcome's notes (once)."""
        if text not in self.outcome.notes:
            self.outcome.notes.append(text)

    def figure_path(self, stem: str) -> Path | None:
        """Where figure ``stem`` goes (None when figures are off); registered in the outcome."""
        if not self.draw or self.out is None:  # (draw implies an out folder)
            return None
        p = self.out / f"{stem}.png"
        self.outcome.figures.append(p)
        return p

    def finish(self) -> ExperimentResult:
        """Close the run: the elapsed time, ``metrics.csv`` in the output folder; returns the outcome."""
        self.outcome.elapsed_s = time.perf_counter() - self._t0
        if self.out is not None:
            self.outcome.write_metrics(self.out / "metrics.csv")
            share([self.out / "metrics.csv", *self.outcome.figures, *self.outcome.data_files])
        return self.outcome


def _simulate_job(sc, energy: bool = True):
    """A run of :meth:`Context.simulate_many` (in a worker or here; ``energy``: integrate the
    energy account): (result, None) or (None, the :class:`~hydrorig.SimulationError`'s message)."""
    try:
        return simulate(sc, energy=energy), None
    except SimulationError as exc:
        return None, str(exc)


def share(paths) -> None:
    """Make written files readable like any file the user creates (the atomic writer's temporary
    files are private, mode 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    for p in paths:
        try:
            os.chmod(p, 0o666 & ~mask)
        except OSError:
            pass
