"""Whole-circuit calibration: fit a named, bounded set of uncertain parameters of the whole
circuit to the thesis's published claims and to measured metrics of scenario runs.

Apart from the identification of single parameters from rig logs (:mod:`hydrorig.identify`):
a calibration runs the experiments, scores the claims by the report's rule
(:mod:`hydrorig.claims`) and writes a derived parameter set with every deviation justified.
The targets files it reads are described in :mod:`hydrorig.claims.targets`; the shipped one
(``data/thesis-calibration.toml``) gives the ``thesis-calibrated`` set.

>>> from hydrorig.calibration import calibrate, load_targets
>>> spec = load_targets("targets.toml")                        # doctest: +SKIP
>>> res = calibrate(spec, workers=2)                           # doctest: +SKIP
>>> print(res.to_toml("mine"))                                 # doctest: +SKIP

See docs/calibration.md.
"""

from ..claims.targets import (
    METRICS,
    CalibrationError,
    FreeParameter,
    Limit,
    MetricTarget,
    TargetSpec,
    load_targets,
    metric_of,
    parse_free,
)
from .fit import CalibrationResult, Diagnostics, Evaluation, Problem, calibrate, check_set

__all__ = [
    "FreeParameter",
    "MetricTarget",
    "TargetSpec",
    "Evaluation",
    "CalibrationResult",
    "load_targets",
    "parse_free",
    "Problem",
    "calibrate",
    "check_set",
    "Diagnostics",
    "CalibrationError",
    "METRICS",
    "Limit",
    "metric_of",
]
