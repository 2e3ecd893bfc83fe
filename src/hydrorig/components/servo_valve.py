"""Moog 760 servo valve used as a one-sided bypass (Appendix D.1, Section 4.2).

Amplifier: coil current i_c = K_a u (Eq D.2 read with K_a in mA/V, SPEC), limited to the
rated current (spool travel).  Spool: second order from current to flow at the rated drop,
Q_v(s)/i_c(s) = K_q w_n^2/(s^2 + 2 xi w_n s + w_n^2) (Eq D.3).  Plumbed as Figure 4.4(c):
only a positive spool opening passes flow, pump line to tank; a negative one blocks.
Flow scales with sqrt(dP / dP_rated) (SPEC Conventions), laminar (linear) below laminar_drop.
Pilot stage (Figure 4.3): the flapper needs supply pressure; the spool's dynamics run on a
clock slowed by f = clip((P - P_min)/(P_full - P_min), 0, 1) (dq/dt = f v, dv/dt = f (D.3)):
the spool freezes below P_min, is slow below 3.45 MPa and has full speed from P_full; with the flow capacity K_q i_r sqrt(P/dP_r) this
reproduces the failure to reach 15.1 l/min below about 2 MPa (a modelling choice).
"""

from __future__ import annotations

import math

from ._jit import jit_inline as jit


@jit
def coil_current(u: float, ka: float, i_rated: float) -> float:
    """i_c = K_a u [A], limited to +-i_rated (Eq D.2)."""
    ic = ka * u
    return min(max(ic, -i_rated), i_rated)


@jit
def pilot_factor(p: float, p_min: float, inv_span: float) -> float:
    """Fraction (0-1) of the spool's speed available at supply P [Pa]; inv_span = 1/(P_full - P_min)."""
    f = (p - p_min) * inv_span
    return min(max(f, 0.0), 1.0)


@jit
def spool_accel(q: float, qd: float, ic: float, kq: float, wn: float, zeta: float) -> float:
    """Rate of the spool's velocity state: Eq D.3 as a state equation, w_n^2 (K_q i_c - q) - 2 xi w_n q'."""
    return wn * wn * (kq * ic - q) - 2.0 * zeta * wn * qd


@jit
def sqrt_drop(dp: float, dp_lam: float) -> float:
    """sqrt(dP) [Pa^0.5], laminar (linear, matched in value) below dP_lam: the usual orifice
    regularisation that keeps dQ/dP finite at zero drop."""
    if dp >= dp_lam:
        return math.sqrt(dp)
    return dp / math.sqrt(dp_lam)


@jit
def bypass_flow(q: float, p: float, inv_sqrt_rated: float, dp_lam: float) -> float:
    """Flow to tank [m^3/s]: max(q, 0) sqrt(P/dP_rated); one-sided (Figure 4.4(c)).

    inv_sqrt_rated = 1/sqrt(dP_rated) [Pa^-0.5].
    """
    if q <= 0.0 or p <= 0.0:
        return 0.0
    return q * sqrt_drop(p, dp_lam) * inv_sqrt_rated
