"""Swashplate yoke on the shaft it shares with the DC motor rotor (Appendix B.2.2).

J theta'' = T_d + T_p + T_r - T_f  (Eq B.8) with
T_p = K_p1 P - K_p2 P theta        (Eq B.10, B.24)
T_r = -S_1 - S_2 theta             (Eq B.11, B.25)
T_f = sgn(omega) T_fc + B omega    (Eq B.9)
J = J_p + J_d and B = B_p + B_d: the DC motor rotor turns with the yoke (Eq B.3 with
T_dl the yoke's reaction).  Stiction is neglected, as the thesis does (B.2.2).
Hard stops at min_angle and max_angle are inelastic (the velocity into the stop is removed).
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def pressure_torque(p: float, theta: float, kp1: float, kp2: float) -> float:
    """T_p = (K_p1 - K_p2 theta) P [N m] (Eq B.10); P [Pa], theta [rad]."""
    return (kp1 - kp2 * theta) * p


@jit
def rotation_torque(theta: float, s1: float, s2: float) -> float:
    """T_r = -S_1 - S_2 theta [N m] (Eq B.11)."""
    return -s1 - s2 * theta


@jit
def applied_torque(
    current: float, p: float, theta: float, kt: float, s1: float, s2: float, kp1: float, kp2: float
) -> float:
    """Every torque on the yoke except friction and damping: K_t i + T_p + T_r [N m] (Eq B.3, B.7)."""
    return kt * current + pressure_torque(p, theta, kp1, kp2) + rotation_torque(theta, s1, s2)


@jit
def yoke_torque(
    theta: float, omega: float, torque: float, p: float, s1: float, s2: float, kp1: float, kp2: float, b: float
) -> float:
    """Every torque on the yoke but Coulomb friction: T_d + T_p + T_r - B omega [N m] (Eqs B.8, B.10, B.11)."""
    return torque + pressure_torque(p, theta, kp1, kp2) + rotation_torque(theta, s1, s2) - b * omega


@jit
def rates_exact(
    theta: float,
    omega: float,
    torque: float,
    p: float,
    mode: float,
    s1: float,
    s2: float,
    kp1: float,
    kp2: float,
    b: float,
    t_fc: float,
    inv_j: float,
) -> tuple[float, float]:
    """(theta', omega') [rad/s, rad/s^2] with the friction mode held over the step (Eq B.8):
    J omega' = T_d + T_p + T_r - B omega - mode T_fc; stuck (mode 0): both zero."""
    t_ext = yoke_torque(theta, omega, torque, p, s1, s2, kp1, kp2, b)
    if mode != 0.0:
        return omega, (t_ext - mode * t_fc) * inv_j
    return 0.0, 0.0


@jit
def rates_tanh(
    theta: float,
    omega: float,
    torque: float,
    p: float,
    s1: float,
    s2: float,
    kp1: float,
    kp2: float,
    b: float,
    t_fc: float,
    eps: float,
    inv_j: float,
) -> tuple[float, float]:
    """(theta', omega') with Coulomb friction regularised as T_fc tanh(omega/eps) (Eq B.9)."""
    t_ext = yoke_torque(theta, omega, torque, p, s1, s2, kp1, kp2, b)
    return omega, (t_ext - t_fc * math.tanh(omega / eps)) * inv_j


@jit
def friction_mode(
    theta: float,
    omega: float,
    torque: float,
    p: float,
    s1: float,
    s2: float,
    kp1: float,
    kp2: float,
    b: float,
    t_fc: float,
    th_min: float,
    th_max: float,
) -> tuple[float, float]:
    """(mode, omega) for the next plant step: +1/-1 sliding, 0 stuck or pinned at a stop
    (Karnopp-style: at rest the yoke breaks away only when the driving torque exceeds T_fc);
    a stuck yoke's speed is zero."""
    if omega > 0.0:
        return 1.0, omega
    if omega < 0.0:
        return -1.0, omega
    t = yoke_torque(theta, omega, torque, p, s1, s2, kp1, kp2, b)
    if theta >= th_max and t > 0.0:
        return 0.0, 0.0
    if theta <= th_min and t < 0.0:
        return 0.0, 0.0
    if t > t_fc:
        return 1.0, omega
    if t < -t_fc:
        return -1.0, omega
    return 0.0, 0.0


@jit
def end_of_step_exact(theta: float, omega: float, mode: float, th_min: float, th_max: float) -> tuple[float, float]:
    """A slide that would reverse ends at rest; the hard stops are inelastic (Section B.2.2)."""
    if mode != 0.0 and omega * mode < 0.0:
        omega = 0.0
    return end_of_step_stops(theta, omega, th_min, th_max)


@jit
def end_of_step_stops(theta: float, omega: float, th_min: float, th_max: float) -> tuple[float, float]:
    """The inelastic hard stops only (regularised friction has no slide to end)."""
    if theta > th_max:
        theta = th_max
        if omega > 0.0:
            omega = 0.0
    elif theta < th_min:
        theta = th_min
        if omega < 0.0:
            omega = 0.0
    return theta, omega


