"""Sharp-edged orifices: the orifice equation with a laminar region, and a fixed orifice part.

Not on the thesis's rig: the restrictions of the valve-controlled and load-sensing circuits of
Chapter 1 (Figures 1.1, 1.13, 1.14).  The turbulent orifice equation (Merritt, Hydraulic
Control Systems, 1967, Chapter 3)

    Q = C_d A sqrt(2 dP / rho) = k sqrt(dP),      k = C_d A sqrt(2 / rho),

has an infinite slope dQ/dP at dP = 0; below a small laminar drop dP_lam the flow is taken
from the odd cubic that matches the square root in value and slope at dP_lam,

    Q = k sqrt(dP_lam) s (5 - s^2) / 4,          s = dP / dP_lam,

so Q(dP) is continuous with a continuous first derivative, finite at zero drop (the slope
there, 5 k / (4 sqrt(dP_lam)), is the orifice's laminar conductance).  The same function,
signed, serves a flow in either direction.  Every restriction of the Chapter 1 circuits
(the metering valves' lands, the load-sensing line's damping orifice) uses it.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record


@jit
def smooth_sqrt(dp: float, dp_lam: float) -> float:
    """sign(dP) sqrt(|dP|) [Pa^0.5], replaced below dP_lam by the cubic sqrt(dP_lam) s (5 - s^2)/4,
    s = |dP|/dP_lam, which matches the square root's value and slope at dP_lam (module docstring)."""
    a = abs(dp)
    if a >= dp_lam:
        r = math.sqrt(a)
    else:
        s = a / dp_lam
        r = math.sqrt(dp_lam) * s * (5.0 - s * s) * 0.25
    if dp < 0.0:
        return -r
    return r


@jit
def orifice_flow(dp: float, k: float, dp_lam: float) -> float:
    """The orifice equation Q = C_d A sqrt(2 dP/rho) = k sqrt(dP) with its laminar region [m^3/s]
    (Merritt 1967, Chapter 3); k = C_d A sqrt(2/rho) [m^3/(s Pa^0.5)], signed by dP."""
    return k * smooth_sqrt(dp, dp_lam)


@jit
def drop_for_flow(q: float, k: float, dp_lam: float) -> float:
    """The drop dP [Pa] that passes flow q through the orifice k: the inverse of
    :func:`orifice_flow` (q^2/k^2 above the laminar region; below it the cubic's root, by
    Newton's method from below, which converges monotonically on the concave cubic)."""
    a = abs(q)
    q_lam = k * math.sqrt(dp_lam)
    if a >= q_lam:
        dp = (a / k) * (a / k)
    else:
        y = a / q_lam
        s = 0.8 * y
        for _ in range(6):
            s = s + (y - s * (5.0 - s * s) * 0.25) / ((5.0 - 3.0 * s * s) * 0.25)
        dp = s * dp_lam
    if q < 0.0:
        return -dp
    return dp


@jit
def fixed_orifice(p_up: float, p_down: float, k: float, dp_lam: float) -> float:
    """Flow from ``p_up`` to ``p_down`` through a fixed orifice [m^3/s] (the orifice equation)."""
    return orifice_flow(p_up - p_down, k, dp_lam)


@jit
def orifice_loss(p_up: float, p_down: float, q: float) -> float:
    """Power dropped across the orifice, (P_up - P_down) Q [W]."""
    return (p_up - p_down) * q


def coefficient(discharge_coefficient: float, diameter: float, density: float) -> float:
    """k = C_d A sqrt(2/rho) [m^3/(s Pa^0.5)] of a round orifice of the given diameter."""
    return discharge_coefficient * 0.25 * math.pi * diameter**2 * math.sqrt(2.0 / density)


def _derive(v, opts):
    return {"k": coefficient(v["discharge_coefficient"], v["diameter"], v["density"])}


def _stiffness(v, ctx):
    # the laminar conductance against the smaller of the two nodes it joins
    g = 1.25 * v["k"] / math.sqrt(v["dp_lam"])
    caps = [c for c in (ctx.cap("p_up"), ctx.cap("p_down")) if c == c]
    return [min(caps) / g] if caps else []


def declare(opts: Options) -> Component:
    """A fixed round orifice between two pressures (the load-sensing line's damping orifice);
    the circuit names its keys (``params = { diameter = "ls_line.orifice_diameter", ... }``)."""
    params = (
        Param("diameter", "ls_line.orifice_diameter", "m", "orifice diameter d"),
        Param("discharge_coefficient", "ls_line.discharge_coefficient", "1", "C_d"),
        Param("density", "fluid.density", "kg/m^3", "rho"),
        Param("dp_lam", "ls_line.laminar_drop", "Pa", "laminar below"),
    )
    return Component(
        "orifice",
        __doc__,
        params,
        (),
        (
            Port("p_up", "pressure", "in", "Pa"),
            Port("p_down", "pressure", "in", "Pa"),
            Port("q", "flow", "out", "m^3/s", doc="flow from p_up to p_down"),
        ),
        (Equation(fixed_orifice, ("q",)),),
        records=(Record("q", "m^3/s"),),
        derive=_derive,
        derived=(Param("k", None, "m^3/(s*Pa^0.5)", "C_d A sqrt(2/rho)"),),
        stiffness=_stiffness,
        powers=Equation(orifice_loss, ("loss_orifice",)),
    )


def parameter_specs() -> list[dict]:
    """The parameter-set keys of the load-sensing line (its volume, the node's, and its orifice)."""
    return [
        dict(
            key="ls_line.volume",
            unit="m^3",
            symbol="V_ls",
            meaning="load-sensing line volume",
            lo=0.0,
            lo_open=True,
            hi=0.01,
            edge_unit="cm^3",
        ),
        dict(
            key="ls_line.orifice_diameter",
            unit="m",
            symbol="d",
            meaning="load-sensing line orifice diameter",
            lo=1e-5,
            hi=0.05,
            edge_unit="mm",
        ),
        dict(
            key="ls_line.discharge_coefficient",
            unit="",
            symbol="C_d",
            meaning="load-sensing line orifice discharge coefficient",
            lo=0.1,
            hi=1.0,
        ),
        dict(
            key="ls_line.laminar_drop",
            unit="Pa",
            symbol="dp_lam",
            meaning="load-sensing line orifice laminar below this drop",
            lo=1.0,
            hi=5e6,
            edge_unit="MPa",
        ),
    ]


COMPONENTS = {"orifice": declare}
