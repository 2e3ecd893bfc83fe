"""Scenarios (TOML data) and their loader."""

from .loader import (
    SCENARIO_KEYS,
    Scenario,
    ScenarioError,
    build_scenario,
    load_scenario,
    make_scenario,
    shipped_scenarios,
)

__all__ = [
    "SCENARIO_KEYS",
    "Scenario",
    "ScenarioError",
    "build_scenario",
    "load_scenario",
    "make_scenario",
    "shipped_scenarios",
]
