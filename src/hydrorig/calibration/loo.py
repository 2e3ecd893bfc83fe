"""Leave one experiment out: how well a calibration predicts each experiment it was not fitted to.

For each experiment of the fit, the same calibration is run again with that experiment's claims
excluded (the targets file's ``exclude``; its limits dropped), and its claims are then judged on
the set that fit gives: the *prediction score* of the left-out experiment (claims "yes" of those
judged, and its normalised misfit), beside the score the full fit reaches on the same claims, and
the parameters that moved most between the full fit and the one without it.  A left-out
experiment predicted almost as well as fitted says its parameters are fixed by the others; a large
drop says the fit leans on it alone.

``hydrorig calibrate --targets FILE --out SET.toml --leave-one-out TABLE.csv [--loo-maxiter N]``
(the full fit, then one fit per experiment), or ``--check SET --leave-one-out TABLE.csv`` (SET,
fitted before with FILE, is the full fit: evaluated, not refitted); ``--loo-maxiter`` shortens the
fits without each experiment: say so when quoting the table.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..claims.targets import FreeParameter, TargetSpec
from ..io import atomic_write_text
from ..params import ParameterSet
from .fit import CalibrationResult, Evaluation, Problem, calibrate

__all__ = ["LOO_COLUMNS", "LooRow", "leave_one_out", "write_loo_csv", "read_loo_csv"]

LOO_COLUMNS = [
    "experiment",
    "claims",
    "predicted_yes",
    "predicted_judged",
    "predicted_misfit",
    "fitted_yes",
    "fitted_judged",
    "fitted_misfit",
    "fit_misfit_rest",
    "moved_most",
    "evaluations",
    "maxiter",
]


@dataclass
class LooRow:
    """One left-out experiment: its claims' score when left out (``predicted_*``) and in the full
    fit (``fitted_*``), the misfit of the rest of the targets in the fit without it, and the
    parameters that moved most (key, full fit -> without it, in display units)."""

    experiment: str
    claims: list[str]
    predicted: tuple[int, int]
    predicted_misfit: float
    fitted: tuple[int, int]
    fitted_misfit: float
    fit_misfit_rest: float
    moved: list[tuple[str, str, str, float]] = field(default_factory=list)
    evaluations: int = 0
    maxiter: int = 0

    def as_row(self) -> dict[str, Any]:
        """The CSV row (LOO_COLUMNS)."""
        return {
            "experiment": self.experiment,
            "claims": " ".join(self.claims),
            "predicted_yes": self.predicted[0],
            "predicted_judged": self.predicted[1],
            "predicted_misfit": f"{self.predicted_misfit:.4g}",
            "fitted_yes": self.fitted[0],
            "fitted_judged": self.fitted[1],
            "fitted_misfit": f"{self.fitted_misfit:.4g}",
            "fit_misfit_rest": f"{self.fit_misfit_rest:.4g}",
            "moved_most": "; ".join(f"{k} {a} -> {b} ({100 * d:+.0f} % of range)" for k, a, b, d in self.moved),
            "evaluations": self.evaluations,
            "maxiter": self.maxiter,
        }


@dataclass
class _Given:
    """A set fitted before, as the full fit of the table: its problem, unit vector, set and evaluation."""

    problem: Problem
    u: np.ndarray
    pset: ParameterSet
    after: Evaluation


def _score(ev: Evaluation, ids: set[str]) -> tuple[tuple[int, int], float]:
    ts = [t for t in ev.terms if t.name in ids]
    yes = sum(t.verdict == "yes" for t in ts)
    return (yes, sum(1 for t in ts if t.verdict)), float(sum(t.weight * t.cost for t in ts))


def leave_one_out(
    spec: TargetSpec,
    free: Sequence[FreeParameter] | None = None,
    *,
    full: CalibrationResult | None = None,
    full_set: ParameterSet | None = None,
    experiments: Sequence[str] | None = None,
    workers: int | None = None,
    maxiter: int | None = None,
    popsize: int | None = None,
    seed: int | None = None,
    local: bool | None = None,
    start=None,
    top: int = 3,
    progress: Callable[[int, float], None] | None = None,
    on_stage: Callable[[str, int], None] | None = None,
) -> tuple[CalibrationResult | _Given, list[LooRow]]:
    """The full fit (``full``; or ``full_set``, a set already fitted to ``spec``, evaluated
    here, not refitted; or run here) and one :class:`LooRow` per experiment of the fit
    (``experiments``: a subset), each fit with ``maxiter`` generations (default the spec's), the
    other options as :func:`~hydrorig.calibration.calibrate`'s."""
    kw = dict(workers=workers, popsize=popsize, seed=seed, local=local, start=start, progress=progress)
    given: CalibrationResult | _Given
    if full is not None:
        given = full
    elif full_set is not None:
        pb0 = Problem(spec, free)
        given = _Given(pb0, pb0.unit_of(full_set), full_set, pb0.evaluate([], "fit", pset=full_set))
    else:
        given = calibrate(spec, free, maxiter=maxiter, on_stage=on_stage, **kw)
    pb = given.problem
    claims = [c for c in pb.claims() if pb.in_split(c, "fit")]
    names = sorted({c["experiment"] for c in claims} if experiments is None else experiments)
    rows = []
    for name in names:
        ids = [c["claim_id"] for c in claims if c["experiment"] == name]
        if not ids:
            continue
        if on_stage:
            on_stage(f"without {name}", 0)
        sub = replace(
            spec,
            exclude=tuple(spec.exclude) + tuple(ids),
            limits=[lim for lim in spec.limits if lim.experiment != name],
        )
        res = calibrate(sub, pb.free, maxiter=maxiter, on_stage=on_stage, **kw)
        # its claims judged on the set fitted without them: the same problem, on that set
        pred_ev = pb.evaluate([], "fit", pset=res.pset)
        idset = set(ids)
        (py, pn), pm = _score(pred_ev, idset)
        (fy, fn), fm = _score(given.after, idset)
        d = np.asarray(res.u) - np.asarray(given.u)
        order = np.argsort(-np.abs(d))[:top]
        moved = [
            (pb.free[i].key, given.pset.display(pb.free[i].key), res.pset.display(pb.free[i].key), float(d[i]))
            for i in order
            if abs(d[i]) > 1e-3
        ]
        rows.append(
            LooRow(
                name,
                ids,
                (py, pn),
                pm,
                (fy, fn),
                fm,
                res.after.misfit,
                moved,
                res.evaluations,
                int(maxiter if maxiter is not None else spec.maxiter),
            )
        )
    return given, rows


def write_loo_csv(path: str | Path, rows: Sequence[LooRow]) -> Path:
    """The table as CSV (:data:`LOO_COLUMNS`), written atomically."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=LOO_COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow(r.as_row())
    p = Path(path)
    atomic_write_text(p, buf.getvalue())
    return p


def read_loo_csv(path: str | Path) -> list[dict[str, str]]:
    """The rows of a table written by :func:`write_loo_csv` (empty if the file is missing)."""
    p = Path(path)
    if not p.is_file():
        return []
    with open(p, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))
