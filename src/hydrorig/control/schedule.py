"""Pressure-scheduled gains of the swashplate PID (Eqs 3.2-3.4), and the controller using them.

K_p = a exp(b P) (Eq 3.2), K_i = a exp(b P) (Eq 3.3), K_d = c2 P^2 + c1 P + c0 (Eq 3.4), on
the measured pump pressure.  The thesis fitted them over 0-13.8 MPa (Table 3.3); outside
that range the pressure is clipped to it (a choice: the fits are not meant to extrapolate).
SI inside (P in Pa, gains in V/rad); files carry V/deg and 1/MPa explicitly.
"""

from __future__ import annotations

import math

from ..components._jit import jit
from ..components.declare import Param
from .declare import Controller, ControllerOptions, read_constants
from .pid import PID_STATES, pid_update

SCHEDULE_MAX_PRESSURE = 13.8e6  # Pa; Table 3.3's range


@jit
def scheduled_gains_c(
    p: float, kp_a: float, kp_b: float, ki_a: float, ki_b: float, kd_c2: float, kd_c1: float, kd_c0: float, p_max: float
) -> tuple[float, float, float]:
    """(K_p, K_i, K_d) [V/rad, V/(rad s), V s/rad] at pump pressure p [Pa] (Eqs 3.2-3.4)."""
    x = min(max(p, 0.0), p_max)
    kp = kp_a * math.exp(kp_b * x)
    ki = ki_a * math.exp(ki_b * x)
    kd = (kd_c2 * x + kd_c1) * x + kd_c0
    return kp, ki, kd


@jit
def scheduled_step(
    th_cmd: float,
    th_meas: float,
    p_meas: float,
    kp_a: float,
    kp_b: float,
    ki_a: float,
    ki_b: float,
    kd_c2: float,
    kd_c1: float,
    kd_c0: float,
    p_max: float,
    tf: float,
    umax: float,
    dt: float,
    i: float,
    e_prev: float,
    d: float,
    started: float,
):
    """Angle error [rad] to DC motor command [V] with the gains at the measured pressure."""
    kp, ki, kd = scheduled_gains_c(p_meas, kp_a, kp_b, ki_a, ki_b, kd_c2, kd_c1, kd_c0, p_max)
    return pid_update(kp, ki, kd, tf, umax, th_cmd - th_meas, dt, i, e_prev, d, started)


_PARAMS = (
    Param("kp_a", "swash_controller.kp_a", "V/rad", "Eq 3.2"),
    Param("kp_b", "swash_controller.kp_b", "1/Pa", "Eq 3.2"),
    Param("ki_a", "swash_controller.ki_a", "V/(rad*s)", "Eq 3.3"),
    Param("ki_b", "swash_controller.ki_b", "1/Pa", "Eq 3.3"),
    Param("kd_c2", "swash_controller.kd_c2", "V*s/(rad*Pa^2)", "Eq 3.4"),
    Param("kd_c1", "swash_controller.kd_c1", "V*s/(rad*Pa)", "Eq 3.4"),
    Param("kd_c0", "swash_controller.kd_c0", "V*s/rad", "Eq 3.4"),
    Param("tf", "swash_controller.derivative_filter", "s"),
    Param("umax", "swash_controller.output_limit", "V"),
)


def declare_scheduled(opts: ControllerOptions) -> Controller:
    """The thesis's swashplate controller: PID with the Eqs 3.2-3.4 gains on the measured pressure."""
    return Controller(
        "swash",
        "scheduled",
        declare_scheduled.__doc__,
        _PARAMS,
        PID_STATES,
        scheduled_step,
        fixed={"p_max": SCHEDULE_MAX_PRESSURE},
        hold="i",
    )


def scheduled_gains(pressure_pa: float, pset) -> tuple[float, float, float]:
    """Eqs 3.2-3.4 gains (K_p [V/rad], K_i [V/(rad s)], K_d [V s/rad]) of parameter set ``pset``
    at pump pressure ``pressure_pa`` [Pa]."""
    v = read_constants(declare_scheduled(ControllerOptions(pset)), ControllerOptions(pset))
    return scheduled_gains_c(
        float(pressure_pa), v["kp_a"], v["kp_b"], v["ki_a"], v["ki_b"], v["kd_c2"], v["kd_c1"], v["kd_c0"], v["p_max"]
    )


CONTROLLERS = {("swash", "scheduled"): declare_scheduled}
