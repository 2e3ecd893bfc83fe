"""DC motor that turns the swashplate (Appendix B.1) and its amplifier (Section 3.1.3).

Voltage mode: L di/dt = V - R i - K_b omega (Eqs B.1, B.2); torque K_t i (Eq B.3).
Current mode (the rig's amplifier, Section 3.1.3): the current follows the command
K_amp u through a first-order lag with the pressure-dependent electrical time constant
T_e(P) of Table 3.2 (log-linear interpolation, held outside 0-13.8 MPa) or Eq 3.1.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit_inline as jit

# Eq 3.1 coefficients, P in MPa, highest power first.
EQ31 = (-2.52e-7, 1.15e-5, -2.07e-4, 1.89e-3, -9.61e-3, 0.026)
TE_FLOOR = 1.0e-4  # s; Eq 3.1 turns negative above ~14.2 MPa (SPEC errata)


def transfer_function_b6(resistance: float, inductance: float, kt: float, kb: float, inertia: float,
                         viscous: float) -> tuple[float, float, float]:
    """Coefficients (num, a1, a0) of theta/V = num / (s (s^2 + a1 s + a0)) (Eqs B.5, B.6).

    T_e = L/R, T_m = J_d R/(K_b K_t), gamma = B_d R/(K_b K_t); dividing B.5 by T_e T_m.
    """
    te = inductance / resistance
    tm = inertia * resistance / (kb * kt)
    gamma = viscous * resistance / (kb * kt)
    d = te * tm
    return (1.0 / kb) / d, (tm + te * gamma) / d, (gamma + 1.0) / d


@jit
def te_table(p: float, te_p: np.ndarray, te_log: np.ndarray) -> float:
    """T_e(P) [s] from Table 3.2, log-linear between rows, constant outside; P [Pa]."""
    n = te_p.shape[0]
    if p <= te_p[0]:
        return math.exp(te_log[0])
    if p >= te_p[n - 1]:
        return math.exp(te_log[n - 1])
    j = 0
    while te_p[j + 1] < p:
        j += 1
    w = (p - te_p[j]) / (te_p[j + 1] - te_p[j])
    return math.exp(te_log[j] + w * (te_log[j + 1] - te_log[j]))


@jit
def te_eq31(p: float) -> float:
    """T_e(P) [s] from Eq 3.1 (P in MPa inside the polynomial), floored at 0.1 ms."""
    x = min(max(p * 1e-6, 0.0), 13.8)
    v = ((((-2.52e-7 * x + 1.15e-5) * x - 2.07e-4) * x + 1.89e-3) * x - 9.61e-3) * x + 0.026
    return max(v, TE_FLOOR)


@jit
def current_rate_current_mode(u: float, i: float, inv_te: float, gain: float, i_max: float) -> float:
    """di/dt [A/s] of the current-mode amplifier: (clip(K_amp u, +-I_max) - i) / T_e; inv_te = 1/T_e."""
    ic = gain * u
    if ic > i_max:
        ic = i_max
    elif ic < -i_max:
        ic = -i_max
    return (ic - i) * inv_te


@jit
def current_rate_voltage_mode(v: float, i: float, omega: float, r: float, l: float, kb: float) -> float:
    """di/dt [A/s] in voltage mode: (V - R i - K_b omega) / L (Eqs B.1, B.2)."""
    return (v - r * i - kb * omega) / l


@jit
def clip_by_supply(didt: float, i: float, omega: float, r: float, l: float, kb: float, v_max: float) -> float:
    """Limit di/dt so the winding voltage R i + L di/dt + K_b omega stays within +-V_max (Eq B.1)."""
    hi = (v_max - r * i - kb * omega) / l
    lo = (-v_max - r * i - kb * omega) / l
    return min(max(didt, lo), hi)
