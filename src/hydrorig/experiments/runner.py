"""Run an experiment for a parameter set: the procedure's runs, metrics, data, figures."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..params import DEFAULT_SET, ParameterSet
from ..params import load as load_params
from .context import Context, ExperimentResult, data_formats
from .loader import load_experiment
from .procedures import PROCEDURES
from .spec import Experiment

__all__ = ["run_experiment", "plan_steps", "data_formats"]


def _resolve(exp: Experiment | str | Path, quick: bool) -> Experiment:
    e = exp if isinstance(exp, Experiment) else load_experiment(exp)
    return e.shortened() if quick and not e.quick else e


def plan_steps(exp: Experiment | str | Path, quick: bool = False) -> int:
    """Progress steps (runs, roughly) experiment ``exp`` (loaded, or a name or path) will report;
    ``quick``: of its ``[quick]`` version."""
    e = _resolve(exp, quick)
    return max(1, int(PROCEDURES[e.procedure].plan(e)))


def run_experiment(
    exp: Experiment | str | Path,
    params=DEFAULT_SET,
    out: str | Path | None = None,
    *,
    quick: bool = False,
    data: str = "parquet",
    figures: bool = True,
    advance: Callable[[int], None] | None = None,
    executor=None,
    energy: bool = True,
) -> ExperimentResult:
    """Run ``exp`` (a loaded experiment, a shipped name or a TOML path) on ``params`` (a set name,
    a TOML path or a :class:`~hydrorig.ParameterSet`; default ``"thesis-calibrated"``, the set
    that settles as the rig did; ``"thesis"`` is Appendix C literally).

    With ``out``, writes ``metrics.csv``, the figures (PNG) and, unless ``data="none"``, every
    run's time series under ``out/data/`` (``data``: ``"parquet"``, ``"csv"``, ``"mat"`` (MATLAB)
    or several, comma-separated, e.g. ``"csv,mat"``).  ``quick`` runs the file's
    ``[quick]`` version (fewer operating points and repeats).  ``advance(n)`` is called as the
    runs progress (for a progress bar; :func:`plan_steps` gives the total).  ``executor``: where
    the procedure's independent runs go (:func:`hydrorig.batch.run_many`'s argument: None, this
    process (default); a worker count, a :class:`~hydrorig.batch.LocalPool` or a Dask address).
    ``energy=False``: the runs skip the energy account (the time series are bit for bit the same;
    efficiencies are then not computed), for calibrations that need none.
    """
    data_formats(data)
    e = _resolve(exp, quick)
    pset = params if isinstance(params, ParameterSet) else load_params(params)
    out_p = Path(out) if out is not None else None
    if out_p is not None:
        out_p.mkdir(parents=True, exist_ok=True)
    ctx = Context(e, pset, out_p, data=data, figures=figures, advance=advance, executor=executor, energy=energy)
    PROCEDURES[e.procedure].run(ctx)
    return ctx.finish()
