"""Helpers of the sweep tests: a short scenario (0.6 s, step at 0.2 s) keeps every run cheap."""

from __future__ import annotations

import copy
import math

SHORT_BASE = {"scenario.duration": "0.6 s", "command.times": ["0 s", "0.2 s"]}


def small_grid(**sweep) -> dict:
    """A 3 x 2 grid on the standard step, short runs."""
    d = {
        "sweep": {"name": "small-grid", "scenario": "standard-step", **sweep},
        "base": dict(SHORT_BASE),
        "axes": {"load.backpressure": ["2 MPa", "5.18 MPa", "8 MPa"], "bypass.enabled": [True, False]},
        "metrics": {
            "rise_time": "rise_time",
            "percent_overshoot": "percent_overshoot",
            "steady_speed": "steady_speed",
            "ripple": {"recipe": "ripple_rms", "column": "motor_speed_rad_s", "window": ["step+0.1 s", "end"]},
            "peak_pressure": {"recipe": "max", "column": "pump_pressure_Pa"},
            "eta": {"recipe": "relative_efficiency", "window": "whole", "method": "ratio_of_means"},
        },
    }
    return copy.deepcopy(d)


def rows(table) -> list[dict]:
    """Table rows with NaN replaced by a marker, so that rows compare equal."""
    out = []
    for r in table.to_pylist():
        out.append({k: ("NaN" if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()})
    return out
