"""Fixed displacement hydraulic motor with its load (Appendix D.2).

Flow: Q_m = D_m omega + C_m P + (V_m/beta) dP/dt        (Eq D.6)
Torque: (P - P_m) D_m = J omega' + B_m omega + sgn(omega) T_fm   (Eq D.7)
Stick-slip (Figure D.3): at rest the motor stays stopped until the driving torque exceeds
the static friction T_sm (3.28 Nm); moving, Coulomb friction T_fm acts.  The outlet pressure
P_m comes from the load relief valve RV2 (relief_valve.outlet_pressure).  The flywheel of
Section 5.3 adds its inertia to J.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def displacement_flow(omega: float, dm: float) -> float:
    """D_m omega [m^3/s] (Eq D.6)."""
    return dm * omega


@jit
def leakage(p_in: float, c_m: float) -> float:
    """C_m P [m^3/s] (Eq D.6, leakages lumped on the inlet pressure)."""
    return c_m * p_in


@jit
def torque_without_friction(p: float, p_out: float, omega: float, dm: float, bm: float) -> float:
    """(P - P_m) D_m - B_m omega [N m] (Eq D.7 without the Coulomb term)."""
    return (p - p_out) * dm - bm * omega


@jit
def rates_exact(
    omega: float, p_in: float, p_out: float, t_rip: float, mode: float, dm: float, bm: float, t_fm: float, inv_j: float
) -> tuple[float, float]:
    """(angle', omega') [rad/s, rad/s^2] with the friction mode held over the step (Eq D.7);
    ``t_rip`` [N m] the ripple torque (components/ripple.py).  Stuck (mode 0): omega' = 0."""
    t_m = torque_without_friction(p_in, p_out, omega, dm, bm) + t_rip
    if mode != 0.0:
        return omega, (t_m - mode * t_fm) * inv_j
    return omega, 0.0


@jit
def rates_tanh(
    omega: float, p_in: float, p_out: float, t_rip: float, dm: float, bm: float, t_fm: float, eps: float, inv_j: float
) -> tuple[float, float]:
    """(angle', omega') with Coulomb friction regularised as T_fm tanh(omega/eps)."""
    t_m = torque_without_friction(p_in, p_out, omega, dm, bm) + t_rip
    return omega, (t_m - t_fm * math.tanh(omega / eps)) * inv_j


@jit
def friction_mode(omega: float, p_in: float, p_hold: float, dm: float, t_s: float) -> float:
    """Mode for the next plant step: at rest the motor breaks away only when the torque of the
    pressure difference against what the outlet holds (RV2's setting) exceeds T_sm (Figure D.3)."""
    if omega > 0.0:
        return 1.0
    if omega < 0.0:
        return -1.0
    if (p_in - p_hold) * dm > t_s:
        return 1.0
    return 0.0


@jit
def end_of_step_exact(omega: float, mode: float) -> float:
    """A slide that would reverse ends at rest."""
    if mode != 0.0 and omega * mode < 0.0:
        return 0.0
    return omega


@jit
def event_margins(omega: float, p_in: float, p_hold: float, mode: float, dm: float, t_s: float) -> tuple[float, float]:
    """(slide, break-away) margins: the speed in the slide's direction; T_sm minus the torque of
    the pressure difference on a motor at rest."""
    slide = omega * mode if mode != 0.0 else 1.0
    stick = t_s - (p_in - p_hold) * dm if mode == 0.0 else 1.0
    return slide, stick


@jit
def power_terms_exact(
    omega: float, p_in: float, t_rip: float, mode: float, bm: float, t_fm: float, c_m: float
) -> tuple[float, float, float, float]:
    """(ripple torque's power, viscous loss B_m omega^2, Coulomb loss T_fm |omega|, leakage loss
    C_m P^2) [W] (Eqs D.6, D.7)."""
    return t_rip * omega, bm * omega * omega, mode * t_fm * omega, c_m * p_in * p_in


@jit
def power_terms_tanh(
    omega: float, p_in: float, t_rip: float, bm: float, t_fm: float, c_m: float, eps: float
) -> tuple[float, float, float, float]:
    """As power_terms_exact with the regularised Coulomb friction."""
    return t_rip * omega, bm * omega * omega, t_fm * math.tanh(omega / eps) * omega, c_m * p_in * p_in


