"""Gas-charged (bladder) accumulator on a node, through a line restriction.

Not on the thesis's rig: added for circuits that store energy (a modelling choice, its values
cited in the parameter file).  The gas follows a polytropic law (n = 1 isothermal, slow
cycles; n = 1.4 adiabatic, fast ones) from its precharge p_0 over the whole shell volume V_0:
    p_g = p_0 (V_0 / (V_0 - V_f))^n          for a stored oil volume V_f >= 0,
and the oil enters through the port's restriction, a sharp-edged orifice (Merritt 1967, 3.x)
    Q = C_d A sqrt(2 |P - p_g| / rho) sign(P - p_g),      laminar (linear) below dp_lam,
    dV_f/dt = Q.
Empty (V_f = 0) it cannot give oil: Q >= 0 there, and a step that would overshoot below
zero ends at V_f = 0, the overshoot booked so the accumulator's own balance closes.
At t = 0 it is in equilibrium with its node: p_g = P.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State
from .servo_valve import sqrt_drop


@jit
def gas_pressure(v_f: float, p_0: float, v_0: float, n: float) -> float:
    """p_g = p_0 (V_0/(V_0 - V_f))^n [Pa]; the precharge when empty."""
    if v_f <= 0.0:
        return p_0
    return p_0 * (v_0 / (v_0 - v_f)) ** n


@jit
def port_flow(p: float, p_gas: float, v_f: float, k_or: float, dp_lam: float) -> tuple[float, float]:
    """(dV_f/dt, flow taken from the node) [m^3/s] through the orifice; k_or = C_d A sqrt(2/rho)."""
    dp = p - p_gas
    if dp >= 0.0:
        q = k_or * sqrt_drop(dp, dp_lam)
    else:
        q = -k_or * sqrt_drop(-dp, dp_lam)
        if v_f <= 0.0:
            q = 0.0
    return q, q


@jit
def empty_floor(v_f: float) -> tuple[float, float]:
    """(V_f, overshoot booked [m^3]) at the end of a plant step."""
    if v_f < 0.0:
        return 0.0, -v_f
    return v_f, 0.0


@jit
def equilibrium(p: float, p_0: float, v_0: float, n: float) -> float:
    """V_f at which p_g = P [m^3] (empty below the precharge)."""
    if p <= p_0:
        return 0.0
    return v_0 * (1.0 - (p_0 / p) ** (1.0 / n))


@jit
def event_margin(v_f: float) -> float:
    """The stored volume [m^3]: empty at zero."""
    return v_f


@jit
def orifice_loss(p: float, p_gas: float, q: float) -> float:
    """Power dropped across the port's restriction, (P - p_g) Q [W]."""
    return (p - p_gas) * q


@jit
def gas_energy(v_f: float, p_0: float, v_0: float, n: float) -> float:
    """Energy stored in the gas by the oil volume V_f [J]: the polytropic work
    p_0 V_0^n ((V_0 - V_f)^(1-n) - V_0^(1-n)) / (n - 1), or p_0 V_0 ln(V_0/(V_0 - V_f)) for n = 1."""
    if n == 1.0:
        return p_0 * v_0 * math.log(v_0 / (v_0 - v_f))
    return p_0 * v_0**n * ((v_0 - v_f) ** (1.0 - n) - v_0 ** (1.0 - n)) / (n - 1.0)


def _derive(v, o):
    area = 0.25 * math.pi * v["port_diameter"] ** 2
    return {"k_or": v["discharge_coefficient"] * area * math.sqrt(2.0 / v["density"])}


def _stiffness(v, ctx):
    # the laminar conductance of the port against the node's capacitance (the gas is softer)
    k_lam = v["k_or"] / math.sqrt(v["dp_lam"])
    return [ctx.cap("p") / k_lam]


def declare(opts: Options) -> Component:
    """Stored oil volume V_f, the gas pressure and the port's flow."""
    params = (
        Param("p_0", "accumulator.precharge_pressure", "Pa", "gas precharge p_0"),
        Param("v_0", "accumulator.volume", "m^3", "shell (gas) volume V_0"),
        Param("n", "accumulator.polytropic_index", "1", "1 isothermal ... 1.4 adiabatic"),
        Param("discharge_coefficient", "accumulator.discharge_coefficient", "1", "orifice C_d"),
        Param("port_diameter", "accumulator.port_diameter", "m", "orifice diameter"),
        Param("density", "fluid.density", "kg/m^3", "oil density rho"),
        Param("dp_lam", "accumulator.laminar_drop", "Pa", "laminar below"),
    )
    return Component(
        "accumulator",
        __doc__,
        params,
        (State("v_f", "m^3", "stored oil volume"),),
        (Port("p", "pressure", "in", "Pa"), Port("q", "flow", "out", "m^3/s")),
        (Equation(gas_pressure, ("p_gas",)), Equation(port_flow, ("d_v_f", "q"))),
        (),
        Equation(empty_floor, ("v_f", "v_clip")),
        books=("v_clip",),
        records=(Record("q", "m^3/s"), Record("v_f", "m^3"), Record("p_gas", "Pa")),
        derive=_derive,
        derived=(Param("k_or", None, "m^3/(s*Pa^0.5)"),),
        initial=Equation(equilibrium, ("v_f",)),
        stiffness=_stiffness,
        events=Equation(event_margin, ("m_empty",)),
        powers=Equation(orifice_loss, ("loss_orifice",)),
        stored=Equation(gas_energy, ("e_gas",)),
    )


def parameter_specs() -> list[dict]:
    """The parameter-set keys this component adds: key, SI unit, symbol, meaning, bounds, the
    unit shown to users."""
    return [
        dict(
            key="accumulator.precharge_pressure",
            unit="Pa",
            symbol="p_0",
            meaning="gas precharge pressure",
            lo=1e5,
            hi=50e6,
            edge_unit="MPa",
        ),
        dict(
            key="accumulator.volume",
            unit="m^3",
            symbol="V_0",
            meaning="shell (gas) volume",
            lo=1e-6,
            hi=1.0,
            edge_unit="l",
        ),
        dict(
            key="accumulator.polytropic_index",
            unit="",
            symbol="n",
            meaning="polytropic index of the gas",
            lo=1.0,
            hi=1.67,
        ),
        dict(
            key="accumulator.discharge_coefficient",
            unit="",
            symbol="C_d",
            meaning="port orifice discharge coefficient",
            lo=0.1,
            hi=1.0,
        ),
        dict(
            key="accumulator.port_diameter",
            unit="m",
            symbol="d",
            meaning="port orifice diameter",
            lo=1e-4,
            hi=0.1,
            edge_unit="mm",
        ),
        dict(
            key="accumulator.laminar_drop",
            unit="Pa",
            symbol="dp_lam",
            meaning="port laminar below this drop",
            lo=1.0,
            hi=5e6,
            edge_unit="MPa",
        ),
        dict(key="fluid.density", unit="kg/m^3", symbol="rho", meaning="oil density", lo=500.0, hi=1500.0),
    ]


COMPONENTS = {"accumulator": declare}
