"""The plant: state layout, the compiled right-hand side, configurations and steady states."""

from .build import Circuit, build_circuit
from .steady_state import SteadyState, steady_state_full, steady_state_pump

__all__ = ["Circuit", "build_circuit", "SteadyState", "steady_state_full", "steady_state_pump"]