@jit
def event_margins(
    theta: float,
    omega: float,
    torque: float,
    p: float,
    mode: float,
    s1: float,
    s2: float,
    kp1: float,
    kp2: float,
    b: float,
    t_fc: float,
    th_min: float,
    th_max: float,
) -> tuple[float, float, float, float]:
    """(slide, upper stop, lower stop, break-away) margins: the slide's speed in its direction,
    the distances to the stops, and how far the torque on a stuck yoke is from T_fc."""
    slide = omega * mode if mode != 0.0 else 1.0
    stick = 1.0
    if mode == 0.0 and th_min < theta < th_max:
        t = yoke_torque(theta, omega, torque, p, s1, s2, kp1, kp2, b)
        stick = t_fc - abs(t)
    return slide, th_max - theta, theta - th_min, stick


@jit
def power_terms_exact(
    theta: float, omega: float, p: float, mode: float, kp1: float, kp2: float, b: float, t_fc: float
) -> tuple[float, float, float]:
    """(pressure torque's power T_p omega, viscous loss B omega^2, Coulomb loss T_fc |omega|) [W]:
    the pressure torque of Eq B.10 acts on the yoke without a counterpart in the pump's flow
    equation, so its work enters the account as an input."""
    return pressure_torque(p, theta, kp1, kp2) * omega, b * omega * omega, mode * t_fc * omega


@jit
def power_terms_tanh(
    theta: float, omega: float, p: float, kp1: float, kp2: float, b: float, t_fc: float, eps: float
) -> tuple[float, float, float]:
    """As power_terms_exact with the regularised Coulomb friction."""
    return pressure_torque(p, theta, kp1, kp2) * omega, b * omega * omega, t_fc * math.tanh(omega / eps) * omega


@jit
def stored_energy(theta: float, omega: float, j: float, s1: float, s2: float) -> tuple[float, float]:
    """(kinetic J omega^2/2, rotation-torque potential S_1 theta + S_2 theta^2/2) [J] (Eq B.11)."""
    return 0.5 * j * omega * omega, s1 * theta + 0.5 * s2 * theta * theta


def _derive(v, opts):
    return {
        "inv_j": 1.0 / v["j"],
        "kp1": v["kp1_table"] * v["pressure_torque_scale"],
        "kp2": v["kp2_table"] * v["pressure_torque_scale"],
    }


def _stiffness(v, ctx):
    if ctx.friction == "tanh":
        return [v["j"] * v["eps"] / max(v["t_fc"], 1e-12)]
    return []


def declare(opts: Options) -> Component:
    """The yoke with the DC motor rotor on its shaft: angle and speed (Eqs B.7-B.11)."""
    params = (
        Param("j", ("swashplate.inertia", "dc_motor.inertia"), "kg*m^2", "J = J_p + J_d (rotor on the yoke's shaft)"),
        Param("b", ("swashplate.viscous", "dc_motor.viscous"), "N*m*s/rad", "B = B_p + B_d"),
        Param("t_fc", "swashplate.coulomb", "N*m", "Coulomb friction T_fc (Eq B.9)"),
        Param("s1", "swashplate.s1", "N*m", "Eq B.11"),
        Param("s2", "swashplate.s2", "N*m/rad", "Eq B.11"),
        Param("kp1_table", "swashplate.kp1", "N*m/Pa", "Eq B.10 (Table B.1)"),
        Param("kp2_table", "swashplate.kp2", "N*m/(Pa*rad)", "Eq B.10 (Table B.1)"),
        Param("pressure_torque_scale", "swashplate.pressure_torque_scale", "1", "multiplies K_p1, K_p2"),
        Param("th_min", "swashplate.min_angle", "rad", "stop"),
        Param("th_max", "swashplate.max_angle", "rad", "stop"),
        Param("eps", "solver.friction_smoothing", "rad/s", "tanh friction width"),
    )
    derived = (Param("inv_j", None, "1/(kg*m^2)"), Param("kp1", None, "N*m/Pa"), Param("kp2", None, "N*m/(Pa*rad)"))
    ports = (
        Port("torque", "torque", "in", "N*m", doc="drive torque K_t i (Eq B.3)"),
        Port("p", "pressure", "in", "Pa", doc="pump pressure on the yoke (Eq B.10)"),
        Port("theta", "angle", "out", "rad", state="theta"),
        Port("omega", "speed", "out", "rad/s", state="omega"),
    )
    if opts.friction == "tanh":
        eqs = (Equation(rates_tanh, ("d_theta", "d_omega")),)
        held: tuple[Equation, ...] = ()
        after = Equation(end_of_step_stops, ("theta", "omega"))
    else:
        eqs = (Equation(rates_exact, ("d_theta", "d_omega")),)
        held = (Equation(friction_mode, ("mode", "omega")),)
        after = Equation(end_of_step_exact, ("theta", "omega"))
    return Component(
        "swashplate",
        __doc__,
        params,
        (State("theta", "rad"), State("omega", "rad/s")),
        ports,
        eqs,
        held,
        after,
        records=(Record("theta", "rad"), Record("omega", "rad/s")),
        derive=_derive,
        derived=derived,
        stiffness=_stiffness,
        events=Equation(event_margins, ("m_slide", "m_upper", "m_lower", "m_stick"))
        if opts.friction != "tanh"
        else None,
        powers=Equation(
            power_terms_tanh if opts.friction == "tanh" else power_terms_exact,
            ("in_pressure_torque", "loss_viscous", "loss_coulomb"),
        ),
        stored=Equation(stored_energy, ("e_kinetic", "e_rotation_torque")),
    )


COMPONENTS = {"swashplate": declare}
