"""Electric drive of a fixed pump: the variable-speed supply of Section 1.2.4 (Figure 1.9).

Not on the thesis's rig.  "The power supply control method changes the delivery flow rate of a
fixed displacement pump by changing rotational speed ... a fixed displacement pump is driven by
an induction motor that uses a frequency converter to control the rotational speed ...
Because the inertia of the induction motor is so large that it cannot respond rapidly to the
demanded input, the pump could not supply the demanded flow rate to the load during the
transient" (Section 1.2.4, after Nakano and Tanaka 1988).  Modelled as a vector-controlled
(field-oriented) induction motor whose inverter closes its own speed loop:

- the command: a shaft speed omega* [rad/s], limited to 0-omega_max;
- the speed loop: first order with bandwidth 1/tau_w, the load torque compensated (the
  inverter's integral action), T_e = J (omega* - omega)/tau_w + T_L, limited to +-T_max;
- the shaft (rotor, coupling and pump): J omega' = T_e - T_L (T_L the pump's torque);

so away from the torque limit omega' = (omega* - omega)/tau_w, and at the limit the rotor's
inertia sets how fast the pump's flow can change.  Energy: the electrical input
T_e omega / eta (a constant efficiency eta of motor and inverter), its loss, the kinetic energy
J omega^2 / 2; the shaft power T_L omega is handed to the pump through the shaft.
"""

from __future__ import annotations

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def drive_torque(w: float, u: float, torque: float, j: float, inv_tau: float, t_max: float, w_max: float) -> float:
    """T_e = clip(J (clip(omega*, 0, omega_max) - omega)/tau_w + T_L, -T_max, T_max) [N m]."""
    w_cmd = min(max(u, 0.0), w_max)
    t = j * (w_cmd - w) * inv_tau + torque
    return min(max(t, -t_max), t_max)


@jit
def shaft_rate(t_e: float, torque: float, inv_j: float) -> float:
    """omega' = (T_e - T_L)/J [rad/s^2]."""
    return (t_e - torque) * inv_j


@jit
def drive_powers(w: float, t_e: float, eta: float) -> tuple[float, float]:
    """(electrical input T_e omega / eta, its loss (1/eta - 1) |T_e omega|) [W]; regenerating
    (T_e omega < 0) the input is T_e omega eta."""
    pm = t_e * w
    if pm >= 0.0:
        return pm / eta, pm / eta - pm
    return pm * eta, pm * eta - pm


@jit
def kinetic_energy(w: float, j: float) -> float:
    """J omega^2 / 2 [J]."""
    return 0.5 * j * w * w


def declare(opts: Options) -> Component:
    """The drive's shaft speed under its speed loop (module docstring)."""
    params = (
        Param("j", ("electric_drive.inertia", "fixed_pump.inertia"), "kg*m^2", "J: rotor and pump"),
        Param("tau", "electric_drive.time_constant", "s", "tau_w: the speed loop's time constant (1/bandwidth)"),
        Param("t_max", "electric_drive.torque_limit", "N*m", "T_max"),
        Param("w_max", "pump.speed", "rad/s", "omega_max: the pump's rated speed"),
        Param("eta", "electric_drive.efficiency", "1", "eta of motor and inverter"),
    )
    return Component(
        "electric_drive",
        __doc__,
        params,
        (State("w", "rad/s", "shaft speed"),),
        (
            Port("u", "command", "in", "rad/s", doc="speed command (the speed loop's output)"),
            Port("torque", "torque", "in", "N*m", doc="the pump's torque T_L"),
            Port("w", "speed", "out", "rad/s", state="w"),
        ),
        (Equation(drive_torque, ("t_e",)), Equation(shaft_rate, ("d_w",))),
        records=(Record("w", "rad/s"), Record("t_e", "N*m")),
        derive=lambda v, o: {"inv_tau": 1.0 / v["tau"], "inv_j": 1.0 / v["j"]},
        derived=(Param("inv_tau", None, "1/s"), Param("inv_j", None, "1/(kg*m^2)")),
        stiffness=lambda v, ctx: [v["tau"]],
        powers=Equation(drive_powers, ("in_electric", "loss_drive")),
        stored=Equation(kinetic_energy, ("e_kinetic",)),
    )


def parameter_specs() -> list[dict]:
    """The parameter-set keys of the electric drive (and the gains of the speed loop that
    drives it)."""
    return [
        dict(
            key="electric_drive.inertia",
            unit="kg*m^2",
            symbol="J_e",
            meaning="electric drive: rotor inertia",
            lo=0.0,
            lo_open=True,
            hi=10.0,
        ),
        dict(
            key="fixed_pump.inertia",
            unit="kg*m^2",
            symbol="J_p",
            meaning="fixed pump: rotating group inertia",
            lo=0.0,
            hi=1.0,
        ),
        dict(
            key="electric_drive.time_constant",
            unit="s",
            symbol="tau_w",
            meaning="electric drive: speed loop time constant (1/bandwidth)",
            lo=1e-4,
            hi=10.0,
            edge_unit="ms",
        ),
        dict(
            key="electric_drive.torque_limit",
            unit="N*m",
            symbol="T_max",
            meaning="electric drive: torque limit",
            lo=0.0,
            lo_open=True,
            hi=1e4,
        ),
        dict(
            key="electric_drive.efficiency",
            unit="",
            symbol="eta",
            meaning="electric drive: efficiency of motor and inverter",
            lo=0.0,
            lo_open=True,
            hi=1.0,
        ),
        dict(
            key="drive_controller.kp",
            unit="",
            symbol="K_p",
            meaning="variable-speed pump speed loop: proportional gain (pump speed per motor speed error)",
        ),
        dict(
            key="drive_controller.ki",
            unit="1/s",
            symbol="K_i",
            meaning="variable-speed pump speed loop: integral gain",
        ),
        dict(
            key="drive_controller.kd", unit="s", symbol="K_d", meaning="variable-speed pump speed loop: derivative gain"
        ),
        dict(
            key="drive_controller.derivative_filter",
            unit="s",
            symbol="T_f",
            meaning="variable-speed pump speed loop: derivative low-pass time constant",
            lo=0.0,
            hi=1.0,
            edge_unit="ms",
        ),
    ]


COMPONENTS = {"electric_drive": declare}
