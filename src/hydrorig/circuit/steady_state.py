"""Steady states, used as initial conditions (the rig ran settled before each test).

Full circuit at motor speed omega (moving, valve closed, RV1 closed), by hand from the model:
  P_m = P_b + D_m omega / k_RV2                   (RV2 with override)
  P   = P_m + (B_m omega + T_fm) / D_m            (Eq D.7, omega' = 0)
  K_p tan(theta) = D_m omega + (C_tp + C_m) P      (Eq D.9, dP/dt = 0: the D.10 inverse)
  K_t i = S_1 + S_2 theta - (K_p1 - K_p2 theta) P  (Eq B.7 at rest, friction not engaged)
At a fixed angle the same equations are solved for omega and P instead.  Without a motor (the
benches) the node pressure is found from the circuit's own right-hand side: the pressure at
which the node's outflows take the pump's flow.  Parts that start in equilibrium with their
node (hose wall, accumulator) are set by their own ``initial`` equations
(:meth:`Circuit.initial_states`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from .build import Circuit


@dataclass(frozen=True)
class SteadyState:
    theta: float  # rad
    pressure: float  # Pa
    omega: float  # rad/s
    current: float  # A
    u_dc: float  # V, DC motor command that holds it
    spool: float = 0.0  # m^3/s, the bypass valve's opening

    def vector(self, c: Circuit) -> np.ndarray:
        """The circuit's state vector at this steady state (the others zero, then in equilibrium)."""
        x = c.zero_state()
        for name, v in (
            ("plate.theta", self.theta),
            ("drive.i", self.current),
            ("line.pressure", self.pressure),
            ("motor.omega", self.omega),
            ("bypass.spool", self.spool),
        ):
            if name in c.state_names:
                x[c.state_index(name)] = v
        return c.initial_states(x)


def _hold(c: Circuit, theta: float, pressure: float) -> tuple[float, float]:
    if not c.has("plate"):
        return 0.0, 0.0
    v = c.value
    i = (v("plate.s1") + v("plate.s2") * theta - (v("plate.kp1") - v("plate.kp2") * theta) * pressure) / v("drive.kt")
    if "drive.te_grid" in c.tables:  # current-mode amplifier
        return i, i / v("drive.gain")
    return i, v("drive.r") * i / v("drive.kv")


def _leak(c: Circuit) -> float:
    return c.value("pump.c_tp", 0.0) + c.value("motor.c_m", 0.0) + c.value("flow_source.c_tp", 0.0)


def steady_state_full(c: Circuit, omega: float) -> SteadyState:
    """Steady state of the full circuit at motor speed omega [rad/s] (valve closed)."""
    v = c.value
    dm = v("motor.dm")
    if omega <= 0.0:
        theta, pr = v("plate.th_min"), 0.0
    else:
        pm = v("load.setting") + dm * omega / v("load.k")
        pr = pm + (v("motor.bm") * omega + v("motor.t_fm")) / dm
        theta = min(max(math.atan((dm * omega + _leak(c) * pr) / v("pump.kq")), v("plate.th_min")), v("plate.th_max"))
    i, u = _hold(c, theta, pr)
    return SteadyState(theta, pr, omega, i, u)


def steady_state_fixed_angle(c: Circuit, theta: float, kq: float | None = None) -> SteadyState:
    """Motor speed and pressure of the full circuit with the swashplate held at theta [rad]
    (``kq``: the pump's K_p, when the pump is replaced by a flow source)."""
    v = c.value
    dm, ct = v("motor.dm"), _leak(c)
    q = (kq if kq is not None else v("pump.kq")) * math.tan(theta)
    # P = a + b omega ; q = dm omega + ct P  ->  omega = (q - ct a) / (dm + ct b)
    a = v("load.setting") + v("motor.t_fm") / dm
    b = dm / v("load.k") + v("motor.bm") / dm
    omega = (q - ct * a) / (dm + ct * b)
    if omega <= 0.0:  # not enough flow to break away: motor at rest, pressure from leakage
        return SteadyState(theta, q / ct, 0.0, *_hold(c, theta, q / ct))
    pr = a + b * omega
    return SteadyState(theta, pr, omega, *_hold(c, theta, pr))


def node_pressure(c: Circuit, theta: float) -> float:
    """Pressure [Pa] at which the node's outflows (leakage, relief valves, a closed valve) take
    the pump's flow at angle theta (no motor), from the circuit's right-hand side."""
    ip = c.state_index("line.pressure")

    def f(pr: float) -> float:
        x = SteadyState(theta, pr, 0.0, 0.0, 0.0).vector(c)
        return float(c.rates(x)[0][ip])

    if f(0.0) <= 0.0:
        return 0.0
    return float(brentq(f, 0.0, 100e6, xtol=1e-3))


def steady_state_pump(c: Circuit, theta: float) -> SteadyState:
    """Pump against its relief valve(s) at swashplate angle theta [rad] (no motor)."""
    pr = node_pressure(c, theta)
    return SteadyState(theta, pr, 0.0, *_hold(c, theta, pr))
