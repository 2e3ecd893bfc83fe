"""hydrorig: a virtual test rig for an energy-efficient pump-controlled hydraulic drive.

The circuit of the thesis (DC-motor-driven swashplate under a pressure-scheduled PID, a
hydraulic motor with a relief-valve load, a servo valve as a one-sided bypass), its 1 kHz
controllers, and a compiled simulation engine.

>>> import hydrorig as hr
>>> r = hr.simulate("standard-step", overrides={"load.backpressure": "6.9 MPa"})
>>> r["motor_speed_rad_s"][-1]  # doctest: +SKIP
"""

from ._version import __version__
from .engine import COLUMNS, Result, SimulationError, simulate
from .params import ParameterError, ParameterSet, shipped_sets
from .params import load as load_params
from .scenarios import Scenario, ScenarioError, load_scenario, make_scenario, shipped_scenarios

__all__ = [
    "COLUMNS",
    "Result",
    "SimulationError",
    "simulate",
    "ParameterError",
    "ParameterSet",
    "load_params",
    "shipped_sets",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "make_scenario",
    "shipped_scenarios",
    "__version__",
]
