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
- :func:`bypass_critical_gain_simulated`: the engine with a plain P bypass controller.  The
  scenario loader cannot hold the pump at full stroke with the bypass on (``command.kind =
  "fixed-angle"`` rejects ``bypass.enabled``: "the bypass needs a speed command", and the
  engine gives the bypass no set-point in that mode), so the simulation uses the engine's
  prescribed-flow source (``command.kind = "source-speed"``, ``bypass.setpoint``) at the held
  pump's flow; that differs from the held pump only by the pump's leakage slope (C_t dP), and
  it is compared with the linearisation of the same configuration (``source=True``).  The
  engine feature that would run the literal test: ``fixed-angle`` accepting
  ``bypass.enabled`` with ``bypass.setpoint`` (core: w_cmd = the set-point for CMD_FIXED as for
  CMD_SOURCE; loader: drop the rejection for fixed-angle).
"""

from __future__ import annotations

import math

import numpy as np

from ..circuit.steady_state import SteadyState
from ..components import servo_valve
from ..engine import SimulationError, simulate
from ..params import ParameterSet
from ..scenarios import make_scenario
from .linear import CriticalGain, bypass_operating_point, critical_gain_linear, linearize_bypass
from .oscillation import bisect_critical_gain, classify_oscillation
from .zn import TABLE_4_1_KCR, TABLE_4_1_PCR, Design, zn_all

__all__ = [
    "bypass_critical_gain_linear",
    "bypass_critical_gain_simulated",
    "run_bypass_p",
    "bypass_designs",
    "TABLE_4_1_KCR",
    "TABLE_4_1_PCR",
]


def bypass_critical_gain_linear(
    pset: ParameterSet,
    backpressure: float = 4e6,
    speed: float = 100.0,
    *,
    angle: float | None = None,
    sampled: bool = True,
    source: bool = False,
) -> CriticalGain:
    """Linearised K_cr [V/(rad/s)] and frequency of the bypass loop (Section 4.3.1); with
    ``source=True`` of the flow-source configuration the simulation runs.

    ``pset``: the parameter set; ``backpressure`` [Pa]: RV2's setting; ``speed`` [rad/s]: the motor
    speed at the operating point; ``angle`` [rad]: the held swashplate angle (default its maximum
    stop); ``sampled``: the 1 kHz sample-and-hold loop (``False``: continuous).
    """
    pl = linearize_bypass(pset, backpressure, speed, angle=angle, source=source)
    assert pl.op is not None  # linearize_bypass keeps its operating point
    cg = critical_gain_linear(pl, sampled=sampled)
    cg.info.update(
        {
            "speed_rad_s": speed,
            "valve_cmd_V": float(pl.op.u[1]),
            "bypass_flow_m3_s": _valve_flow(pl.op),
            "angle_rad": pl.op.state("plate.theta"),
            "source": source,
        }
    )
    return cg


def _valve_flow(op) -> float:
    v = op.circuit.value
    return float(
        servo_valve.bypass_flow(op.state("bypass.spool"), op.pressure, v("bypass.inv_sqrt_rated"), v("bypass.dp_lam"))
    )


def run_bypass_p(
    pset: ParameterSet,
    kp: float,
    backpressure: float = 4e6,
    speed: float = 100.0,
    *,
    angle: float | None = None,
    duration: float = 2.0,
    kick: float = 2.0,
    t_kick: float = 0.05,
):
    """One engine run of the bypass P loop around its operating point (see module docstring):
    ``command.kind = "source-speed"`` at the held pump's flow, a plain P bypass controller
    with ``bypass.setpoint = speed - u0/kp`` (so that the P controller's steady output is the
    valve command u0 the operating point needs), started in that steady state, the source
    stepped up by ``kick`` rad/s of motor flow at ``t_kick``.  Returns (t, motor speed [rad/s],
    valve command [V]); the speed is all nan if the run failed."""
    op = bypass_operating_point(pset, backpressure, speed, angle=angle, source=True)
    u0 = float(op.u[1])
    setpoint = speed - u0 / kp
    if setpoint < 0:
        raise ValueError(f"gain {kp:g} V/(rad/s) too small to hold the valve open at {speed:g} rad/s with P control")
    dm = op.circuit.value("motor.dm")
    r0 = float(op.u[2]) / dm
    sc = make_scenario(
        params=pset,
        **{
            "scenario.name": "tune-bypass",
            "scenario.circuit": "full",
            "command.kind": "source-speed",
            "load.backpressure": float(backpressure),
            "bypass.enabled": True,
            "bypass.controller": "p",
            "bypass_controller.kp": f"{kp:.12g} V/(rad/s)",
            "bypass.setpoint": float(setpoint),
            "scenario.duration": float(duration),
            "command.times": [0.0, float(t_kick)],
            "command.values": [r0, r0 + kick],
        },
    )

    start = SteadyState(
        op.state("plate.theta"), op.pressure, op.state("motor.omega"), 0.0, 0.0, op.state("bypass.spool")
    )
    try:
        r = simulate(sc, initial=start)
    except SimulationError:
        t = np.arange(int(round(duration * 1000)) + 1) * 1e-3
        return t, np.full(t.size, np.nan), np.full(t.size, np.nan)
    return r.t, r["motor_speed_rad_s"], r["valve_cmd"]


def bypass_critical_gain_simulated(
    pset: ParameterSet,
    backpressure: float = 4e6,
    speed: float = 100.0,
    *,
    angle: float | None = None,
    rtol: float = 0.01,
    duration: float = 2.0,
    settle: float = 0.3,
    floor: float = 1e-3,
) -> CriticalGain:
    """K_cr of the bypass loop by simulation and bisection (sustained or growing oscillation
    of the motor speed after a 2 rad/s flow step), in the engine's flow-source configuration;
    bracket from the linearised value of the same configuration.

    ``pset``: the parameter set; ``backpressure`` [Pa], ``speed`` [rad/s], ``angle`` [rad] as for
    :func:`bypass_critical_gain_linear`; ``rtol``: relative width of the final gain bracket;
    ``duration`` [s] of each run; ``settle`` [s]: time after the flow step before the oscillation is
    judged; ``floor`` [rad/s]: the speed amplitude below which there is no oscillation.
    """
    guess = bypass_critical_gain_linear(pset, backpressure, speed, angle=angle, source=True).kcr
    w0 = 0.05 + settle

    runs: list[float] = []

    def run(k):
        runs.append(k)
        t, w, _ = run_bypass_p(pset, k, backpressure, speed, angle=angle, duration=duration)
        return classify_oscillation(t, w, w0, duration, floor=floor)

    lo, hi, test = bisect_critical_gain(run, guess, rtol=rtol, max_runs=40, raise_if_always_unstable=False)
    if math.isnan(hi):
        return CriticalGain(float(backpressure), "simulate", math.nan, math.nan, "V/(rad/s)", {"runs": len(runs)})
    o = test(hi)
    return CriticalGain(
        float(backpressure),
        "simulate",
        0.5 * (lo + hi),
        o.frequency,
        "V/(rad/s)",
        {
            "runs": len(runs),
            "lo": lo,
            "hi": hi,
            "osc_hi": o,
            "osc_lo": test(lo),
            "speed_rad_s": speed,
            "linear_same_configuration": guess,
        },
    )


def bypass_designs(cg: CriticalGain) -> list[Design]:
    """P, PI, PID (Table 4.1's rules) from a bypass critical gain.

    ``cg``: the bypass loop's :class:`CriticalGain` (K_cr [V/(rad/s)], P_cr [s]).
    """
    return zn_all(cg.kcr, cg.pcr, cg.pressure)


def thesis_bypass_designs() -> list[Design]:
    """Table 4.1 recomputed from the corrected K_cr = 0.021 V/(rad/s), P_cr = 0.035 s."""
    return zn_all(TABLE_4_1_KCR, TABLE_4_1_PCR, 4e6)
