"""Discrete PID (Eq 2.6) as the rig's computer ran it at 1 kHz.

u_k = K_p e_k + I_k + D_k with
I_k = I_{k-1} + K_i e_k dt                        (rectangular integration)
D_k = (T_f D_{k-1} + K_d (e_k - e_{k-1})) / (T_f + dt)   (filtered derivative)
The output is limited to +-u_max (the DAQ's +-10 V) with conditional integration as
anti-windup: the integrator does not move further while the output is saturated in the
direction the error pushes.  No derivative kick on the first sample.
"""

from __future__ import annotations

import numpy as np

from ..components._jit import jit
from .layout import S_D, S_EPREV, S_I, S_INIT


@jit
def pid_update(kp: float, ki: float, kd: float, tf: float, umax: float, e: float, dt: float,
               s: np.ndarray) -> float:
    """One PID sample; ``s`` = [I, e_prev, D, initialised] is updated in place. Returns u."""
    if s[S_INIT] == 0.0:
        s[S_EPREV] = e
        s[S_INIT] = 1.0
    d = (tf * s[S_D] + kd * (e - s[S_EPREV])) / (tf + dt)
    i_old = s[S_I]
    i_new = i_old + ki * e * dt
    u = kp * e + i_new + d
    if u > umax:
        u = umax
        if ki * e > 0.0:
            i_new = i_old
    elif u < -umax:
        u = -umax
        if ki * e < 0.0:
            i_new = i_old
    s[S_I] = i_new
    s[S_D] = d
    s[S_EPREV] = e
    return u
