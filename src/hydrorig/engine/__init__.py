"""The simulation engine: the compiled fixed-step loop and its Python entry point."""

from .result import COLUMNS, Result
from .simulate import SimulationError, simulate

__all__ = ["COLUMNS", "Result", "SimulationError", "simulate"]
