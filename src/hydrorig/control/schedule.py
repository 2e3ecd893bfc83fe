"""Pressure-scheduled gains of the swashplate PID (Eqs 3.2-3.4).

K_p = a exp(b P) (Eq 3.2), K_i = a exp(b P) (Eq 3.3), K_d = c2 P^2 + c1 P + c0 (Eq 3.4), on
the measured pump pressure.  The thesis fitted them over 0-13.8 MPa (Table 3.3); outside
that range the pressure is clipped to it (a choice: the fits are not meant to extrapolate).
SI inside (P in Pa, gains in V/rad); files carry V/deg and 1/MPa explicitly.
"""

from __future__ import annotations

import math

import numpy as np

from ..components._jit import jit
from .layout import SW_KDC0, SW_KDC1, SW_KDC2, SW_KIA, SW_KIB, SW_KPA, SW_KPB, SW_PMAX


@jit
def scheduled_gains_c(cp: np.ndarray, p: float) -> tuple[float, float, float]:
    """(K_p, K_i, K_d) [V/rad, V/(rad s), V s/rad] at pump pressure p [Pa]."""
    x = min(max(p, 0.0), cp[SW_PMAX])
    kp = cp[SW_KPA] * math.exp(cp[SW_KPB] * x)
    ki = cp[SW_KIA] * math.exp(cp[SW_KIB] * x)
    kd = (cp[SW_KDC2] * x + cp[SW_KDC1]) * x + cp[SW_KDC0]
    return kp, ki, kd


def scheduled_gains(pressure_pa: float, pset) -> tuple[float, float, float]:
    """Eqs 3.2-3.4 gains [V/rad, V/(rad s), V s/rad] of parameter set ``pset`` at a pressure [Pa]."""
    from .build import swash_controller_params

    return scheduled_gains_c(swash_controller_params(pset), float(pressure_pa))
