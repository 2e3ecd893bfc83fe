"""Parameter sweeps: grids and random / Latin-hypercube samples over any scenario or
parameter-set key, run by the batch runner (:func:`hydrorig.batch.run_many`: this process,
local worker processes or a Dask cluster), streamed to a resumable Parquet store.

>>> from hydrorig.sweep import run_sweep
>>> tab = run_sweep("constant-load-campaign", "out/c5")        # doctest: +SKIP
>>> tab.to_pandas().groupby("bypass.enabled")["percent_overshoot"].mean()   # doctest: +SKIP

The sweep file format is described in :mod:`hydrorig.sweep.spec`, the metric recipes in
:mod:`hydrorig.sweep.metrics`, the folder layout in :mod:`hydrorig.sweep.store`.
"""

from pathlib import Path

from ..batch import DaskExecutor as DaskCluster
from ..batch import LocalPool, default_workers
from ..batch import SerialExecutor as InProcess
from .errors import SweepError
from .metrics import RECIPES, MetricSpec
from .runner import SweepOutcome, SweepStats, auto_batch, evaluate, execute_sweep, run_sweep
from .spec import Run, SweepSpec, load_sweep, run_id, shipped_path, shipped_sweeps

__all__ = [
    "SweepError",
    "SweepSpec",
    "Run",
    "load_sweep",
    "run_sweep",
    "execute_sweep",
    "evaluate",
    "SweepOutcome",
    "SweepStats",
    "LocalPool",
    "DaskCluster",
    "InProcess",
    "default_workers",
    "RECIPES",
    "MetricSpec",
    "shipped_sweeps",
    "shipped_path",
    "run_id",
    "auto_batch",
    "read_results",
]


def read_results(out_dir):
    """The consolidated table of the sweep folder ``out_dir`` (``out_dir/results.parquet``) as a
    pyarrow Table: one row per run, the varied keys in SI (their unit in the field metadata)."""
    import pyarrow.parquet as pq  # lazy: pyarrow only to read the results (the CLI's start)

    return pq.read_table(Path(out_dir) / "results.parquet")
