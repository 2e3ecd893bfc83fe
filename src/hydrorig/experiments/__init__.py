"""The thesis's test campaign as runnable experiments (Chapters 3-5, Appendices B-C).

Each experiment is a TOML file (``experiments/data/*.toml``) that reads like the thesis's
procedure: the rig (scenario keys), the operating points, the variants, the repeats with
their seeds, the windows and the metrics.  :func:`run_experiment` executes one for a
parameter set and returns an :class:`ExperimentResult` (metrics rows, named series over the
operating points, scalars, figures, notes); with ``out`` it writes ``metrics.csv``, PNG
figures drawn like the thesis's and the runs' time series.

>>> from hydrorig.experiments import shipped_experiments, run_experiment
>>> shipped_experiments()[:2]
['model-constants', 'critical-gain-sweep']
>>> o = run_experiment("pump-step", "thesis", quick=True)   # doctest: +SKIP
>>> o.series["run:rise_time_ms"].y                          # doctest: +SKIP

See docs/experiments.md for the file format.
"""

from .context import Context, ExperimentResult, Series
from .loader import load_experiment
from .runner import plan_steps, run_experiment
from .spec import Experiment, ExperimentError, shipped_experiments

__all__ = [
    "Experiment",
    "ExperimentError",
    "ExperimentResult",
    "Series",
    "Context",
    "load_experiment",
    "shipped_experiments",
    "run_experiment",
    "plan_steps",
]
