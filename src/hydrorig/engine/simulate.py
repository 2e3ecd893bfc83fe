"""One keyword-only entry point to run a scenario: :func:`simulate` -> :class:`Result`."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

from ..circuit import layout as L
from ..circuit.build import Circuit, build_circuit, stiff_time_constant
from ..circuit.steady_state import (SteadyState, steady_state_fixed_angle, steady_state_full,
                                    steady_state_pump, node_pressure)
from ..control import layout as C
from ..params import ParameterSet
from ..scenarios import Scenario, load_scenario
from ..components import ripple as ripple_model
from .core import CMD_ANGLE, CMD_FIXED, CMD_NEEDLE, CMD_SOURCE, CMD_SPEED, CMD_VALVE_FLOW, run_loop
from .result import Result


class SimulationError(RuntimeError):
    """The run left the physical domain (non-finite state or pressure beyond limits)."""

    def __init__(self, t: float, state: Mapping[str, float], scenario: str,
                 reason: str = "non-finite or unphysical state"):
        self.t, self.state = t, dict(state)
        s = ", ".join(f"{k}={v:.6g}" for k, v in self.state.items())
        super().__init__(f"scenario {scenario!r}: simulation stopped at t = {t:.4f} s: {reason} ({s})")


MAX_SUBSTEPS = 20000  # per control period (a 4 s run would take seconds beyond this)

_CMD = {"speed": CMD_SPEED, "angle": CMD_ANGLE, "fixed-angle": CMD_FIXED, "source-speed": CMD_SOURCE}


def _cmd_kind(sc: Scenario) -> int:
    if sc.circuit == "full":
        return _CMD[sc.command_kind]
    return {"pump-relief": CMD_ANGLE, "valve-bench": CMD_VALVE_FLOW, "motor-needle": CMD_NEEDLE}[sc.circuit]


def initial_state(c: Circuit, sc: Scenario) -> SteadyState:
    """The steady state at the first command value (the rig ran settled before each test)."""
    r0 = sc.command_values[0]
    if sc.circuit == "full":
        if sc.command_kind in ("speed", "source-speed"):
            return steady_state_full(c, r0)
        return steady_state_fixed_angle(c, r0)
    if sc.circuit == "pump-relief":
        return steady_state_pump(c, r0)
    if sc.circuit == "valve-bench":
        th = c.p[L.P_THMAX]
        return SteadyState(th, node_pressure(c, c.p[L.P_KQP] * math.tan(th)), 0.0, 0.0, 0.0)
    return SteadyState(0.0, 0.0, 0.0, 0.0, 0.0)


def substeps_for(c: Circuit, sc: Scenario, substeps: int | None = None) -> int:
    """Plant steps per control period: the scenario's, raised where the plant is stiffer."""
    n = substeps or sc.substeps
    dt_c = 1.0 / sc.control_rate
    tau = stiff_time_constant(c)
    # classical RK4 is stable for dt < 2.78 tau on a real pole; keep dt <= tau for accuracy
    need = int(math.ceil(dt_c / tau))
    if need > MAX_SUBSTEPS:
        raise SimulationError(0.0, {"shortest_time_constant_s": tau, "substeps_needed": float(need)}, sc.name,
                              reason="the plant is too stiff for the fixed-step engine (check fluid.bulk_modulus, "
                                     "volumes, relief.override and solver.friction_smoothing)")
    return max(n, need)


