"""Speed-to-angle feedforward: the steady-state inverse of Eq D.9 (Eq D.10).

K_p tan(theta) = C_t P + D_m omega  with dP/dt = 0, so
theta = atan((D_m omega + (C_tp + C_m) P) / K_p), clipped to the stops.
Evaluated at the measured pump pressure (the rig could do no better; docs/conventions.md, feedforward)
or at a nominal pressure (option).
"""

from __future__ import annotations

import math

from ..components._jit import jit
from ..components.pump import flow_coefficient


@jit
def angle_for_speed_c(omega: float, p: float, kq: float, ct: float, dm: float, th_min: float, th_max: float) -> float:
    """Swashplate angle [rad] that delivers motor speed omega [rad/s] at pressure p [Pa] (Eq D.10)."""
    th = math.atan((dm * omega + ct * max(p, 0.0)) / kq)
    return min(max(th, th_min), th_max)


def angle_for_speed(omega: float, pressure: float, pset) -> float:
    """Eq D.10 for parameter set ``pset``: the swashplate angle [rad] that gives motor speed
    ``omega`` [rad/s] at pump ``pressure`` [Pa], within the swashplate's stops."""
    kq = flow_coefficient(
        pset["pump.speed"], pset["pump.n_pistons"], pset["pump.piston_area"], pset["pump.pitch_radius"]
    )
    ct = pset["pump.leakage"] + pset["hydraulic_motor.leakage"]
    return angle_for_speed_c(
        omega,
        pressure,
        kq,
        ct,
        pset["hydraulic_motor.displacement"],
        pset["swashplate.min_angle"],
        pset["swashplate.max_angle"],
    )
