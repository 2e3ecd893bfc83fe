"""Scenarios (TOML data) and their loader."""

from .loader import Scenario, ScenarioError, load_scenario, make_scenario, shipped_scenarios

__all__ = ["Scenario", "ScenarioError", "load_scenario", "make_scenario", "shipped_scenarios"]
