"""Reference path: scipy's adaptive integrators, restarted at every control sample.

For verification of the compiled engine, not for production.  Adaptive solvers stall on an
exact sign() friction (STYLE numerics), so the reference requires ``solver.friction = "tanh"``
(T tanh(omega / eps)); compare it with the engine run on the same regularised model.
The controllers are the engine's own compiled step functions, called from Python with
the same zero-order hold, so only the plant integration differs.  Supported: the full circuit
with a speed command and the pump against its relief valve with an angle command.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from ..circuit import layout as L
from ..circuit.build import build_circuit
from ..circuit.plant import inverse_time_constant, rhs
from ..control import layout as C
from ..control.dispatch import bypass_step, swash_step
from ..control.feedforward import angle_for_speed_c
from ..components.servo_valve import bypass_flow
from ..scenarios import Scenario
from .core import CMD_ANGLE, CMD_SPEED
from .result import Result
from .simulate import _cmd_kind, initial_state


def simulate_reference(sc: Scenario, *, method: str = "Radau", rtol: float = 1e-7, atol_scale: float = 1e-6,
                       max_step: float = np.inf) -> Result:
    """Run ``sc`` with ``scipy.integrate.solve_ivp`` restarted at each control sample.

    ``method`` is any solve_ivp method ("Radau", "LSODA", "BDF", "RK45").  Absolute
    tolerances are ``atol_scale`` times a typical magnitude of each state.
    """
    if sc.friction != "tanh":
        raise ValueError("the reference integrator needs solver.friction = 'tanh' (adaptive solvers stall on sign())")
    kind = _cmd_kind(sc)
    if kind not in (CMD_SPEED, CMD_ANGLE):
        raise ValueError("the reference integrator supports speed (full) and angle (pump-relief) commands only")
    c = build_circuit(sc.params, sc)
    p = c.p
    ss = initial_state(c, sc)
    y = ss.state()
    scale = np.array([0.35, 10.0, 10.0, 1e7, 100.0, 100.0, 3e-4, 0.1])
    atol = atol_scale * scale
    dt_c = 1.0 / sc.control_rate
    n = int(round(sc.duration * sc.control_rate))
    rec = np.zeros((n + 1, L.N_COL))
    cs_sw = np.zeros(C.N_CS)
    cs_sw[C.S_I] = ss.u_dc
    cs_by = np.zeros(C.N_CS)
    kq, ct, dm = p[L.P_KQP], p[L.P_CTP] + p[L.P_CM], p[L.P_DM]
    vol = np.zeros(L.N_VOL)

    # the hose wall's volume (circuit/plant.py, docs/modelling.md choice 20) is a ninth state,
    # started in equilibrium with the pressure as in the engine; z = [y (8), V_w, 5 volumes]
    wall = p[L.P_CW] > 0.0
    vw = p[L.P_CW] * max(y[L.PR], 0.0)

    def f(_t, zz, u_dc, u_v):
        d = rhs(p, zz[0], zz[1], zz[2], zz[3], zz[4], zz[6], zz[7], u_dc, u_v, 0.0,
                inverse_time_constant(c.te_grid, zz[3]), 1.0, 1.0, 1.0, 0.0, zz[8] if wall else math.nan)
        return [d[0], d[1], d[2], d[3], d[4], zz[4], d[5], d[6], d[12] if wall else 0.0, d[7], d[8], d[9], d[10], d[11]]

    for k in range(n + 1):
        t = k * dt_c
        r = sc.command_at(t)
        p_m = max(y[L.PR], 0.0)
        if kind == CMD_SPEED:
            w_cmd = r
            th_cmd = angle_for_speed_c(w_cmd, p_m, kq, ct, dm, p[L.P_THMIN], p[L.P_THMAX])
        else:
            w_cmd, th_cmd = math.nan, r
        u_dc = swash_step(c.cp_sw, cs_sw, th_cmd, y[L.TH], p_m, dt_c)
        qv_m = bypass_flow(y[L.QV], p_m, p[L.P_INVSQRTPR], p[L.P_PLAM]) if p[L.P_HASVALVE] else 0.0
        u_v = bypass_step(c.cp_by, cs_by, w_cmd, y[L.WM], 0.0, qv_m, dt_c)
        d = f(t, np.concatenate([y, [vw]]), u_dc, u_v)
        rec[k, [L.C_T, L.C_TH, L.C_THCMD, L.C_CUR, L.C_P, L.C_WM, L.C_WCMD]] = (
            t, math.degrees(y[L.TH]), math.degrees(th_cmd), y[L.CUR], y[L.PR], y[L.WM], w_cmd)
        rec[k, [L.C_QP, L.C_QM, L.C_QV, L.C_QL, L.C_QR]] = d[9:14]
        rec[k, L.C_UV], rec[k, L.C_UDC], rec[k, L.C_SPOOL], rec[k, L.C_WP], rec[k, L.C_THM] = u_v, u_dc, y[L.QV], y[L.WP], y[L.THM]
        if k == n:
            break
        z0 = np.concatenate([y, [vw], np.zeros(5)])
        sol = solve_ivp(f, (t, t + dt_c), z0, method=method, rtol=rtol,
                        atol=np.concatenate([atol, [1e-14], np.full(5, 1e-14)]), args=(u_dc, u_v), max_step=max_step)
        if not sol.success:
            raise RuntimeError(f"reference integrator failed at t = {t:.4f} s: {sol.message}")
        z = sol.y[:, -1]
        y = z[:8].copy()
        vw = float(z[8])
        vol[:5] += z[9:14]
        y[L.TH] = min(max(y[L.TH], p[L.P_THMIN]), p[L.P_THMAX])
        if y[L.PR] < 0.0:
            vol[L.V_CAV] += -y[L.PR] * p[L.P_VOL] / p[L.P_BETA]
            y[L.PR] = 0.0
    return Result(scenario=sc, data=rec, volumes=dict(zip(("pump", "motor", "bypass", "leak", "relief", "cavitation"), vol)),
                  initial=ss, substeps=0, circuit=c)
