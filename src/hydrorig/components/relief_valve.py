"""Two-stage relief valves (Section 5.2, Appendix D.3, Section B.4.1).

Static characteristic with override: P = P_set + dP_ov Q / Q_r for Q > 0, where
dP_ov = max(override P_set, open_drop): 3 % override at 5 GPM (Section 5.2), and a fully
open valve still drops about 0.35 MPa at full flow (Section B.4.1).  The valve opens only
for P > P_set, so it never drives flow backwards.

RV2 at the motor outlet: the outlet pressure while the motor turns forward is the valve's
pressure at the motor's flow; at rest it holds anything up to P_set (a relief valve resists
forward flow but cannot drive the motor backwards); turning backwards the motor would
draw from the tank line (P_m = 0).  RV1 and the test relief valve sit on the pump node.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record


def conductance(setting: float, override: float, rated_flow: float, open_drop: float) -> float:
    """Slope dQ/dP [m^3/(s Pa)] above the setting."""
    return rated_flow / max(override * setting, open_drop)


@jit
def flow(p: float, setting: float, k: float) -> float:
    """Relief flow Q = k (P - P_set) for P > P_set, else 0 [m^3/s]."""
    return k * (p - setting) if p > setting else 0.0


@jit
def outlet_pressure(q: float, setting: float, resistance: float) -> float:
    """RV2 upstream pressure for a forward flow q >= 0: P_set + q/k [Pa]; resistance = 1/k.  At
    q = 0 (a motor breaking away from rest) the valve holds its setting; backwards, 0 (tank)."""
    return setting + q * resistance if q >= 0.0 else 0.0


@jit
def load_outlet_pressure_tanh(q: float, setting: float, resistance: float, q_eps: float) -> float:
    """RV2's pressure with the closed/open switch regularised (reference integrator):
    s P_set + max(q, 0)/k, s = (1 + tanh(q/q_eps))/2, q_eps = D_m eps."""
    s = 0.5 * (1.0 + math.tanh(q / q_eps))
    return s * setting + max(q, 0.0) * resistance


@jit
def held_pressure(setting: float) -> float:
    """What the valve holds against a motor at rest: up to its setting [Pa]."""
    return setting


@jit
def valve_loss(p: float, q: float) -> float:
    """Power dropped across the valve to tank, P Q [W]."""
    return p * q


@jit
def load_power(p: float, q: float) -> float:
    """Power delivered to the load: RV2's pressure times the motor's flow [W] (= load torque x speed)."""
    return p * q


_COMMON = (
    Param("override", "relief.override", "1", "3 % override at 5 GPM (Section 5.2)"),
    Param("rated_flow", "relief.rated_flow", "m^3/s", "flow of the quoted override"),
    Param("open_drop", "relief.open_drop", "Pa", "drop of a fully open valve (Section B.4.1)"),
)


def _derive_k(v, opts):
    k = conductance(v["setting"], v["override"], v["rated_flow"], v["open_drop"])
    return {"k": k, "resistance": 1.0 / k}


def _stiffness_node(v, ctx):
    return [ctx.cap("p") / v["k"]]


def declare(opts: Options) -> Component:
    """A relief valve on a node (RV1, the test relief valve): Q = k (P - P_set) above the setting.

    The circuit names the key of its setting (``params = { setting = "relief.rv1_setting" }``).
    """
    return Component(
        "relief_valve",
        __doc__,
        (Param("setting", None, "Pa", "cracking pressure"),) + _COMMON,
        (),
        (Port("p", "pressure", "in", "Pa"), Port("q", "flow", "out", "m^3/s")),
        (Equation(flow, ("q",)),),
        records=(Record("q", "m^3/s"),),
        derive=_derive_k,
        derived=(Param("k", None, "m^3/(s*Pa)"), Param("resistance", None, "Pa*s/m^3")),
        stiffness=_stiffness_node,
        powers=Equation(valve_loss, ("loss_relief",)),
    )


def declare_load(opts: Options) -> Component:
    """RV2 at the motor outlet (Section 5.1.3): the pressure it makes at the motor's flow."""
    params: tuple[Param, ...] = (Param("setting", "load.backpressure", "Pa", "the load: RV2's setting"),) + _COMMON
    if opts.friction == "tanh":
        params += (
            Param("dm", "hydraulic_motor.displacement", "m^3/rad", "flow scale of the smoothing"),
            Param("eps", "solver.friction_smoothing", "rad/s", "tanh width"),
        )
        eq = Equation(load_outlet_pressure_tanh, ("p",))
    else:
        eq = Equation(outlet_pressure, ("p",))

    def derive(v, o):
        d = dict(_derive_k(v, o))
        if "dm" in v:
            d["q_eps"] = v["dm"] * v["eps"]
        return d

    derived: tuple[Param, ...] = (Param("k", None, "m^3/(s*Pa)"), Param("resistance", None, "Pa*s/m^3"))
    if opts.friction == "tanh":
        derived += (Param("q_eps", None, "m^3/s"),)
    return Component(
        "load_relief",
        declare_load.__doc__,
        params,
        (),
        (Port("q", "flow", "in", "m^3/s"), Port("p", "pressure", "out", "Pa"), Port("p_hold", "pressure", "out", "Pa")),
        (eq, Equation(held_pressure, ("p_hold",))),
        derive=derive,
        derived=derived,
        powers=Equation(load_power, ("out_load",)),
    )


@jit
def zero() -> float:
    """0 [Pa]: the tank line."""
    return 0.0


def declare_tank(opts: Options) -> Component:
    """The tank line: zero pressure, holds nothing."""
    return Component(
        "tank",
        declare_tank.__doc__,
        (),
        (),
        (Port("p", "pressure", "out", "Pa"), Port("p_hold", "pressure", "out", "Pa")),
        (Equation(zero, ("p",)), Equation(zero, ("p_hold",))),
    )


COMPONENTS = {"relief_valve": declare, "load_relief": declare_load, "tank": declare_tank}
