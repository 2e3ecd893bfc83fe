"""The bypass valve's controllers (Section 4.3, Table 4.1 corrected, Figures 4.5, 4.9).

All act on the speed overshoot e = measured - desired speed [rad/s] and pass only a positive
command (the one-sided signal conditioner of Figure 4.5).  ``resettable-pid`` and
``resettable-pi`` reset the integrator to zero whenever e <= 0 (Figure 4.9), so the valve
stays shut whenever the speed is at or below its command; ``pid``, ``pi`` and ``p`` are the
plain controllers of Table 4.1.  ``none``: the valve stays shut.  The valve bench's flow loop
(Section 4.2.1) is ``flow-pid``: flow command minus the measured valve flow.
"""

from __future__ import annotations

import math

from ..components._jit import jit
from ..components.declare import Param
from .declare import Controller, ControllerOptions
from .pid import PID_STATES, pid_update


@jit
def resettable_step(
    w_cmd: float,
    w_meas: float,
    kp: float,
    ki: float,
    kd: float,
    tf: float,
    umax: float,
    dt: float,
    i: float,
    e_prev: float,
    d: float,
    started: float,
):
    """Bypass PID with the resettable integrator of Figure 4.9 and the one-sided conditioner."""
    e = w_meas - w_cmd
    if e <= 0.0:
        i = 0.0
    u, i, e_prev, d, started = pid_update(kp, ki, kd, tf, umax, e, dt, i, e_prev, d, started)
    if e <= 0.0:
        i = 0.0
    return max(u, 0.0), i, e_prev, d, started


@jit
def plain_step(
    w_cmd: float,
    w_meas: float,
    kp: float,
    ki: float,
    kd: float,
    tf: float,
    umax: float,
    dt: float,
    i: float,
    e_prev: float,
    d: float,
    started: float,
):
    """Plain P / PI / PID on the overshoot, through the one-sided conditioner (Figure 4.5)."""
    u, i, e_prev, d, started = pid_update(kp, ki, kd, tf, umax, w_meas - w_cmd, dt, i, e_prev, d, started)
    return max(u, 0.0), i, e_prev, d, started


@jit
def flow_step(
    q_cmd: float,
    q_meas: float,
    kp: float,
    ki: float,
    kd: float,
    tf: float,
    umax: float,
    dt: float,
    i: float,
    e_prev: float,
    d: float,
    started: float,
):
    """The valve bench's flow PID: flow error [m^3/s] to valve command [V]."""
    return pid_update(kp, ki, kd, tf, umax, q_cmd - q_meas, dt, i, e_prev, d, started)


@jit
def shut(dt: float):
    """No controller: the valve command stays 0 V."""
    return (0.0,)


_COMMON = (
    Param("tf", "bypass_controller.derivative_filter", "s"),
    Param("umax", "bypass_controller.output_limit", "V"),
)
_KP = Param("kp", "bypass_controller.kp", "V/(rad/s)")
_KI = Param("ki", "bypass_controller.ki", "V/rad")
_KD = Param("kd", "bypass_controller.kd", "V*s^2/rad")


def _make(kind: str, step, gains: tuple[Param, ...], fixed: dict, doc: str):
    def declare(opts: ControllerOptions) -> Controller:
        return Controller(
            "bypass", kind, doc, gains + _COMMON, PID_STATES, step, fixed=fixed, records={"bypass_integrator_V": "i"}
        )

    declare.__doc__ = doc
    return declare


def declare_flow(opts: ControllerOptions) -> Controller:
    """Flow PID of the valve bench (gains from the scenario's bench.flow_kp/ki/kd [V/(m^3/s), V/m^3,
    V s^2/m^3]; derivative filter bench.flow_derivative_filter, else the set's)."""

    def derive(v, o):
        sc = o.scenario
        kp, ki, kd = sc.flow_gains
        tf = v["tf_set"] if math.isnan(sc.flow_filter) else sc.flow_filter
        return {"kp": kp, "ki": ki, "kd": kd, "tf": tf}

    params = (
        Param("tf_set", "bypass_controller.derivative_filter", "s"),
        Param("umax", "bypass_controller.output_limit", "V"),
    )
    derived = (
        Param("kp", None, "V/(m^3/s)"),
        Param("ki", None, "V/m^3"),
        Param("kd", None, "V*s^2/m^3"),
        Param("tf", None, "s"),
    )
    return Controller(
        "bypass",
        "flow-pid",
        declare_flow.__doc__,
        params,
        PID_STATES,
        flow_step,
        derive=derive,
        derived=derived,
        records={"bypass_integrator_V": "i"},
    )


def declare_none(opts: ControllerOptions) -> Controller:
    """The valve stays shut."""
    return Controller("bypass", "none", declare_none.__doc__, (), (), shut)


CONTROLLERS = {
    ("bypass", "resettable-pid"): _make(
        "resettable-pid", resettable_step, (_KP, _KI, _KD), {}, "Resettable PID (Figure 4.9)."
    ),
    ("bypass", "resettable-pi"): _make(
        "resettable-pi", resettable_step, (_KP, _KI), {"kd": 0.0}, "Resettable PI (Figure 4.9)."
    ),
    ("bypass", "pid"): _make("pid", plain_step, (_KP, _KI, _KD), {}, "Plain PID on the overshoot (Table 4.1)."),
    ("bypass", "pi"): _make("pi", plain_step, (_KP, _KI), {"kd": 0.0}, "Plain PI on the overshoot (Table 4.1)."),
    ("bypass", "p"): _make("p", plain_step, (_KP,), {"ki": 0.0, "kd": 0.0}, "Plain P on the overshoot (Table 4.1)."),
    ("bypass", "flow-pid"): declare_flow,
    ("bypass", "none"): declare_none,
}
