"""The hose wall on the lines between pump and motor: a viscoelastic compliance (a modelling
choice, docs/modelling.md; zero in the literal set, where Appendix D lumps rigid lines into V_m).

A standard linear solid, the usual model of a viscoelastic hose: the wall stores a volume V_w
that creeps after the pressure,
    tau_w dV_w/dt = C_w P - V_w,        and the node loses the flow dV_w/dt   (Eq D.9 + wall).
Slowly the node is softer (effective bulk modulus V/(V/beta + C_w)), quickly it has the fluid's
beta, and in between the wall dissipates: the loss tangent of the node's compliance peaks at
r/(2 sqrt(1 + r)) at omega tau_w = sqrt(1 + r), r = C_w beta/V, which damps the circuit's
hydraulic mode.  At t = 0 the wall is in equilibrium with the pressure, V_w = C_w P.
"""

from __future__ import annotations

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def creep(p: float, v: float, c_w: float, inv_tau: float) -> tuple[float, float]:
    """(dV_w/dt, flow taken from the node) [m^3/s]: both (C_w P - V_w)/tau_w."""
    d = (c_w * p - v) * inv_tau
    return d, d


@jit
def equilibrium(p: float, c_w: float) -> float:
    """V_w = C_w P [m^3]: the wall settled at pressure P."""
    return c_w * p


@jit
def hysteresis_loss(q: float, c_w: float, tau: float) -> float:
    """Power the creeping wall dissipates, (tau_w / C_w) (dV_w/dt)^2 [W] (0 for a rigid wall)."""
    if c_w == 0.0:
        return 0.0
    return tau / c_w * q * q


@jit
def stored_energy(v: float, c_w: float) -> float:
    """Elastic energy V_w^2 / (2 C_w) [J] (0 for a rigid wall)."""
    if c_w == 0.0:
        return 0.0
    return 0.5 * v * v / c_w


def _stiffness(v, ctx):
    if v["c_w"] > 0.0:
        # node + wall: the fast eigenvalue is -(1 + C_w beta/V)/tau_w
        return [1.0 / (v["inv_tau"] * (1.0 + v["c_w"] / ctx.cap("p")))]
    return []


def declare(opts: Options) -> Component:
    """The wall's stored volume V_w and the flow it takes from its node."""
    return Component(
        "hose_wall",
        __doc__,
        (Param("c_w", "line.wall_compliance", "m^3/Pa", "C_w"), Param("tau", "line.wall_lag", "s", "tau_w")),
        (State("v", "m^3", "stored volume V_w"),),
        (Port("p", "pressure", "in", "Pa"), Port("q", "flow", "out", "m^3/s")),
        (Equation(creep, ("d_v", "q")),),
        records=(Record("q", "m^3/s"), Record("v", "m^3")),
        derive=lambda v, o: {"inv_tau": 1.0 / v["tau"]},
        derived=(Param("inv_tau", None, "1/s"),),
        initial=Equation(equilibrium, ("v",)),
        stiffness=_stiffness,
        idle=lambda v: v["c_w"] == 0.0,
        powers=Equation(hysteresis_loss, ("loss_hysteresis",)),
        stored=Equation(stored_energy, ("e_elastic",)),
    )


COMPONENTS = {"hose_wall": declare}
