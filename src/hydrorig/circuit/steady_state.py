"""Steady states computed by hand from the model equations (used as initial conditions).

Full circuit at motor speed omega (moving, valve closed, RV1 closed):
  P_m = P_b + D_m omega / k_RV2                   (RV2 with override)
  P   = P_m + (B_m omega + T_fm) / D_m            (Eq D.7, omega' = 0)
  K_p tan(theta) = D_m omega + (C_tp + C_m) P      (Eq D.9, dP/dt = 0: the D.10 inverse)
  K_t i = S_1 + S_2 theta - (K_p1 - K_p2 theta) P  (Eq B.7 at rest, friction not engaged)
At a fixed angle the same equations are solved for omega and P instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import layout as L
from .build import Circuit


@dataclass(frozen=True)
class SteadyState:
    theta: float      # rad
    pressure: float   # Pa
    omega: float      # rad/s
    current: float    # A
    u_dc: float       # V, DC motor command that holds it

    def state(self) -> np.ndarray:
        y = np.zeros(L.N_STATE)
        y[L.TH], y[L.PR], y[L.WM], y[L.CUR] = self.theta, self.pressure, self.omega, self.current
        return y


def _hold(c: Circuit, theta: float, pressure: float) -> tuple[float, float]:
    p = c.p
    i = (p[L.P_S1] + p[L.P_S2] * theta - (p[L.P_KP1] - p[L.P_KP2] * theta) * pressure) / p[L.P_KT]
    u = i / p[L.P_KAMP] if p[L.P_AMPMODE] == 0.0 else p[L.P_RES] * i / p[L.P_KV]
    return i, u


def steady_state_full(c: Circuit, omega: float) -> SteadyState:
    """Steady state of the full circuit at motor speed omega [rad/s] (valve closed)."""
    p = c.p
    dm = p[L.P_DM]
    if omega <= 0.0:
        theta, pr = p[L.P_THMIN], 0.0
    else:
        pm = p[L.P_RV2SET] + dm * omega / p[L.P_RV2K]
        pr = pm + (p[L.P_BM] * omega + p[L.P_TFM]) / dm
        ct = p[L.P_CTP] + p[L.P_CM]
        theta = min(max(math.atan((dm * omega + ct * pr) / p[L.P_KQP]), p[L.P_THMIN]), p[L.P_THMAX])
    i, u = _hold(c, theta, pr)
    return SteadyState(theta, pr, omega, i, u)


def steady_state_fixed_angle(c: Circuit, theta: float) -> SteadyState:
    """Motor speed and pressure of the full circuit with the swashplate held at theta [rad]."""
    p = c.p
    dm, ct = p[L.P_DM], p[L.P_CTP] + p[L.P_CM]
    q = p[L.P_KQP] * math.tan(theta)
    # P = a + b omega ; q = dm omega + ct P  ->  omega = (q - ct a) / (dm + ct b)
    a = p[L.P_RV2SET] + p[L.P_TFM] / dm
    b = dm / p[L.P_RV2K] + p[L.P_BM] / dm
    omega = (q - ct * a) / (dm + ct * b)
    if omega <= 0.0:  # not enough flow to break away: motor at rest, pressure from leakage
        return SteadyState(theta, q / ct, 0.0, *_hold(c, theta, q / ct))
    pr = a + b * omega
    return SteadyState(theta, pr, omega, *_hold(c, theta, pr))


def node_pressure(c: Circuit, q_in: float) -> float:
    """Pressure [Pa] at which leakage and relief flows on the node take q_in [m^3/s] (no motor)."""
    p = c.p

    def f(pr: float) -> float:
        q = p[L.P_CTP] * pr + max(pr - p[L.P_RV1SET], 0.0) * p[L.P_RV1K]
        if p[L.P_HASTR]:
            q += max(pr - p[L.P_TRSET], 0.0) * p[L.P_TRK]
        return q_in - q

    if q_in <= 0.0:
        return 0.0
    return float(brentq(f, 0.0, 100e6, xtol=1e-3))


def steady_state_pump(c: Circuit, theta: float) -> SteadyState:
    """Pump against its relief valve(s) at swashplate angle theta [rad] (no motor)."""
    pr = node_pressure(c, c.p[L.P_KQP] * math.tan(theta))
    return SteadyState(theta, pr, 0.0, *_hold(c, theta, pr))
