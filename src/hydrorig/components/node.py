"""The pressure node: pump, motor inlet and valve at one pressure (Appendix D.3).

(V_p + V_m)/beta_e dP/dt = Q_pump - C_t P - D_m omega_m - Q_v - Q_relief  (Eqs B.16, D.6, D.8, D.9)
The pressure cannot fall below zero (cavitation floor): when it would, the engine holds it
at zero and books the missing volume as cavitation flow.
"""

from __future__ import annotations

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def pressure_rate(q_net: float, gain: float) -> float:
    """dP/dt = (beta/V) q_net [Pa/s] (Eq D.9 rearranged); gain = beta/V [Pa/m^3]."""
    return gain * q_net


@jit
def rate(q_in: float, q_out: float, gain: float) -> float:
    """dP/dt [Pa/s] from the node's inflows and outflows (Eq D.9)."""
    return pressure_rate(q_in - q_out, gain)


@jit
def floor(pressure: float) -> float:
    """The pressure the connected parts see [Pa]: not below zero."""
    return max(pressure, 0.0)


@jit
def cavitation_floor(pressure: float, cap: float) -> tuple[float, float]:
    """(P, V_cav) at the end of a plant step: a pressure below zero is set to zero and the missing
    volume -P V/beta [m^3] is booked as cavitation (so the flow balance closes exactly)."""
    if pressure < 0.0:
        return 0.0, -pressure * cap
    return pressure, 0.0


@jit
def event_margin(pressure: float) -> float:
    """The pressure [Pa]: the cavitation floor is reached at zero."""
    return pressure


@jit
def stored_energy(pressure: float, cap: float) -> float:
    """Compression energy (V/beta) P^2 / 2 [J]."""
    return 0.5 * cap * pressure * pressure


def declare(opts: Options) -> Component:
    """A pressure node: one pressure over a volume of oil (the circuit names the volumes)."""
    params = (
        Param("volume", None, "m^3", "the volumes lumped on the node (the circuit names their keys)"),
        Param("beta", "fluid.bulk_modulus", "Pa", "effective bulk modulus beta_e"),
    )
    return Component(
        "node",
        __doc__,
        params,
        (State("pressure", "Pa"),),
        (
            Port("q_in", "flow", "in", "m^3/s", many=True, doc="flows into the node"),
            Port("q_out", "flow", "in", "m^3/s", many=True, doc="flows out of the node"),
            Port("p", "pressure", "out", "Pa"),
        ),
        (Equation(rate, ("d_pressure",)), Equation(floor, ("p",))),
        (),
        Equation(cavitation_floor, ("pressure", "v_cav")),
        books=("v_cav",),
        records=(Record("pressure", "Pa"),),
        derive=lambda v, o: {"gain": v["beta"] / v["volume"], "cap": v["volume"] / v["beta"]},
        derived=(Param("gain", None, "Pa/m^3"), Param("cap", None, "m^3/Pa")),
        events=Equation(event_margin, ("m_floor",)),
        stored=Equation(stored_energy, ("e_compression",)),
    )


COMPONENTS = {"node": declare}
