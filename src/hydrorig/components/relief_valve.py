"""Two-stage relief valves (Section 5.2, Appendix D.3, Section B.4.1).

Static characteristic with override: P = P_set + dP_ov Q / Q_r for Q > 0, where
dP_ov = max(override P_set, open_drop): 3 % override at 5 GPM (Section 5.2), and a fully
open valve still drops about 0.35 MPa at full flow (Section B.4.1).  The valve opens only
for P > P_set, so it never drives flow backwards.

RV2 at the motor outlet: the outlet pressure while the motor turns forward is the valve's
pressure at the motor's flow; at rest it holds anything up to P_set (a relief valve resists
forward flow but cannot drive the motor backwards, SPEC); turning backwards the motor would
draw from the tank line (P_m = 0).  RV1 and the test relief valve sit on the pump node.
"""

from __future__ import annotations

from ._jit import jit_inline as jit


def conductance(setting: float, override: float, rated_flow: float, open_drop: float) -> float:
    """Slope dQ/dP [m^3/(s Pa)] above the setting."""
    return rated_flow / max(override * setting, open_drop)


@jit
def flow(p: float, setting: float, k: float) -> float:
    """Relief flow Q = k (P - P_set) for P > P_set, else 0 [m^3/s]."""
    return k * (p - setting) if p > setting else 0.0


@jit
def outlet_pressure(q: float, setting: float, resistance: float) -> float:
    """RV2 upstream pressure for a forward flow q >= 0: P_set + q/k [Pa]; resistance = 1/k."""
    return setting + q * resistance if q > 0.0 else 0.0
