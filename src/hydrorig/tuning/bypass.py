"""Bypass valve loop design (Section 4.3.1): critical gain and period at 4 MPa backpressure,
pump at full stroke, no flywheel; P, PI and PID by Ziegler-Nichols (Table 4.1, corrected:
K_cr = 0.021 V/(rad/s), P_cr = 0.035 s).

The loop: the valve command u [V] = K (omega - omega_cmd) through the one-sided conditioner
(positive only), coil current K_a u (9.82 mA/V), spool second order (D.3), flow scaling with
sqrt(P / 6.9 MPa), pump flow fixed, motor speed measured.  At an operating point the valve
is open (u > 0), so the conditioner is inactive and the loop is linear.

Operating point (a choice, stated): motor at ``speed`` = 100 rad/s (the speed of Sections
4.3.2 and 5.1), so with the model's 21.4 l/min at 20 deg (Appendix C) the valve passes the
excess, about 6.8 l/min.  ``angle`` can hold the pump elsewhere, e.g. at the 19 l/min the
thesis states for full stroke (17.9 deg with Appendix C's pump).  K_cr depends on that
opening (the valve's pressure-flow slope damps the node), so it is reported with it.

Two ways, as for the pump:
- :func:`bypass_critical_gain_linear`: the Jacobian of the compiled plant, 1 kHz ZOH;
- :func:`bypass_critical_gain_simulated`: the engine with the swashplate held at full stroke
  and a plain P bypass controller.  The scenario loader cannot express this test (a fixed
  angle rejects the bypass: "the bypass needs a speed command"), so the run is assembled from
  the engine's compiled loop (``engine.core.run_loop``) with a speed command for the valve and
  the yoke held (``P_SWFIXED``).  The engine feature that would make this a plain scenario: a
  ``command.kind = "fixed-angle"`` that also takes a bypass speed set-point (e.g.
  ``bypass.setpoint = "100 rad/s"``) instead of rejecting ``bypass.enabled``.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import ParameterSet
from ..units import MPA
from .linear import CriticalGain, bypass_operating_point, critical_gain_linear, linearize_bypass
from .oscillation import Oscillation, classify_oscillation
from .zn import TABLE_4_1_KCR, TABLE_4_1_PCR, Design, zn_all

__all__ = ["bypass_critical_gain_linear", "bypass_critical_gain_simulated", "run_bypass_p", "bypass_designs",
           "TABLE_4_1_KCR", "TABLE_4_1_PCR"]


def bypass_critical_gain_linear(pset: ParameterSet, backpressure: float = 4e6, speed: float = 100.0, *,
                                angle: float | None = None, sampled: bool = True) -> CriticalGain:
    """Linearised K_cr [V/(rad/s)] and frequency of the bypass loop (Section 4.3.1)."""
    pl = linearize_bypass(pset, backpressure, speed, angle=angle)
    cg = critical_gain_linear(pl, sampled=sampled)
    cg.info.update({"speed_rad_s": speed, "valve_cmd_V": float(pl.op.u[1]),
                    "bypass_flow_m3_s": _valve_flow(pl.op), "angle_rad": float(pl.op.x[0])})
    return cg


def _valve_flow(op) -> float:
    from ..circuit import layout as L
    from ..components import servo_valve

    p = op.circuit.p
    return float(servo_valve.bypass_flow(op.x[5], op.x[3], p[L.P_INVSQRTPR], p[L.P_PLAM]))


def run_bypass_p(pset: ParameterSet, kp: float, backpressure: float = 4e6, speed: float = 100.0, *,
                 angle: float | None = None, duration: float = 2.0, kick: float = 2.0, t_kick: float = 0.05):
    """One engine run of the bypass P loop around its operating point (see module docstring).

    The speed command is set so that the P controller's steady output is the valve command the
    operating point needs (omega_cmd = speed - u0/kp), then stepped down by ``kick`` [rad/s] at
    ``t_kick``.  Returns (t, motor speed [rad/s], valve command [V]).
    """
    from ..circuit import layout as L
    from ..circuit.build import build_circuit
    from ..control import layout as C
    from ..engine.core import CMD_SPEED, run_loop
    from ..engine.simulate import substeps_for
    from .linear import full_scenario

    op = bypass_operating_point(pset, backpressure, speed, angle=angle)
    u0 = float(op.u[1])
    w_cmd = speed - u0 / kp
    sc = full_scenario(pset, backpressure, max(w_cmd, 0.0), bypass=True, duration=duration,
                       times=(0.0, t_kick), values=(max(w_cmd, 0.0), max(w_cmd - kick, 0.0)),
                       extra={"bypass.controller": "p", "bypass_controller.kp": f"{kp:.12g} V/(rad/s)"})
    c = build_circuit(sc.params, sc)
    c.p[L.P_SWFIXED] = 1.0
    y0 = np.zeros(L.N_STATE)
    y0[L.TH], y0[L.PR], y0[L.WM], y0[L.QV] = op.x[0], op.x[3], op.x[4], op.x[5]
    n_sub = substeps_for(c, sc)
    dt_c = 1.0 / sc.control_rate
    n = int(round(sc.duration * sc.control_rate))
    rec = np.zeros((n + 1, L.N_COL))
    vol = np.zeros(L.N_VOL)
    err = np.zeros(L.N_STATE + 1)
    cs_sw = np.zeros(C.N_CS)
    cs_by = np.zeros(C.N_CS)
    status = run_loop(c.p, c.te_grid, c.cp_sw, c.cp_by, y0, cs_sw, cs_by, CMD_SPEED,
                      np.asarray(sc.command_times, float), np.asarray(sc.command_values, float), False,
                      dt_c, n, n_sub, sc.delay_samples, 0.0, rec, vol, err)
    if status != 0:
        return rec[:, L.C_T], np.full(n + 1, np.nan), rec[:, L.C_UV]
    return rec[:, L.C_T], rec[:, L.C_WM], rec[:, L.C_UV]


def bypass_critical_gain_simulated(pset: ParameterSet, backpressure: float = 4e6, speed: float = 100.0, *,
                                   angle: float | None = None, rtol: float = 0.01, duration: float = 2.0,
                                   settle: float = 0.3, floor: float = 1e-3) -> CriticalGain:
    """K_cr of the bypass loop by simulation and bisection (sustained or growing oscillation
    of the motor speed after a 2 rad/s command step); bracket from the linearised value."""
    guess = bypass_critical_gain_linear(pset, backpressure, speed, angle=angle).kcr
    cache: dict[float, Oscillation] = {}
    w0 = 0.05 + settle

    def test(k):
        if k not in cache:
            t, w, _ = run_bypass_p(pset, k, backpressure, speed, angle=angle, duration=duration)
            cache[k] = classify_oscillation(t, w, w0, duration, floor=floor)
        return cache[k]

    lo, hi = 0.8 * guess, 1.25 * guess
    while test(lo).unstable and lo > guess / 64:
        hi, lo = lo, lo * 0.5
    while not test(hi).unstable:
        lo, hi = hi, hi * 1.6
        if hi > 64 * guess:
            return CriticalGain(float(backpressure), "simulate", math.nan, math.nan, "V/(rad/s)",
                                {"runs": len(cache)})
    while (hi - lo) / hi > rtol and len(cache) < 40:
        mid = 0.5 * (lo + hi)
        if test(mid).unstable:
            hi = mid
        else:
            lo = mid
    o = test(hi)
    return CriticalGain(float(backpressure), "simulate", 0.5 * (lo + hi), o.frequency, "V/(rad/s)",
                        {"runs": len(cache), "lo": lo, "hi": hi, "osc_hi": o, "osc_lo": test(lo),
                         "speed_rad_s": speed})


def bypass_designs(cg: CriticalGain) -> list[Design]:
    """P, PI, PID (Table 4.1's rules) from a bypass critical gain."""
    return zn_all(cg.kcr, cg.pcr, cg.pressure)


def thesis_bypass_designs() -> list[Design]:
    """Table 4.1 recomputed from the corrected K_cr = 0.021 V/(rad/s), P_cr = 0.035 s."""
    return zn_all(TABLE_4_1_KCR, TABLE_4_1_PCR, 4e6)
