"""Parameter sets (TOML data, one source per value) and the thesis's tables."""

from .loader import ParameterError, ParameterSet, load, shipped_sets
from .schema import SPECS, Spec
from .tables import thesis_table

__all__ = ["ParameterError", "ParameterSet", "load", "shipped_sets", "SPECS", "Spec", "thesis_table"]
