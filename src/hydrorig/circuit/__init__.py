"""Circuits: definitions as data (``circuit/data/*.toml``), the builder that binds them to
parameter values, the generated kernel, steady states and the C printer."""

from .build import Circuit, build
from .definition import CircuitDef, CircuitError, load_circuit, shipped_circuits

__all__ = ["Circuit", "CircuitDef", "CircuitError", "build", "load_circuit", "shipped_circuits"]
