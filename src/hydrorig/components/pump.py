"""Variable displacement axial piston pump, flow model (Appendix B.2.3)."""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record


def flow_coefficient(speed: float, n_pistons: float, piston_area: float, pitch_radius: float) -> float:
    """K_p = omega_p N A_p R_p / pi [m^3/s per unit tan(theta)] (Eq B.13, D.9)."""
    return speed * n_pistons * piston_area * pitch_radius / math.pi


def displacement(theta: float, n_pistons: float, piston_area: float, pitch_radius: float) -> float:
    """Pump displacement D_p = N A_p R_p tan(theta) / pi [m^3/rad] (Eq B.12)."""
    return n_pistons * piston_area * pitch_radius * math.tan(theta) / math.pi


@jit
def ideal_flow(theta: float, kq: float) -> float:
    """Ideal pump flow Q = K_p tan(theta) [m^3/s] (Eq B.13); theta [rad]."""
    return kq * math.tan(theta)


@jit
def leakage(p: float, c_tp: float) -> float:
    """Pump leakage Q_lp = C_tp P [m^3/s] (Eq B.15); P [Pa] (floored at 0)."""
    return c_tp * p


@jit
def delivered_flow(theta: float, kq: float, q_mult: float) -> float:
    """K_p tan(theta) times the ripple factor (components/ripple.py) [m^3/s] (Eq B.13)."""
    return ideal_flow(theta, kq) * q_mult


@jit
def power_terms(p: float, q: float, q_leak: float) -> tuple[float, float]:
    """(shaft power p D_p omega_p = p Q, leakage loss p Q_leak) [W].  The PVB5's mechanical losses
    are not in Appendix C and are not modelled: the shaft power is the displacement power."""
    return p * q, p * q_leak


def declare(opts: Options) -> Component:
    """The pump's flow into its node at the yoke's angle, and its leakage (Eqs B.13, B.15)."""
    params = (
        Param("speed", "pump.speed", "rad/s", "prime mover speed omega_p"),
        Param("n_pistons", "pump.n_pistons", "1", "N"),
        Param("piston_area", "pump.piston_area", "m^2", "A_p"),
        Param("pitch_radius", "pump.pitch_radius", "m", "R_p"),
        Param("c_tp", "pump.leakage", "m^3/(s*Pa)", "C_tp (Eq B.15)"),
    )
    return Component(
        "pump",
        __doc__,
        params,
        (),
        (
            Port("theta", "angle", "in", "rad"),
            Port("p", "pressure", "in", "Pa"),
            Port("q_mult", "factor", "in", "1", default=1.0, doc="ripple factor (engine)"),
            Port("q", "flow", "out", "m^3/s"),
            Port("q_leak", "flow", "out", "m^3/s"),
        ),
        (Equation(delivered_flow, ("q",)), Equation(leakage, ("q_leak",))),
        records=(Record("q", "m^3/s"), Record("q_leak", "m^3/s")),
        derive=lambda v, o: {"kq": flow_coefficient(v["speed"], v["n_pistons"], v["piston_area"], v["pitch_radius"])},
        derived=(Param("kq", None, "m^3/s", "K_p (Eq B.13)"),),
        powers=Equation(power_terms, ("in_shaft", "loss_leakage")),
    )


COMPONENTS = {"pump": declare}
