"""Fixed displacement hydraulic motor with its load (Appendix D.2).

Flow: Q_m = D_m omega + C_m P + (V_m/beta) dP/dt        (Eq D.6)
Torque: (P - P_m) D_m = J omega' + B_m omega + sgn(omega) T_fm   (Eq D.7)
Stick-slip (Figure D.3): at rest the motor stays stopped until the driving torque exceeds
the static friction T_sm (3.28 Nm); moving, Coulomb friction T_fm acts.  The outlet pressure
P_m comes from the load relief valve RV2 (relief_valve.outlet_pressure).  The flywheel of
Section 5.3 adds its inertia to J.
"""

from __future__ import annotations

from ._jit import jit_inline as jit


@jit
def displacement_flow(omega: float, dm: float) -> float:
    """D_m omega [m^3/s] (Eq D.6)."""
    return dm * omega


@jit
def leakage(p: float, c_m: float) -> float:
    """C_m P [m^3/s] (Eq D.6, leakages lumped on the inlet pressure)."""
    return c_m * p


@jit
def torque_without_friction(p: float, p_out: float, omega: float, dm: float, bm: float) -> float:
    """(P - P_m) D_m - B_m omega [N m] (Eq D.7 without the Coulomb term)."""
    return (p - p_out) * dm - bm * omega
