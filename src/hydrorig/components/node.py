"""The pressure node: pump, motor inlet and valve at one pressure (Appendix D.3).

(V_p + V_m)/beta_e dP/dt = Q_pump - C_t P - D_m omega_m - Q_v - Q_relief  (Eqs B.16, D.6, D.8, D.9)
The pressure cannot fall below zero (cavitation floor): when it would, the engine holds it
at zero and books the missing volume as cavitation flow.
"""

from __future__ import annotations

from ._jit import jit_inline as jit


@jit
def pressure_rate(q_net: float, gain: float) -> float:
    """dP/dt = (beta/V) q_net [Pa/s] (Eq D.9 rearranged); gain = beta/V [Pa/m^3]."""
    return gain * q_net
