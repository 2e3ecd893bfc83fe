"""The compiled fixed-step engine: 1 kHz controllers with zero-order hold, RK4 plant between samples.

Timing (SPEC Conventions): at sample k the controllers read the sensors and compute their
outputs, which are held (ZOH) from t_k to t_k+1, after an optional delay of whole samples.
Between samples the plant is integrated with n_sub classical RK4 steps.

Discontinuities are handled at step boundaries, so that each RK4 step sees a smooth
right-hand side:
- Coulomb friction and stiction (swashplate, motor): the friction mode (+1, -1, stuck) is
  decided at the start of each step from the velocity, or, at rest, by comparing the
  driving torque with the break-away torque (Karnopp-style).  A step that would reverse the
  velocity ends at rest instead.
- Hard stops at the swashplate's 0 and 20 deg: the angle is clamped and the velocity into the
  stop removed (inelastic stop); at a stop the plate stays pinned while pushed into it.
- Cavitation floor: a pressure below zero is set to zero and the missing volume booked as
  cavitation flow (so the flow balance closes exactly).
The hose wall's stored volume V_w (circuit/plant.py; zero in the literal set) is a ninth state
kept here, started in equilibrium with the initial pressure (V_w = C_w P_0).  Its volume belongs to
the node's compression term of the flow balance.
The whole run is one compiled call (STYLE numerics: no Python per sample).
"""

from __future__ import annotations

import math

import numpy as np

from ..circuit import layout as L
from ..circuit.plant import inverse_time_constant, rhs, swash_torque
from ..components import ripple, servo_valve
from ..components._jit import jit, jit_inline
from ..control import layout as C
from ..control.dispatch import bypass_step, swash_step
from ..control.feedforward import angle_for_speed_c

CMD_SPEED, CMD_ANGLE, CMD_FIXED, CMD_VALVE_FLOW, CMD_NEEDLE, CMD_SOURCE = 0, 1, 2, 3, 4, 5
P_LIMIT = 60e6  # Pa: above this the run is stopped as unphysical (RV1 is set at 20.7 MPa)


@jit_inline
def _swash_mode(p: np.ndarray, th: float, wp: float, cur: float, pr: float) -> float:
    """Friction mode of the yoke for the next step: +1/-1 sliding, 0 stuck or pinned at a stop."""
    if p[L.P_SWFIXED] != 0.0:
        return 0.0
    if wp > 0.0:
        return 1.0
    if wp < 0.0:
        return -1.0
    t = swash_torque(p, th, wp, cur, pr)
    if th >= p[L.P_THMAX] and t > 0.0:
        return 0.0
    if th <= p[L.P_THMIN] and t < 0.0:
        return 0.0
    if t > p[L.P_TFC]:
        return 1.0
    if t < -p[L.P_TFC]:
        return -1.0
    return 0.0


@jit_inline
def _motor_mode(p: np.ndarray, wm: float, pr: float) -> float:
    """Friction mode of the motor: at rest it breaks away only past T_sm (Figure D.3)."""
    if p[L.P_HASMOTOR] == 0.0:
        return 0.0
    if wm > 0.0:
        return 1.0
    if wm < 0.0:
        return -1.0
    pc = max(pr, 0.0)
    # at rest RV2 holds up to its setting (it resists forward flow, drives nothing backwards)
    if (pc - p[L.P_RV2SET] * p[L.P_HASRV2]) * p[L.P_DM] > p[L.P_TSM]:
        return 1.0
    return 0.0


