"""The thesis's published claims (``data/claims.csv``) scored against the experiments' outcomes.

:mod:`~hydrorig.claims.evaluate` holds the verdict rule, the basis of each claim for a set
(derived, fitted or predicted) and the observations; :mod:`~hydrorig.claims.targets` reads the
calibration targets files, which say what a set was fitted to.  Above the experiments (the
claims are judged on their outcomes), below the whole-circuit calibration (which fits to the
claims by this rule) and the report (which shows the verdicts).
"""

from .evaluate import (
    AUDIT,
    BASES,
    BASIS_TEXT,
    CLAIM_COLUMNS,
    EVALUATORS,
    OBSERVATION_COLUMNS,
    OBSERVATIONS,
    RULE_TEXT,
    SCATTER,
    VERDICTS,
    Judgement,
    Rule,
    basis_counts,
    claim_bases,
    evaluate_claims,
    evaluate_observations,
    load_claims,
    spearman_exact,
    verdict_fraction,
    verdict_points,
    verdict_range,
    verdict_same,
    verdict_trend,
    verdict_value,
)
from .targets import CalibrationError, FreeParameter, MetricTarget, TargetSpec, find_targets, load_targets, parse_free

__all__ = [
    "CLAIM_COLUMNS",
    "OBSERVATION_COLUMNS",
    "VERDICTS",
    "BASES",
    "RULE_TEXT",
    "BASIS_TEXT",
    "Rule",
    "Judgement",
    "load_claims",
    "verdict_value",
    "verdict_range",
    "verdict_trend",
    "verdict_points",
    "verdict_same",
    "verdict_fraction",
    "spearman_exact",
    "claim_bases",
    "evaluate_claims",
    "evaluate_observations",
    "basis_counts",
    "EVALUATORS",
    "OBSERVATIONS",
    "AUDIT",
    "SCATTER",
    "CalibrationError",
    "FreeParameter",
    "MetricTarget",
    "TargetSpec",
    "find_targets",
    "load_targets",
    "parse_free",
]
