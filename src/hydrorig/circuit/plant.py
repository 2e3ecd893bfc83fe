"""The compiled plant: the right-hand side of the complete circuit built from the components.

States (layout.TH ...): swashplate angle and speed, DC motor current, pump pressure, motor
speed and angle, servo-valve spool (flow-equivalent) and its rate.  Inputs held over one
control period: DC motor command u_dc [V], valve command u_v [V], source command u_s
(needle opening 0-1, or the prescribed source flow [m^3/s]).

Discontinuities are handled by the engine, not here: ``sw_mode`` and ``m_mode`` are the
friction modes frozen over one integration step (+1/-1 sliding, 0 stuck or pinned at a stop);
with FRICMODE = 1 friction is regularised as T tanh(omega/eps) instead (for the adaptive
reference integrator, STYLE numerics).

Hose wall (``line.wall_compliance`` C_w, ``line.wall_lag`` tau_w; 0 in the literal set): the lines
between pump and motor are hoses whose wall creeps after the pressure (a standard linear solid,
the usual model of a viscoelastic hose), so the node stores an extra volume V_w with
    tau_w dV_w/dt = C_w P - V_w,      (V/beta) dP/dt = Q_net - dV_w/dt      (Eq D.9 + wall).
Slowly the node is softer (effective bulk modulus V/(V/beta + C_w)), quickly it has the fluid's
beta, and in between the wall dissipates: the loss tangent of the node's compliance peaks at
r/(2 sqrt(1 + r)) at omega tau_w = sqrt(1 + r), r = C_w beta/V, which damps the circuit's
hydraulic mode.  V_w is a state the engine keeps itself (engine/core.py); called without it
(``vw`` = nan, e.g. by the linearisation and the reference integrator) the wall is taken in
equilibrium, dV_w/dt = 0 (exact for C_w = 0).
"""

from __future__ import annotations

import math

import numpy as np

from ..components import dc_motor, hydraulic_motor, node, pump, relief_valve, servo_valve, swashplate
from ..components._jit import jit_inline
from . import layout as L


@jit_inline
def motor_outlet_pressure(p: np.ndarray, omega: float) -> float:
    """P_m [Pa]: RV2 with override for forward flow; 0 otherwise (tank line)."""
    if p[L.P_HASRV2] == 0.0:
        return 0.0
    if p[L.P_FRICMODE] == 1.0:
        s = 0.5 * (1.0 + math.tanh(omega / p[L.P_FRICEPS]))
        return s * p[L.P_RV2SET] + max(omega, 0.0) * p[L.P_DM] * p[L.P_RV2RES]
    return relief_valve.outlet_pressure(p[L.P_DM] * omega, p[L.P_RV2SET], p[L.P_RV2RES])


@jit_inline
def swash_torque(p: np.ndarray, th: float, wp: float, cur: float, pr: float) -> float:
    """All torques on the yoke but Coulomb friction [N m] (Eqs B.3, B.7)."""
    pc = max(pr, 0.0)
    return (swashplate.applied_torque(cur, pc, th, p[L.P_KT], p[L.P_S1], p[L.P_S2], p[L.P_KP1], p[L.P_KP2])
            - p[L.P_BSW] * wp)


