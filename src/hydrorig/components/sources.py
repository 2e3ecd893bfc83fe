"""Flow sources other than the pump: the motor test's needle valve and a prescribed flow.

- Needle valve (Section D.2): a relief-held supply at ``bench.supply_pressure`` P_s feeding the
  motor through a needle valve whose opening u (0-1) is the command,
  Q = min(u C_n sqrt(P_s - P), Q_pump,max); fully open it passes the pump's full flow with
  10 % of the supply pressure across it (a modelling choice).
- Prescribed flow (Section 4.3.2): the pump replaced by a source delivering u [m^3/s] of motor
  flow plus the circuit's leakage at P, so the bypass loop sees a flow it cannot change; the
  pump's own leakage C_tp P still leaves the node.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record
from .pump import flow_coefficient, leakage
from .servo_valve import sqrt_drop


@jit
def needle_flow(u: float, p: float, p_supply: float, c_n: float, dp_lam: float, q_max: float) -> float:
    """Q = min(u C_n sqrt(P_s - P), Q_max) [m^3/s] (laminar near zero drop)."""
    return min(u * c_n * sqrt_drop(max(p_supply - p, 0.0), dp_lam), q_max)


@jit
def prescribed_flow(u: float, p: float, c_tp: float, c_m: float, q_mult: float) -> float:
    """(u + (C_tp + C_m) P) times the ripple factor [m^3/s]."""
    return (u + (c_tp + c_m) * p) * q_mult


@jit
def needle_powers(p: float, q: float, p_supply: float) -> tuple[float, float]:
    """(supply power P_s Q, needle drop loss (P_s - P) Q) [W]."""
    return p_supply * q, (p_supply - p) * q


@jit
def source_powers(p: float, q: float, q_leak: float) -> tuple[float, float]:
    """(source power P Q, leakage loss P Q_leak) [W]."""
    return p * q, p * q_leak


def _needle_derive(v, o):
    qmax = flow_coefficient(v["speed"], v["n_pistons"], v["piston_area"], v["pitch_radius"]) * math.tan(v["th_max"])
    return {"q_max": qmax, "c_n": qmax / math.sqrt(max(0.1 * v["p_supply"], 1e5))}


def declare_needle(opts: Options) -> Component:
    """Needle valve from a held supply (Section D.2)."""
    params = (
        Param("p_supply", "bench.supply_pressure", "Pa", "supply held by the relief valve"),
        Param("dp_lam", "servo_valve.laminar_drop", "Pa", "laminar below"),
        Param("speed", "pump.speed", "rad/s", "for the pump's maximum flow"),
        Param("n_pistons", "pump.n_pistons", "1", ""),
        Param("piston_area", "pump.piston_area", "m^2", ""),
        Param("pitch_radius", "pump.pitch_radius", "m", ""),
        Param("th_max", "swashplate.max_angle", "rad", ""),
    )
    return Component(
        "needle_valve",
        declare_needle.__doc__,
        params,
        (),
        (
            Port("u", "command", "in", "1", doc="opening 0-1"),
            Port("p", "pressure", "in", "Pa"),
            Port("q", "flow", "out", "m^3/s"),
        ),
        (Equation(needle_flow, ("q",)),),
        records=(Record("q", "m^3/s"),),
        derive=_needle_derive,
        derived=(Param("q_max", None, "m^3/s"), Param("c_n", None, "m^3/(s*Pa^0.5)")),
        powers=Equation(needle_powers, ("in_supply", "loss_needle")),
    )


def declare_prescribed(opts: Options) -> Component:
    """Prescribed pump flow (Section 4.3.2) with the pump's leakage."""
    params = (
        Param("c_tp", "pump.leakage", "m^3/(s*Pa)", "C_tp"),
        Param("c_m", "hydraulic_motor.leakage", "m^3/(s*Pa)", "C_m"),
        Param("speed", "pump.speed", "rad/s", "the replaced pump's, for its K_p"),
        Param("n_pistons", "pump.n_pistons", "1", ""),
        Param("piston_area", "pump.piston_area", "m^2", ""),
        Param("pitch_radius", "pump.pitch_radius", "m", ""),
    )
    return Component(
        "flow_source",
        declare_prescribed.__doc__,
        params,
        (),
        (
            Port("u", "command", "in", "m^3/s", doc="motor flow to deliver"),
            Port("p", "pressure", "in", "Pa"),
            Port("q_mult", "factor", "in", "1", default=1.0, doc="ripple factor (engine)"),
            Port("q", "flow", "out", "m^3/s"),
            Port("q_leak", "flow", "out", "m^3/s"),
        ),
        (Equation(prescribed_flow, ("q",)), Equation(leakage, ("q_leak",))),
        records=(Record("q", "m^3/s"), Record("q_leak", "m^3/s")),
        derive=lambda v, o: {"kq": flow_coefficient(v["speed"], v["n_pistons"], v["piston_area"], v["pitch_radius"])},
        derived=(Param("kq", None, "m^3/s", "K_p of the replaced pump (the held yoke's flow)"),),
        powers=Equation(source_powers, ("in_source", "loss_leakage")),
    )


COMPONENTS = {"needle_valve": declare_needle, "flow_source": declare_prescribed}
