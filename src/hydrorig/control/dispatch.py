"""The controller step functions the engine calls once per sample, chosen by kind.

A new controller is a new compiled step function plus one branch here; the engine's loop
(engine/core.py) does not change.
"""

from __future__ import annotations

import numpy as np

from ..components._jit import jit
from .layout import (BY_FLOW_PID, BY_KD, BY_KI, BY_KIND, BY_KP, BY_NONE, BY_RESETTABLE, BY_TF, BY_UMAX,
                     S_I, SW_KD, SW_KI, SW_KIND, SW_KP, SW_SCHEDULED, SW_TF, SW_UMAX)
from .pid import pid_update
from .schedule import scheduled_gains_c


@jit
def swash_step(cp: np.ndarray, cs: np.ndarray, th_cmd: float, th_meas: float, p_meas: float, dt: float) -> float:
    """Swashplate controller: angle error [rad] to DC motor command [V] (Eqs 2.6, 3.2-3.4)."""
    e = th_cmd - th_meas
    if cp[SW_KIND] == SW_SCHEDULED:
        kp, ki, kd = scheduled_gains_c(cp, p_meas)
    else:
        kp, ki, kd = cp[SW_KP], cp[SW_KI], cp[SW_KD]
    return pid_update(kp, ki, kd, cp[SW_TF], cp[SW_UMAX], e, dt, cs)


@jit
def resettable_pid_step(cp: np.ndarray, cs: np.ndarray, e: float, dt: float) -> float:
    """Bypass PID with the resettable integrator of Figure 4.9 and the one-sided conditioner.

    e = measured - desired speed [rad/s]; the integrator is reset to zero whenever e <= 0
    (speed at or below the command); the output is passed only when positive (Figure 4.5).
    """
    if e <= 0.0:
        cs[S_I] = 0.0
    u = pid_update(cp[BY_KP], cp[BY_KI], cp[BY_KD], cp[BY_TF], cp[BY_UMAX], e, dt, cs)
    if e <= 0.0:
        cs[S_I] = 0.0
    return max(u, 0.0)


@jit
def bypass_step(cp: np.ndarray, cs: np.ndarray, w_cmd: float, w_meas: float, q_cmd: float, q_meas: float,
                dt: float) -> float:
    """Valve command [V] by kind: none, plain PID, resettable PID, or the bench's flow PID."""
    kind = cp[BY_KIND]
    if kind == BY_NONE:
        return 0.0
    if kind == BY_RESETTABLE:
        return resettable_pid_step(cp, cs, w_meas - w_cmd, dt)
    if kind == BY_FLOW_PID:
        return pid_update(cp[BY_KP], cp[BY_KI], cp[BY_KD], cp[BY_TF], cp[BY_UMAX], q_cmd - q_meas, dt, cs)
    # plain P / PI / PID on the overshoot, through the one-sided conditioner (Figure 4.5)
    return max(pid_update(cp[BY_KP], cp[BY_KI], cp[BY_KD], cp[BY_TF], cp[BY_UMAX], w_meas - w_cmd, dt, cs), 0.0)
