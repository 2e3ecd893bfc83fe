"""Swashplate yoke on the shaft it shares with the DC motor rotor (Appendix B.2.2).

J theta'' = T_d + T_p + T_r - T_f  (Eq B.8) with
T_p = K_p1 P - K_p2 P theta        (Eq B.10, B.24)
T_r = -S_1 - S_2 theta             (Eq B.11, B.25)
T_f = sgn(omega) T_fc + B omega    (Eq B.9)
J = J_p + J_d and B = B_p + B_d: the DC motor rotor turns with the yoke (Eq B.3 with
T_dl the yoke's reaction).  Stiction is neglected, as the thesis does (B.2.2).
Hard stops at min_angle and max_angle are inelastic (the velocity into the stop is removed).
"""

from __future__ import annotations

from ._jit import jit_inline as jit


@jit
def pressure_torque(p: float, theta: float, kp1: float, kp2: float) -> float:
    """T_p = (K_p1 - K_p2 theta) P [N m] (Eq B.10); P [Pa], theta [rad]."""
    return (kp1 - kp2 * theta) * p


@jit
def rotation_torque(theta: float, s1: float, s2: float) -> float:
    """T_r = -S_1 - S_2 theta [N m] (Eq B.11)."""
    return -s1 - s2 * theta


@jit
def applied_torque(current: float, p: float, theta: float, kt: float, s1: float, s2: float,
                   kp1: float, kp2: float) -> float:
    """Every torque on the yoke except friction and damping: K_t i + T_p + T_r [N m] (Eq B.3, B.7)."""
    return kt * current + pressure_torque(p, theta, kp1, kp2) + rotation_torque(theta, s1, s2)