@jit
def run_loop(p: np.ndarray, te_grid: np.ndarray, cp_sw: np.ndarray, cp_by: np.ndarray,
             y0: np.ndarray, cs_sw: np.ndarray, cs_by: np.ndarray, cmd_kind: int, ref_t: np.ndarray,
             ref_v: np.ndarray, ref_linear: bool, dt_c: float, n_samples: int, n_sub: int, delay: int,
             u0_dc: float, rip: np.ndarray, meas_noise: np.ndarray, cmdx: np.ndarray,
             rec: np.ndarray, vol: np.ndarray, err: np.ndarray) -> int:
    """Run n_samples control periods; fill rec (n_samples+1, N_COL) and vol (N_VOL).

    Returns 0, or -1 after a non-finite or unphysical state (err = [sample, state...]).
    """
    th, wp, cur, pr = y0[L.TH], y0[L.WP], y0[L.CUR], y0[L.PR]
    wm, thm, qv, qvd = y0[L.WM], y0[L.THM], y0[L.QV], y0[L.QVD]
    vw = p[L.P_CW] * max(pr, 0.0)    # hose wall volume, in equilibrium at the start
    has_wall = p[L.P_CW] != 0.0
    dt = dt_c / n_sub
    h2 = 0.5 * dt
    h6 = dt / 6.0
    buf_dc = np.full(delay + 1, u0_dc)
    buf_v = np.zeros(delay + 1)
    n_ref = ref_t.shape[0]
    j = 0
    kq, ct, dm = p[L.P_KQP], p[L.P_CTP] + p[L.P_CM], p[L.P_DM]
    th_lo, th_hi = p[L.P_THMIN], p[L.P_THMAX]
    exact = p[L.P_FRICMODE] == 0.0
    cap = p[L.P_VOL] / p[L.P_BETA]
    cav_period = 0.0
    v_pump = 0.0
    v_motor = 0.0
    v_by = 0.0
    v_leak = 0.0
    v_rel = 0.0
    v_cav = 0.0
    u_dc = u0_dc
    u_v = 0.0
    u_s = 0.0
    # ripple phasors (components/ripple.py)
    r_on = rip[L.R_ON] != 0.0
    p1c, p1s, p9c, p9s = rip[L.R_P1C], rip[L.R_P1S], rip[L.R_P9C], rip[L.R_P9S]
    zc, zs = 1.0, 0.0
    q_mult = 1.0
    t_rip = 0.0
    two_pi = 2.0 * math.pi
    for k in range(n_samples + 1):
        t = k * dt_c
        # ---- command profile
        while j + 1 < n_ref and ref_t[j + 1] <= t:
            j += 1
        r = ref_v[j]
        if ref_linear and j + 1 < n_ref and t >= ref_t[0]:
            r = ref_v[j] + (t - ref_t[j]) / (ref_t[j + 1] - ref_t[j]) * (ref_v[j + 1] - ref_v[j])
        if cmdx[L.K_SINEAMP] != 0.0 and t >= cmdx[L.K_SINET0]:
            r += cmdx[L.K_SINEAMP] * math.sin(two_pi * cmdx[L.K_SINEFREQ] * (t - cmdx[L.K_SINET0]))
        # ---- sensors (ideal, sampled at t_k)
        p_m = max(pr, 0.0)
        w_meas = wm
        if r_on:
            w_meas += (rip[L.R_COMM] * wm * math.cos(rip[L.R_NBARS] * thm + rip[L.R_PHCOMM]) + meas_noise[k])
            zc, zs = math.cos(thm), math.sin(thm)
        qv_m = servo_valve.bypass_flow(qv, p_m, p[L.P_INVSQRTPR], p[L.P_PLAM]) if p[L.P_HASVALVE] != 0.0 else 0.0
        # ---- controllers
        w_cmd = math.nan
        th_cmd = math.nan
        q_cmd = 0.0
        if cmd_kind == CMD_SPEED:
            w_cmd = r
            p_ff = cp_sw[C.SW_PNOM] if cp_sw[C.SW_FFNOM] != 0.0 else p_m
            th_cmd = angle_for_speed_c(w_cmd, p_ff, kq, ct, dm, th_lo, th_hi)       # Eq D.10
        elif cmd_kind == CMD_ANGLE:
            th_cmd = r
            w_cmd = cmdx[L.K_BYSET]
        elif cmd_kind == CMD_FIXED:
            w_cmd = cmdx[L.K_BYSET]           # the bypass's set-point while the plate is held
        elif cmd_kind == CMD_VALVE_FLOW:
            q_cmd = r
        elif cmd_kind == CMD_NEEDLE:
            u_s = r
        elif cmd_kind == CMD_SOURCE:
            u_s = dm * r                      # pump flow of r rad/s of motor speed (+ leakage, in the plant)
            w_cmd = cmdx[L.K_BYSET]
        if cmd_kind == CMD_SPEED or cmd_kind == CMD_ANGLE:
            u_new = swash_step(cp_sw, cs_sw, th_cmd, th, p_m, dt_c)
        else:
            u_new = 0.0
        v_new = bypass_step(cp_by, cs_by, w_cmd, w_meas, q_cmd, qv_m, dt_c)
        if delay > 0:
            for d in range(delay):
                buf_dc[d] = buf_dc[d + 1]
                buf_v[d] = buf_v[d + 1]
            buf_dc[delay] = u_new
            buf_v[delay] = v_new
            u_dc = buf_dc[0]
            u_v = buf_v[0]
        else:
            u_dc = u_new
            u_v = v_new
        # ---- record the sample
        ite = inverse_time_constant(te_grid, p_m)
        f = rhs(p, th, wp, cur, pr, wm, qv, qvd, u_dc, u_v, u_s, ite, 1.0, 1.0, q_mult, t_rip, vw)
        rec[k, L.C_T] = t
        rec[k, L.C_TH] = th * (180.0 / math.pi)
        rec[k, L.C_THCMD] = th_cmd * (180.0 / math.pi)
        rec[k, L.C_CUR] = cur
        rec[k, L.C_P] = pr
        rec[k, L.C_WM] = wm
        rec[k, L.C_WCMD] = w_cmd
        rec[k, L.C_QP] = f[7]
        rec[k, L.C_QM] = f[8]
        rec[k, L.C_QV] = f[9]
        rec[k, L.C_QL] = f[10]
        rec[k, L.C_QR] = f[11]
        rec[k, L.C_QC] = cav_period / dt_c
        rec[k, L.C_UV] = u_v
        rec[k, L.C_UDC] = u_dc
        rec[k, L.C_SPOOL] = qv
        rec[k, L.C_WP] = wp
        rec[k, L.C_THM] = thm
        rec[k, L.C_IBY] = cs_by[C.S_I]
        rec[k, L.C_WMEAS] = w_meas
        if k == n_samples:
            break
        cav_period = 0.0
        # ---- integrate one control period: n_sub classical RK4 steps
        for _s in range(n_sub):
            ite = inverse_time_constant(te_grid, pr)
            if exact:
                ms = _swash_mode(p, th, wp, cur, pr)
                mm = _motor_mode(p, wm, pr)
                if ms == 0.0:
                    wp = 0.0
            else:
                ms = 1.0
                mm = 1.0
            if r_on:
                pc_ = max(pr, 0.0)
                q_mult = (1.0 + ripple.amplitude(rip[L.R_A1_0], rip[L.R_A1_1], pc_) * p1c
                          + ripple.amplitude(rip[L.R_A9_0], rip[L.R_A9_1], pc_) * p9c)
                z2c, z2s = zc * zc - zs * zs, 2.0 * zc * zs
                z4c, z4s = z2c * z2c - z2s * z2s, 2.0 * z2c * z2s
                t_rip = pc_ * dm * (ripple.amplitude(rip[L.R_M1_0], rip[L.R_M1_1], pc_) * (zc * rip[L.R_PHM1C] - zs * rip[L.R_PHM1S])
                                    + ripple.amplitude(rip[L.R_M2_0], rip[L.R_M2_1], pc_) * (z2c * rip[L.R_PHM2C] - z2s * rip[L.R_PHM2S])
                                    + ripple.amplitude(rip[L.R_M4_0], rip[L.R_M4_1], pc_) * (z4c * rip[L.R_PHM4C] - z4s * rip[L.R_PHM4S]))
                p1c, p1s = ripple.rotate(p1c, p1s, rip[L.R_ROT1C], rip[L.R_ROT1S])
                p9c, p9s = ripple.rotate(p9c, p9s, rip[L.R_ROT9C], rip[L.R_ROT9S])
                cr, sr = ripple.small_rotation(wm * dt)
                zc, zs = ripple.rotate(zc, zs, cr, sr)
            a = rhs(p, th, wp, cur, pr, wm, qv, qvd, u_dc, u_v, u_s, ite, ms, mm, q_mult, t_rip, vw)
            b = rhs(p, th + h2 * a[0], wp + h2 * a[1], cur + h2 * a[2], pr + h2 * a[3], wm + h2 * a[4],
                    qv + h2 * a[5], qvd + h2 * a[6], u_dc, u_v, u_s, ite, ms, mm, q_mult, t_rip,
                    vw + h2 * a[12])
            c = rhs(p, th + h2 * b[0], wp + h2 * b[1], cur + h2 * b[2], pr + h2 * b[3], wm + h2 * b[4],
                    qv + h2 * b[5], qvd + h2 * b[6], u_dc, u_v, u_s, ite, ms, mm, q_mult, t_rip,
                    vw + h2 * b[12])
            d = rhs(p, th + dt * c[0], wp + dt * c[1], cur + dt * c[2], pr + dt * c[3], wm + dt * c[4],
                    qv + dt * c[5], qvd + dt * c[6], u_dc, u_v, u_s, ite, ms, mm, q_mult, t_rip,
                    vw + dt * c[12])
            th += h6 * (a[0] + 2.0 * (b[0] + c[0]) + d[0])
            wp += h6 * (a[1] + 2.0 * (b[1] + c[1]) + d[1])
            cur += h6 * (a[2] + 2.0 * (b[2] + c[2]) + d[2])
            pr += h6 * (a[3] + 2.0 * (b[3] + c[3]) + d[3])
            thm += h6 * (wm + 2.0 * ((wm + h2 * a[4]) + (wm + h2 * b[4])) + (wm + dt * c[4]))
            wm += h6 * (a[4] + 2.0 * (b[4] + c[4]) + d[4])
            qv += h6 * (a[5] + 2.0 * (b[5] + c[5]) + d[5])
            qvd += h6 * (a[6] + 2.0 * (b[6] + c[6]) + d[6])
            if has_wall:
                vw += h6 * (a[12] + 2.0 * (b[12] + c[12]) + d[12])
            v_pump += h6 * (a[7] + 2.0 * (b[7] + c[7]) + d[7])
            v_motor += h6 * (a[8] + 2.0 * (b[8] + c[8]) + d[8])
            v_by += h6 * (a[9] + 2.0 * (b[9] + c[9]) + d[9])
            v_leak += h6 * (a[10] + 2.0 * (b[10] + c[10]) + d[10])
            v_rel += h6 * (a[11] + 2.0 * (b[11] + c[11]) + d[11])
            # ---- events at the step boundary
            if exact:
                if ms != 0.0 and wp * ms < 0.0:
                    wp = 0.0
                if mm != 0.0 and wm * mm < 0.0:
                    wm = 0.0
            if th > th_hi:
                th = th_hi
                if wp > 0.0:
                    wp = 0.0
            elif th < th_lo:
                th = th_lo
                if wp < 0.0:
                    wp = 0.0
            if pr < 0.0:
                v_c = -pr * cap
                v_cav += v_c
                cav_period += v_c
                pr = 0.0
        if not (math.isfinite(th) and math.isfinite(wp) and math.isfinite(cur) and math.isfinite(pr)
                and math.isfinite(wm) and math.isfinite(qv) and math.isfinite(qvd)) or pr > P_LIMIT:
            err[0] = k + 1
            err[1 + L.TH], err[1 + L.WP], err[1 + L.CUR], err[1 + L.PR] = th, wp, cur, pr
            err[1 + L.WM], err[1 + L.THM], err[1 + L.QV], err[1 + L.QVD] = wm, thm, qv, qvd
            return -1
    vol[L.V_PUMP], vol[L.V_MOTOR], vol[L.V_BYPASS] = v_pump, v_motor, v_by
    vol[L.V_LEAK], vol[L.V_RELIEF], vol[L.V_CAV] = v_leak, v_rel, v_cav
    return 0