@jit
def stored_energy(omega: float, j: float) -> float:
    """Kinetic energy J omega^2 / 2 [J] (flywheel included)."""
    return 0.5 * j * omega * omega


def _derive(v, opts):
    jm = v["j_motor"] + (v["j_flywheel"] if opts.scenario is not None and opts.scenario.flywheel else 0.0)
    return {"inv_j": 1.0 / jm, "t_s": max(v["t_static"], v["t_fm"]), "j": jm}


def _stiffness(v, ctx):
    out = []
    if ctx.friction == "tanh":
        slope = v["t_fm"] + 0.5 * ctx.peer("p_out", "setting", 0.0) * v["dm"]
        out.append(v["j"] * v["eps"] / max(slope, 1e-12))
    k = ctx.peer("p_out", "k", 0.0)
    if k > 0.0:
        out.append(v["j"] * k / v["dm"] ** 2)  # speed through the load valve's override slope
    return out


def declare(opts: Options) -> Component:
    """Fixed-displacement motor: speed and shaft angle (Eqs D.6, D.7, Figure D.3)."""
    params = (
        Param("dm", "hydraulic_motor.displacement", "m^3/rad", "D_m"),
        Param("j_motor", "hydraulic_motor.inertia", "kg*m^2", "J (Eq D.7)"),
        Param("j_flywheel", "hydraulic_motor.flywheel_inertia", "kg*m^2", "added with load.flywheel (Section 5.3)"),
        Param("bm", "hydraulic_motor.viscous", "N*m*s/rad", "B_m"),
        Param("t_fm", "hydraulic_motor.coulomb", "N*m", "T_fm"),
        Param("t_static", "hydraulic_motor.static_friction", "N*m", "T_sm (Figure D.3)"),
        Param("c_m", "hydraulic_motor.leakage", "m^3/(s*Pa)", "C_m (Eq D.6)"),
        Param("eps", "solver.friction_smoothing", "rad/s", "tanh friction width"),
    )
    derived = (Param("inv_j", None, "1/(kg*m^2)"), Param("t_s", None, "N*m"), Param("j", None, "kg*m^2"))
    ports = (
        Port("p_in", "pressure", "in", "Pa"),
        Port("p_out", "pressure", "in", "Pa", doc="outlet (RV2 or tank)"),
        Port("p_hold", "pressure", "in", "Pa", doc="what the outlet holds at rest"),
        Port("t_rip", "torque", "in", "N*m", default=0.0, doc="ripple torque (engine)"),
        Port("q", "flow", "out", "m^3/s", doc="displacement flow D_m omega"),
        Port("q_leak", "flow", "out", "m^3/s", doc="leakage C_m P"),
        Port("q_out", "flow", "out", "m^3/s", doc="flow into the outlet"),
        Port("omega", "speed", "out", "rad/s", state="omega"),
        Port("angle", "angle", "out", "rad", state="angle"),
    )
    eqs = [Equation(displacement_flow, ("q",)), Equation(leakage, ("q_leak",)), Equation(displacement_flow, ("q_out",))]
    if opts.friction == "tanh":
        eqs.append(Equation(rates_tanh, ("d_angle", "d_omega")))
        held: tuple[Equation, ...] = ()
        after = None
    else:
        eqs.append(Equation(rates_exact, ("d_angle", "d_omega")))
        held = (Equation(friction_mode, ("mode",)),)
        after = Equation(end_of_step_exact, ("omega",))
    return Component(
        "hydraulic_motor",
        __doc__,
        params,
        (State("omega", "rad/s"), State("angle", "rad")),
        ports,
        tuple(eqs),
        held,
        after,
        records=(Record("omega", "rad/s"), Record("angle", "rad"), Record("q", "m^3/s"), Record("q_leak", "m^3/s")),
        derive=_derive,
        derived=derived,
        stiffness=_stiffness,
        events=Equation(event_margins, ("m_slide", "m_stick")) if opts.friction != "tanh" else None,
        powers=Equation(
            power_terms_tanh if opts.friction == "tanh" else power_terms_exact,
            ("in_ripple_torque", "loss_viscous", "loss_coulomb", "loss_leakage"),
        ),
        stored=Equation(stored_energy, ("e_kinetic",)),
    )


COMPONENTS = {"hydraulic_motor": declare}
