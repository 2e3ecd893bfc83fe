"""Variable displacement axial piston pump, flow model (Appendix B.2.3)."""

from __future__ import annotations

import math

from ._jit import jit_inline as jit


def flow_coefficient(speed: float, n_pistons: float, piston_area: float, pitch_radius: float) -> float:
    """K_p = omega_p N A_p R_p / pi [m^3/s per unit tan(theta)] (Eq B.13, D.9)."""
    return speed * n_pistons * piston_area * pitch_radius / math.pi


def displacement(theta: float, n_pistons: float, piston_area: float, pitch_radius: float) -> float:
    """Pump displacement D_p = N A_p R_p tan(theta) / pi [m^3/rad] (Eq B.12)."""
    return n_pistons * piston_area * pitch_radius * math.tan(theta) / math.pi


@jit
def ideal_flow(theta: float, kq: float) -> float:
    """Ideal pump flow Q = K_p tan(theta) [m^3/s] (Eq B.13); theta [rad]."""
    return kq * math.tan(theta)


@jit
def leakage(p: float, c_tp: float) -> float:
    """Pump leakage Q_lp = C_tp P [m^3/s] (Eq B.15); P [Pa] (floored at 0)."""
    return c_tp * p
