"""Load-sensing unloading valve: the variable-pressure supply of Figure 1.1(b).

Not on the thesis's rig.  "Flow from the pump not required by the load is diverted to tank at
a pressure, 70-140 kPa higher than the load pressure via the load sensing unloading valve ...
the 'effective' relief valve setting (via the unloading valve) is always 70-140 kPa above the
load pressure" (Section 1.2.1).  Modelled as the rig's relief valves are (components/
relief_valve.py, Section 5.2): a spring-set spool that opens in proportion to the pressure
above its setting, here the load pressure P_LS plus the margin dP_m,

    Q = Q_r x,   tau_u x' = max((P - P_LS - dP_m) / (o dP_m), 0) - x,

o the override (the pressure rise above the setting, as a fraction of the margin, at the rated
flow Q_r), x the spool's opening as a fraction of the rated flow's, tau_u the spool's lag (its
damping orifice): at steady state Q = k (P - P_LS - dP_m) above the effective setting,
k = Q_r / (o dP_m).  (A valve this flat, a few kPa from crack to full flow, on the pump's small
chamber would otherwise make the pump's pressure a mode of a fraction of a microsecond; its
spool's lag with the metering valve's conductance damps it.)  The valve sits at the directional valve's load-sensing port: it reads the motor
line's pressure directly (a short line, no filter).  Energy: the diverted flow's P Q.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def spool_rate(x: float, p: float, p_ls: float, margin: float, inv_band: float, inv_tau: float) -> float:
    """x' = (max((P - P_LS - dP_m)/(o dP_m), 0) - x)/tau_u [1/s]: the spool's lag."""
    return (max((p - p_ls - margin) * inv_band, 0.0) - x) * inv_tau


@jit
def unloading_flow(x: float, rated_flow: float) -> float:
    """Q = Q_r x [m^3/s] (a closed spool passes nothing)."""
    return rated_flow * max(x, 0.0)


@jit
def unloading_loss(p: float, q: float) -> float:
    """Power dumped through the valve to tank, P Q [W]."""
    return p * q


def _stiffness(v, ctx):
    # the spool's lag, and the mode it forms with the node: 1/w_n = sqrt(C tau_u / k)
    return [v["tau"], math.sqrt(ctx.cap("p") * v["tau"] / v["k"])]


def declare(opts: Options) -> Component:
    """The unloading valve from the pump's node to tank, set the margin above the load pressure."""
    params = (
        Param("margin", "unloading_valve.margin", "Pa", "dP_m above the load pressure (Section 1.2.1)"),
        Param("override", "unloading_valve.override", "1", "pressure rise at the rated flow / dP_m"),
        Param("rated_flow", "unloading_valve.rated_flow", "m^3/s", "Q_r of the quoted override"),
        Param("tau", "unloading_valve.spool_lag", "s", "tau_u"),
    )
    return Component(
        "unloading_valve",
        __doc__,
        params,
        (State("x", "1", "spool opening, 1 = the rated flow"),),
        (
            Port("p", "pressure", "in", "Pa", doc="the pump's node"),
            Port("p_ls", "pressure", "in", "Pa", doc="the load pressure (load-sensing port)"),
            Port("q", "flow", "out", "m^3/s", doc="flow diverted to tank"),
        ),
        (Equation(spool_rate, ("d_x",)), Equation(unloading_flow, ("q",))),
        records=(Record("q", "m^3/s"), Record("x", "1")),
        derive=lambda v, o: {
            "k": v["rated_flow"] / (v["override"] * v["margin"]),
            "inv_band": 1.0 / (v["override"] * v["margin"]),
            "inv_tau": 1.0 / v["tau"],
        },
        derived=(
            Param("k", None, "m^3/(s*Pa)", "steady slope above the setting"),
            Param("inv_band", None, "1/Pa", "1/(o dP_m)"),
            Param("inv_tau", None, "1/s"),
        ),
        stiffness=_stiffness,
        powers=Equation(unloading_loss, ("loss_unloading",)),
    )


def parameter_specs() -> list[dict]:
    """The parameter-set keys the unloading valve adds."""
    return [
        dict(
            key="unloading_valve.margin",
            unit="Pa",
            symbol="dP_m",
            meaning="unloading valve: margin above the load pressure",
            lo=0.0,
            lo_open=True,
            hi=10e6,
            edge_unit="kPa",
        ),
        dict(
            key="unloading_valve.override",
            unit="",
            symbol="o",
            meaning="unloading valve: pressure rise at the rated flow, fraction of the margin",
            lo=1e-4,
            hi=1.0,
        ),
        dict(
            key="unloading_valve.rated_flow",
            unit="m^3/s",
            symbol="Q_r",
            meaning="unloading valve: flow of the quoted override",
            lo=1e-6,
            hi=0.1,
            edge_unit="l/min",
        ),
        dict(
            key="unloading_valve.spool_lag",
            unit="s",
            symbol="tau_u",
            meaning="unloading valve: spool time constant",
            lo=1e-5,
            hi=1.0,
            edge_unit="ms",
        ),
    ]


COMPONENTS = {"unloading_valve": declare}