@jit_inline
def rhs(p: np.ndarray, th: float, wp: float, cur: float, pr: float, wm: float, qv: float, qvd: float,
        u_dc: float, u_v: float, u_s: float, inv_te: float, sw_mode: float, m_mode: float,
        q_mult: float = 1.0, t_rip: float = 0.0, vw: float = math.nan):
    """State derivatives and node flows at a state.

    ``q_mult`` multiplies the pump flow and ``t_rip`` [N m] adds to the motor torque: the
    ripple sources (components/ripple.py), held over one plant step by the engine.  ``vw`` [m^3]
    is the hose wall's stored volume (module docstring; nan: in equilibrium with P).

    Returns (dth, dwp, dcur, dpr, dwm, dqv, dqvd, q_source, q_motor, q_bypass, q_leak, q_relief,
    dvw): rates in SI per second and flows in m^3/s; dvw [m^3/s] is the wall's volume rate.  Scalars in and out: the hot path
    allocates nothing and passes no arrays but the read-only parameters.
    """
    pc = max(pr, 0.0)
    exact = p[L.P_FRICMODE] == 0.0
    # --- swashplate + DC motor (Eqs B.1-B.3, B.7-B.11; Section 3.1.3)
    dth = 0.0
    dwp = 0.0
    dcur = 0.0
    if p[L.P_SWFIXED] == 0.0:
        t_ext = swash_torque(p, th, wp, cur, pr)
        if exact:
            if sw_mode != 0.0:
                dth = wp
                dwp = (t_ext - sw_mode * p[L.P_TFC]) * p[L.P_INVJSW]
        else:
            dth = wp
            dwp = (t_ext - p[L.P_TFC] * math.tanh(wp / p[L.P_FRICEPS])) * p[L.P_INVJSW]
        if p[L.P_AMPMODE] == 0.0:
            dcur = dc_motor.current_rate_current_mode(u_dc, cur, inv_te, p[L.P_KAMP], p[L.P_IMAX])
        else:
            v = min(max(p[L.P_KV] * u_dc, -p[L.P_VMAX]), p[L.P_VMAX])
            dcur = dc_motor.current_rate_voltage_mode(v, cur, wp, p[L.P_RES], p[L.P_IND], p[L.P_KB])
        if p[L.P_VLIM] != 0.0:
            # supply limit (Eq B.1): R i + L di/dt + K_b omega within +-V_max, i.e.
            # dc_motor.clip_by_supply with 1/L precomputed (no division in the hot loop)
            e = -(p[L.P_RES] * cur + p[L.P_KB] * wp)
            dcur = min(max(dcur, (e - p[L.P_VMAX]) * p[L.P_INVIND]), (e + p[L.P_VMAX]) * p[L.P_INVIND])
    # --- source flow into the node
    if p[L.P_HASNEEDLE] != 0.0:
        q_src = min(u_s * p[L.P_CNMAX] * servo_valve.sqrt_drop(max(p[L.P_PSUP] - pc, 0.0), p[L.P_PLAM]),
                    p[L.P_QSRCMAX])
    elif p[L.P_HASFLOWSRC] != 0.0:
        # prescribed pump flow (Section 4.3.2): u_s of motor flow plus the leakage at P
        q_src = (u_s + (p[L.P_CTP] + p[L.P_CM]) * pc) * q_mult
    else:
        q_src = pump.ideal_flow(th, p[L.P_KQP]) * q_mult                      # Eq B.13
    q_leak = pump.leakage(pc, p[L.P_CTP])                                     # Eq B.15
    # --- hydraulic motor (Eqs D.6, D.7)
    q_m = 0.0
    dwm = 0.0
    if p[L.P_HASMOTOR] != 0.0:
        q_leak += hydraulic_motor.leakage(pc, p[L.P_CM])
        q_m = hydraulic_motor.displacement_flow(wm, p[L.P_DM])
        t_m = hydraulic_motor.torque_without_friction(pc, motor_outlet_pressure(p, wm), wm, p[L.P_DM], p[L.P_BM]) + t_rip
        if exact:
            if m_mode != 0.0:
                dwm = (t_m - m_mode * p[L.P_TFM]) * p[L.P_INVJM]
        else:
            dwm = (t_m - p[L.P_TFM] * math.tanh(wm / p[L.P_FRICEPS])) * p[L.P_INVJM]
    # --- bypass servo valve (Eqs D.2, D.3; Figures 4.3, 4.4(c))
    q_v = 0.0
    dqv = 0.0
    dqvd = 0.0
    if p[L.P_HASVALVE] != 0.0:
        ic = servo_valve.coil_current(u_v, p[L.P_KA], p[L.P_IRATED])
        f = servo_valve.pilot_factor(pc, p[L.P_PMIN], p[L.P_PILOTINV])
        dqv = f * qvd
        dqvd = f * servo_valve.spool_accel(qv, qvd, ic, p[L.P_KQ], p[L.P_WN], p[L.P_ZETA])
        q_v = servo_valve.bypass_flow(qv, pc, p[L.P_INVSQRTPR], p[L.P_PLAM])
    # --- relief valves on the node: RV1 (safety) and the test relief valve
    q_r = relief_valve.flow(pc, p[L.P_RV1SET], p[L.P_RV1K])
    if p[L.P_HASTR] != 0.0:
        q_r += relief_valve.flow(pc, p[L.P_TRSET], p[L.P_TRK])
    # --- hose wall creeping after the pressure (standard linear solid, module docstring)
    dvw = 0.0
    if p[L.P_CW] != 0.0 and vw == vw:
        dvw = (p[L.P_CW] * pc - vw) * p[L.P_INVTAUW]
    # --- pressure node (Eqs B.16, D.6, D.8, D.9)
    dpr = node.pressure_rate(q_src - q_m - q_v - q_leak - q_r - dvw, p[L.P_NODEGAIN])
    return dth, dwp, dcur, dpr, dwm, dqv, dqvd, q_src, q_m, q_v, q_leak, q_r, dvw


@jit_inline
def inverse_time_constant(te_grid: np.ndarray, pressure: float) -> float:
    """1/T_e(P) [1/s] from the set's T_e grid (circuit.build.te_curve), linear between points."""
    x = max(pressure, 0.0) * (1.0 / 0.05e6)
    n = te_grid.shape[0] - 1
    if x >= n:
        return 1.0 / te_grid[n]
    i = int(x)
    w = x - i
    return 1.0 / (te_grid[i] + w * (te_grid[i + 1] - te_grid[i]))