def ripple_arrays(sc: Scenario, n: int, dt_c: float, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Ripple amplitudes, seeded phases and per-step rotations, and the seeded spurt noise."""
    g = sc.params.get
    rip = np.zeros(L.N_RIP)
    noise = np.zeros(n)
    if not sc.ripple:
        return rip, noise
    rng = np.random.default_rng(sc.seed)
    rip[L.R_ON] = 1.0
    for key, i0 in (("pump_shaft", L.R_A1_0), ("piston", L.R_A9_0), ("motor_shaft", L.R_M1_0),
                    ("motor_2nd", L.R_M2_0), ("motor_4th", L.R_M4_0)):
        rip[i0], rip[i0 + 1] = g(f"ripple.{key}"), g(f"ripple.{key}_per_10MPa")
    rip[L.R_COMM], rip[L.R_NBARS] = g("ripple.commutator"), g("ripple.commutator_bars")
    ph = rng.uniform(0.0, 2.0 * math.pi, 6)
    wp = g("pump.speed")
    rip[L.R_P1C], rip[L.R_P1S] = math.cos(ph[0]), math.sin(ph[0])
    rip[L.R_P9C], rip[L.R_P9S] = math.cos(ph[1]), math.sin(ph[1])
    rip[L.R_ROT1C], rip[L.R_ROT1S] = math.cos(wp * dt), math.sin(wp * dt)
    rip[L.R_ROT9C], rip[L.R_ROT9S] = math.cos(9 * wp * dt), math.sin(9 * wp * dt)
    for (ic, is_), phi in zip(((L.R_PHM1C, L.R_PHM1S), (L.R_PHM2C, L.R_PHM2S), (L.R_PHM4C, L.R_PHM4S)), ph[2:5]):
        rip[ic], rip[is_] = math.cos(phi), math.sin(phi)
    rip[L.R_PHCOMM] = ph[5]
    noise = ripple_model.spurts(n, dt_c, g("ripple.spurt_rate"), g("ripple.spurt_size"), rng)
    return rip, noise


def simulate(scenario: Scenario | str, *, params: ParameterSet | str | None = None,
             overrides: Mapping[str, Any] | None = None, substeps: int | None = None,
             initial: SteadyState | None = None) -> Result:
    """Run one scenario with the compiled engine.

    Parameters
    ----------
    scenario : Scenario or str
        A loaded scenario, a shipped name (``"standard-step"``) or a TOML path.
    params : ParameterSet or str, optional
        Replaces the scenario's parameter set.
    overrides : mapping, optional
        Dotted-key overrides, units allowed: ``{"load.backpressure": "6.9 MPa"}``.
    substeps : int, optional
        Plant steps per control period (default: the scenario's, raised for stiffness).
    initial : SteadyState, optional
        Initial condition (default: the steady state at the first command).
    """
    if isinstance(scenario, str):
        sc = load_scenario(scenario, overrides, params=params)
    else:
        sc = scenario
        if params is not None:
            from ..params import load as load_params

            sc = sc.with_(params=load_params(params) if isinstance(params, str) else params)
        if overrides:
            sc = sc.set(overrides)
    c = build_circuit(sc.params, sc)
    kind = _cmd_kind(sc)
    if kind == CMD_FIXED:
        c.p[L.P_SWFIXED] = 1.0
    if kind == CMD_SOURCE:
        c.p[L.P_SWFIXED] = 1.0
        c.p[L.P_HASFLOWSRC] = 1.0
    ss = initial or initial_state(c, sc)
    if kind == CMD_SPEED:
        c.cp_sw[C.SW_PNOM] = steady_state_full(c, sc.command_values[-1]).pressure
    y0 = ss.state()
    n_sub = substeps_for(c, sc, substeps)
    dt_c = 1.0 / sc.control_rate
    n = int(round(sc.duration * sc.control_rate))
    rec = np.zeros((n + 1, L.N_COL))
    vol = np.zeros(L.N_VOL)
    err = np.zeros(L.N_STATE + 1)
    cs_sw = np.zeros(C.N_CS)
    cs_sw[C.S_I] = ss.u_dc
    cs_by = np.zeros(C.N_CS)
    rip, noise = ripple_arrays(sc, n + 1, dt_c, dt_c / n_sub)
    cmdx = np.zeros(L.N_CMDX)
    cmdx[L.K_SINEAMP], cmdx[L.K_SINEFREQ], cmdx[L.K_SINET0] = sc.sine
    cmdx[L.K_BYSET] = sc.bypass_setpoint
    status = run_loop(c.p, c.te_grid, c.cp_sw, c.cp_by, y0, cs_sw, cs_by, kind,
                      np.asarray(sc.command_times, float), np.asarray(sc.command_values, float),
                      sc.interpolation == "linear", dt_c, n, n_sub, sc.delay_samples, ss.u_dc,
                      rip, noise, cmdx, rec, vol, err)
    if status != 0:
        state = dict(zip(L.STATE_NAMES, err[1:]))
        raise SimulationError(err[0] * dt_c, state, sc.name)
    return Result(scenario=sc, data=rec, volumes=dict(zip(("pump", "motor", "bypass", "leak", "relief", "cavitation"), vol)),
                  initial=ss, substeps=n_sub, circuit=c)
