"""Linearisation of the compiled plant and the critical gain of the sampled P loop.

The thesis found every controller's critical gain and period "for the linearized model of
Appendix B ... at various operating points" (Section 3.2, step 1).  Here:

1. an operating point (a steady state of the compiled plant: circuit.steady_state);
2. the Jacobian of ``circuit.plant.rhs`` there by central differences (A, B, C, D in SI);
3. the 1 kHz sample-and-hold: ZOH discretisation at the control period, plus the engine's
   optional extra delay of whole samples (SPEC Conventions: the output computed from sample
   k is held from k to k+1);
4. the P controller closing the loop, ``u_k = -sign K y_k``; ``K_cr`` is the smallest gain at
   which a closed-loop eigenvalue reaches the unit circle, and its angle gives the frequency.

What the linearisation leaves out (by construction, not by choice of numbers):
- Coulomb friction: with the exact friction mode the sliding swashplate/motor sees a
  constant -T_fc (sw_mode = m_mode = +1), which has no Jacobian; stiction and the stuck
  state are not linear at all.  Friction makes small oscillations die, so the nonlinear
  rig (and the simulator with friction on) needs a larger gain or a larger excitation to
  oscillate at low pressure (tuning.simulate shows by how much).
- hard stops, the +-10 V output limit, the amplifier current limit, the valve's one-sided
  conditioner and its rated-current limit: all inactive at an interior operating point.
- T_e(P)'s dependence on pressure: it multiplies (K_amp u - i), which is zero at a steady
  state, so holding 1/T_e at the operating pressure is exact to first order.

SI throughout: the swashplate loop's gain is V/rad (``* DEG`` gives V/deg, the thesis's unit,
SPEC Conventions), the bypass loop's V/(rad/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import matrix_balance
from scipy.optimize import brentq

from ..circuit import layout as L
from ..circuit.build import Circuit, build_circuit
from ..circuit.plant import inverse_time_constant, rhs
from ..circuit.steady_state import SteadyState, steady_state_fixed_angle, steady_state_full, steady_state_pump
from ..components import servo_valve
from ..params import ParameterSet
from ..units import DEG, MPA

__all__ = [
    "OperatingPoint", "LinearPlant", "CriticalGain", "pump_scenario", "full_scenario",
    "pump_operating_point", "full_operating_point", "bypass_operating_point", "linearize",
    "linearize_pump", "linearize_bypass", "linearize_full_swash", "critical_gain_discrete",
    "critical_gain_linear", "critical_gain_continuous", "stable_range_discrete", "pump_critical_gain", "calibrate_amplifier_gain", "DEFAULT_ANGLE", "PLANT_STATES",
]

#: rhs state order (the motor angle, which no derivative depends on, is left out)
PLANT_STATES = ("swash_angle_rad", "swash_speed_rad_s", "dc_current_A", "pump_pressure_Pa",
                "motor_speed_rad_s", "valve_spool_m3_s", "valve_spool_rate_m3_s2", "hose_wall_volume_m3")
PLANT_INPUTS = ("dc_cmd_V", "valve_cmd_V", "source_cmd")
_STATE_SCALE = np.array([0.1, 1.0, 1.0, 1e6, 100.0, 1e-4, 2e-2, 1e-7])  # typical magnitudes (SI)
_INPUT_SCALE = np.array([1.0, 1.0, 1.0])

#: default operating angle of the pump loop: the middle of the thesis's 2 -> 14 deg step
DEFAULT_ANGLE = 8.0 * DEG


# --------------------------------------------------------------------------- scenarios
def pump_scenario(pset: ParameterSet, pressure: float, angle: float = DEFAULT_ANGLE, *, duration: float = 1.0,
                  times=(0.0,), values=None, name: str = "tune-pump", extra: dict | None = None):
    """A ``pump-relief`` scenario (Section 3.1.2): the test relief valve at ``pressure`` [Pa],
    a P controller (gains set later) and an angle command [rad] (default: held at ``angle``)."""
    from ..scenarios import make_scenario

    vals = values if values is not None else (angle,)
    f = {"scenario.name": name, "scenario.circuit": "pump-relief", "bench.relief_setting": float(pressure),
         "scenario.duration": float(duration), "command.times": [float(t) for t in times],
         "command.values": [float(v) for v in vals], "swash_controller.kind": "pid",
         "swash_controller.kp": "0 V/deg", "swash_controller.ki": "0 V/(deg*s)", "swash_controller.kd": "0 V*s/deg"}
    f.update(extra or {})
    return make_scenario(params=pset, **f)


def full_scenario(pset: ParameterSet, backpressure: float, speed: float = 100.0, *, flywheel: bool = False,
                  bypass: bool = False, duration: float = 1.0, name: str = "tune-full", extra: dict | None = None,
                  times=(0.0,), values=None):
    """A ``full`` circuit scenario at RV2 ``backpressure`` [Pa], speed command [rad/s]."""
    from ..scenarios import make_scenario

    vals = values if values is not None else (speed,)
    f = {"scenario.name": name, "scenario.circuit": "full", "load.backpressure": float(backpressure),
         "load.flywheel": bool(flywheel), "bypass.enabled": bool(bypass), "scenario.duration": float(duration),
         "command.times": [float(t) for t in times], "command.values": [float(v) for v in vals]}
    f.update(extra or {})
    return make_scenario(params=pset, **f)


# --------------------------------------------------------------------------- operating points
@dataclass(frozen=True)
class OperatingPoint:
    """A steady state of the compiled plant and the inputs that hold it (SI)."""

    circuit: Circuit
    x: np.ndarray                 # PLANT_STATES order
    u: np.ndarray                 # PLANT_INPUTS order
    te: float                     # electrical time constant used [s]
    label: str = ""
    setting: float = 0.0          # the pressure the operator set [Pa] (relief or RV2 setting)
    ff_gain: float = 0.0          # d(theta_cmd)/dP of the D.10 feedforward [rad/Pa] (full circuit)

    def __post_init__(self) -> None:
        # the hose wall (circuit/plant.py; zero in the literal set) is in equilibrium with P
        if len(self.x) == len(PLANT_STATES):
            self.x[7] = self.circuit.p[L.P_CW] * max(float(self.x[3]), 0.0)

    @property
    def pressure(self) -> float:
        """Node (pump) pressure [Pa]."""
        return float(self.x[3])

    def residual(self) -> np.ndarray:
        """State derivatives at the point without the (constant) Coulomb terms: ~0."""
        p = self.circuit.p.copy()
        p[L.P_FRICMODE] = 0.0
        p[L.P_TFC] = 0.0
        p[L.P_TFM] = 0.0
        r = _f(p, self.x, self.u, 1.0 / self.te)
        # the motor's Coulomb friction is part of the steady state (Eq D.7): add it back
        if p[L.P_HASMOTOR] != 0.0 and self.x[4] > 0.0:
            r[4] -= self.circuit.p[L.P_TFM] * p[L.P_INVJM]
        return r


def _x_from_ss(ss: SteadyState) -> np.ndarray:
    x = np.zeros(len(PLANT_STATES))
    x[0], x[2], x[3], x[4] = ss.theta, ss.current, ss.pressure, ss.omega
    return x


def _te_at(c: Circuit, pressure: float, te: float | None) -> float:
    if te is not None:
        if not te > 0:
            raise ValueError(f"te={te!r} s; must be > 0")
        return float(te)
    return 1.0 / float(inverse_time_constant(c.te_grid, max(pressure, 0.0)))


def pump_operating_point(pset: ParameterSet, pressure: float, angle: float = DEFAULT_ANGLE,
                         te: float | None = None) -> OperatingPoint:
    """The pump against its test relief valve set at ``pressure`` [Pa], swashplate held at
    ``angle`` [rad] (Section 3.1.2).  The node pressure sits a little above the setting (the
    relief valve's override at the pump's flow); ``te`` [s] replaces T_e(P) of the set."""
    sc = pump_scenario(pset, pressure, angle)
    c = build_circuit(sc.params, sc)
    ss = steady_state_pump(c, angle)
    u = np.array([ss.u_dc, 0.0, 0.0])
    return OperatingPoint(c, _x_from_ss(ss), u, _te_at(c, ss.pressure, te), f"pump-relief {pressure / MPA:g} MPa",
                          float(pressure))


def full_operating_point(pset: ParameterSet, backpressure: float, speed: float = 100.0, *, flywheel: bool = False,
                         te: float | None = None) -> OperatingPoint:
    """The full circuit running steadily at ``speed`` [rad/s] against RV2 at ``backpressure``
    (valve closed; the swashplate loop closes around the D.10 feedforward angle)."""
    sc = full_scenario(pset, backpressure, speed, flywheel=flywheel)
    c = build_circuit(sc.params, sc)
    ss = steady_state_full(c, speed)
    p = c.p
    if not (p[L.P_THMIN] < ss.theta < p[L.P_THMAX]):
        raise ValueError(f"speed {speed:g} rad/s needs the swashplate at a stop ({math.degrees(ss.theta):.3g} deg)")
    ct = p[L.P_CTP] + p[L.P_CM]
    ff = ct / p[L.P_KQP] * math.cos(ss.theta) ** 2     # d atan((D_m w + C_t P)/K_q) / dP
    return OperatingPoint(c, _x_from_ss(ss), np.array([ss.u_dc, 0.0, 0.0]), _te_at(c, ss.pressure, te),
                          f"full {backpressure / MPA:g} MPa, {speed:g} rad/s" + (", flywheel" if flywheel else ""),
                          float(backpressure), ff)


def bypass_operating_point(pset: ParameterSet, backpressure: float = 4e6, speed: float = 100.0, *,
                           angle: float | None = None, flywheel: bool = False, source: bool = False) -> OperatingPoint:
    """Section 4.3.1: the full circuit, pump held at full stroke (``angle``, default the
    maximum stop), RV2 at ``backpressure``, the bypass valve open just enough that the motor
    runs at ``speed`` [rad/s].  ``source=True``: the engine's prescribed-flow source
    (``command.kind = "source-speed"``) delivering the same flow at that point instead of the
    held pump (the two differ only by the pump's leakage slope C_t dP).  Raises ValueError
    when the pump cannot deliver that speed or the valve cannot pass the excess within its
    rated current."""
    sc = full_scenario(pset, backpressure, speed, flywheel=flywheel, bypass=True)
    c = build_circuit(sc.params, sc)
    p = c.p
    p[L.P_SWFIXED] = 1.0
    th = p[L.P_THMAX] if angle is None else float(angle)
    ss = steady_state_full(c, speed)                    # P and the motor at that speed
    pr = ss.pressure
    ct = p[L.P_CTP] + p[L.P_CM]
    q_pump = p[L.P_KQP] * math.tan(th)
    q_v = q_pump - p[L.P_DM] * speed - ct * pr
    free = steady_state_fixed_angle(c, th)
    if q_v <= 0.0:
        raise ValueError(f"at {math.degrees(th):.3g} deg the pump gives only {free.omega:.4g} rad/s at "
                         f"{backpressure / MPA:g} MPa: nothing left for the bypass at {speed:g} rad/s")
    spool = q_v / (servo_valve.sqrt_drop(pr, p[L.P_PLAM]) * p[L.P_INVSQRTPR])
    ic = spool / p[L.P_KQ]
    if ic >= p[L.P_IRATED]:
        raise ValueError(f"the valve would need {ic * 1e3:.3g} mA (> rated {p[L.P_IRATED] * 1e3:.3g} mA)")
    x = np.zeros(len(PLANT_STATES))
    x[0], x[3], x[4], x[5] = th, pr, speed, spool
    u_s = 0.0
    if source:
        p[L.P_HASFLOWSRC] = 1.0
        u_s = q_pump - ct * pr                          # motor-flow part of the source (it adds C_t P itself)
    u = np.array([0.0, ic / p[L.P_KA], u_s])
    return OperatingPoint(c, x, u, _te_at(c, pr, None), f"bypass {backpressure / MPA:g} MPa, {speed:g} rad/s"
                          + (" (flow source)" if source else ""), float(backpressure))


def expm(M: np.ndarray) -> np.ndarray:
    """Matrix exponential of a small dense matrix: diagonal balancing (the plant's SI states
    span 1e-4 to 1e7), then scaling and squaring with an 18-term Taylor series.  Agrees with a
    50-digit reference to ~1e-15 elementwise on the plants here, where scipy.linalg.expm loses
    up to 1e-2 on the smallest entries of the badly scaled bypass plant (and costs ~5 ms)."""
    M = np.asarray(M, float)
    if M.size == 0:
        return np.eye(0)
    bal, T = matrix_balance(M, permute=False)
    t = np.diag(T)
    return _expm_taylor(bal) * (t[:, None] / t[None, :])


def _expm_taylor(M: np.ndarray) -> np.ndarray:
    nrm = float(np.max(np.sum(np.abs(M), axis=1)))
    s = int(math.ceil(math.log2(nrm / 0.25))) if nrm > 0.25 else 0
    X = M / 2.0 ** s
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 19):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


# --------------------------------------------------------------------------- Jacobian
def _f(p: np.ndarray, x: np.ndarray, u: np.ndarray, inv_te: float) -> np.ndarray:
    vw = x[7] if p[L.P_CW] != 0.0 else math.nan
    r = rhs(p, x[0], x[1], x[2], x[3], x[4], x[5], x[6], u[0], u[1], u[2], inv_te, 1.0, 1.0, 1.0, 0.0, vw)
    return np.array(r[:7] + (r[12],))


def _active_states(p: np.ndarray) -> list[int]:
    idx = []
    if p[L.P_SWFIXED] == 0.0:
        idx += [0, 1, 2]
    idx.append(3)
    if p[L.P_HASMOTOR] != 0.0:
        idx.append(4)
    if p[L.P_HASVALVE] != 0.0:
        idx += [5, 6]
    if p[L.P_CW] != 0.0:
        idx.append(7)                  # the hose wall's stored volume (circuit/plant.py)
    return idx


def jacobian(op: OperatingPoint, rel_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of all PLANT_STATES and PLANT_INPUTS at ``op`` by central differences.

    The exact friction mode is forced (a sliding Coulomb term is a constant, no Jacobian);
    the plant array is copied, never changed.
    """
    p = op.circuit.p.copy()
    p[L.P_FRICMODE] = 0.0
    ite = 1.0 / op.te
    n, m = len(PLANT_STATES), len(PLANT_INPUTS)
    A = np.zeros((n, n))
    B = np.zeros((n, m))
    for j in range(n):
        h = rel_step * max(abs(op.x[j]), _STATE_SCALE[j])
        xp, xm = op.x.copy(), op.x.copy()
        xp[j] += h
        xm[j] -= h
        A[:, j] = (_f(p, xp, op.u, ite) - _f(p, xm, op.u, ite)) / (2 * h)
    for j in range(m):
        h = rel_step * max(abs(op.u[j]), _INPUT_SCALE[j])
        up, um = op.u.copy(), op.u.copy()
        up[j] += h
        um[j] -= h
        B[:, j] = (_f(p, op.x, up, ite) - _f(p, op.x, um, ite)) / (2 * h)
    return A, B


# --------------------------------------------------------------------------- linear plant
@dataclass(frozen=True)
class LinearPlant:
    """A single-input single-output linearised loop plant (continuous, SI), with the sample
    period and extra delay the engine runs it at.

    ``sign``: the P controller is ``u = -sign K y`` (+1 for the swashplate loop, where
    u = K (theta_cmd - theta); -1 for the bypass, where u = K (omega - omega_cmd)).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    input: str
    output: str
    dt: float = 1e-3
    delay: int = 0
    sign: float = 1.0
    op: OperatingPoint | None = field(default=None, repr=False, compare=False)
    gain_unit: str = "V/rad"

    def with_(self, **changes) -> "LinearPlant":
        return replace(self, **changes)

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.A)

    def discrete(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(Ad, Bd, Cd, Dd): ZOH at dt, then ``delay`` samples of pure delay on the input."""
        n = self.A.shape[0]
        M = np.zeros((n + 1, n + 1))
        M[:n, :n], M[:n, n:] = self.A, self.B
        E = expm(M * self.dt)
        Ad, Bd = E[:n, :n], E[:n, n:]
        Cd, Dd = self.C.copy(), self.D.copy()
        if self.delay:
            d = self.delay
            Aa = np.zeros((n + d, n + d))
            Aa[:n, :n] = Ad
            Aa[:n, n:n + 1] = Bd               # the oldest buffered command drives the plant
            for k in range(d - 1):
                Aa[n + k, n + k + 1] = 1.0
            Ba = np.zeros((n + d, 1))
            Ba[n + d - 1, 0] = 1.0
            Ad, Bd = Aa, Ba
            Cd = np.hstack([Cd, np.zeros((1, d))])
        return Ad, Bd, Cd, Dd

    def to_control(self, discrete: bool = True):
        """The plant as a python-control ``StateSpace`` (discrete with dt, or continuous)."""
        import control

        if discrete:
            Ad, Bd, Cd, Dd = self.discrete()
            return control.ss(Ad, Bd, Cd, Dd, self.dt, inputs=[self.input], outputs=[self.output])
        return control.ss(self.A, self.B, self.C, self.D, inputs=[self.input], outputs=[self.output],
                          states=list(self.states))

    def to_tf(self, discrete: bool = True):
        """The plant as a python-control ``TransferFunction`` (y/u; multiply by -sign for the loop)."""
        import control

        return control.ss2tf(self.to_control(discrete))

    def frequency_response(self, f_hz: np.ndarray, discrete: bool = True) -> np.ndarray:
        """y/u at frequencies [Hz] (numpy only, no python-control needed)."""
        f_hz = np.asarray(f_hz, float)
        if discrete:
            Ad, Bd, Cd, Dd = self.discrete()
            zs = np.exp(1j * 2 * np.pi * f_hz * self.dt)
        else:
            Ad, Bd, Cd, Dd = self.A, self.B, self.C, self.D
            zs = 1j * 2 * np.pi * f_hz
        n = Ad.shape[0]
        return np.array([(Cd @ np.linalg.solve(z * np.eye(n) - Ad, Bd) + Dd)[0, 0] for z in zs])


def linearize(op: OperatingPoint, input: str, output: str | np.ndarray, *, dt: float = 1e-3, delay: int = 0,
              sign: float = 1.0, gain_unit: str = "V/rad") -> LinearPlant:
    """SISO linear plant at ``op`` from ``input`` (a PLANT_INPUTS name) to ``output`` (a
    PLANT_STATES name, or a row over all PLANT_STATES), keeping the configuration's states."""
    A, B = jacobian(op)
    keep = _active_states(op.circuit.p)
    if isinstance(output, str):
        row = np.zeros(len(PLANT_STATES))
        row[PLANT_STATES.index(output)] = 1.0
        out_name = output
    else:
        row = np.asarray(output, float)
        out_name = "y"
    dropped = [i for i in range(len(PLANT_STATES)) if i not in keep and row[i] != 0.0]
    if dropped:
        raise ValueError(f"output uses states the configuration does not have: {[PLANT_STATES[i] for i in dropped]}")
    j = PLANT_INPUTS.index(input)
    return LinearPlant(A[np.ix_(keep, keep)], B[keep, j:j + 1], row[keep][None, :], np.zeros((1, 1)),
                       tuple(PLANT_STATES[i] for i in keep), input, out_name, dt, delay, sign, op, gain_unit)


def linearize_pump(pset: ParameterSet, pressure: float, angle: float = DEFAULT_ANGLE, *, te: float | None = None,
                   dt: float = 1e-3, delay: int = 0) -> LinearPlant:
    """Swashplate loop of the Chapter 3 test rig (pump against its relief valve at ``pressure``):
    DC motor command [V] to swashplate angle [rad]; states angle, speed, current, pressure."""
    op = pump_operating_point(pset, pressure, angle, te)
    return linearize(op, "dc_cmd_V", "swash_angle_rad", dt=dt, delay=delay, sign=1.0)


def linearize_full_swash(pset: ParameterSet, backpressure: float, speed: float = 100.0, *, flywheel: bool = False,
                         te: float | None = None, dt: float = 1e-3, delay: int = 0) -> LinearPlant:
    """Swashplate loop inside the full circuit (Section 5.3): command [V] to the loop's error
    signal theta - d(theta_ff)/dP P (the D.10 feedforward reads the measured pressure)."""
    op = full_operating_point(pset, backpressure, speed, flywheel=flywheel, te=te)
    row = np.zeros(len(PLANT_STATES))
    row[0], row[3] = 1.0, -op.ff_gain
    return linearize(op, "dc_cmd_V", row, dt=dt, delay=delay, sign=1.0)


def linearize_bypass(pset: ParameterSet, backpressure: float = 4e6, speed: float = 100.0, *,
                     angle: float | None = None, flywheel: bool = False, dt: float = 1e-3,
                     delay: int = 0, source: bool = False) -> LinearPlant:
    """Bypass loop of Section 4.3.1: valve command [V] to motor speed [rad/s], pump at full
    stroke (or the engine's flow source, ``source=True``); the controller acts on
    omega - omega_cmd (sign -1)."""
    op = bypass_operating_point(pset, backpressure, speed, angle=angle, flywheel=flywheel, source=source)
    return linearize(op, "valve_cmd_V", "motor_speed_rad_s", dt=dt, delay=delay, sign=-1.0,
                     gain_unit="V/(rad/s)")


# --------------------------------------------------------------------------- critical gain
@dataclass(frozen=True)
class CriticalGain:
    """Critical proportional gain and the frequency of the oscillation it starts (SI gain).

    ``kcr`` in V/rad (swashplate) or V/(rad/s) (bypass); ``freq_hz``; ``pcr`` = 1/freq [s].
    ``pressure`` [Pa] is the operating point's set pressure.  ``info`` holds method details
    (runs, tolerance, classification, ...).
    """

    pressure: float
    method: str
    kcr: float
    freq_hz: float
    gain_unit: str = "V/rad"
    info: dict = field(default_factory=dict, compare=False)

    @property
    def pcr(self) -> float:
        return 1.0 / self.freq_hz if self.freq_hz > 0 else math.nan

    @property
    def kcr_deg(self) -> float:
        """Kcr in V/deg (swashplate loop; the thesis's unit)."""
        return self.kcr * DEG

    @property
    def kcr_display(self) -> float:
        return self.kcr * DEG if self.gain_unit == "V/rad" else self.kcr

    @property
    def display_unit(self) -> str:
        return "V/deg" if self.gain_unit == "V/rad" else self.gain_unit


def _closed_loop(Ad, Bd, Cd, Dd, k: float, sign: float) -> np.ndarray:
    # u = -sign k (C x + D u)  ->  u = -sign k C x / (1 + sign k D)
    g = sign * k / (1.0 + sign * k * Dd[0, 0])
    return Ad - g * (Bd @ Cd)


def _rho(Ad, Bd, Cd, Dd, k, sign) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(_closed_loop(Ad, Bd, Cd, Dd, k, sign)))))


def stable_range_discrete(Ad, Bd, Cd, Dd, dt: float, sign: float = 1.0, k_scale: float | None = None,
                          rtol: float = 1e-10) -> tuple[float, float, float]:
    """(K_min, K_cr, f_cr [Hz]) of the sampled loop x+ = Ad x + Bd u, u = -sign K y: the first
    range of gains K > 0 in which every closed-loop eigenvalue lies inside the unit circle, and
    the frequency at which the loop leaves it at K_cr.

    K_min is 0 for an asymptotically stable open loop (and for poles on the unit circle that a
    small gain stabilises, e.g. an integrator); it is > 0 when the open loop is unstable but a
    P gain stabilises it (the full circuit: the pressure torque K_p1 P closes a positive loop,
    SPEC).  Gains are scanned from 1e-3 to 1e5 x the inverse DC gain in steps of a factor 1.5
    (a stable window narrower than that could be missed), then refined by Brent's method.
    K_cr = nan when the loop is still stable at the end of the scan; ValueError when no gain
    in the scan stabilises it.
    """
    Ad, Bd, Cd, Dd = (np.atleast_2d(np.asarray(a, float)) for a in (Ad, Bd, Cd, Dd))
    n = Ad.shape[0]
    if k_scale is None:
        try:
            g0 = abs(float((Cd @ np.linalg.solve(np.eye(n) - Ad, Bd) + Dd)[0, 0]))
        except np.linalg.LinAlgError:
            g0 = 0.0
        if not (math.isfinite(g0) and g0 > 0):     # an integrating plant: scale by the gain at Nyquist
            g0 = abs(float((Cd @ np.linalg.solve(-np.eye(n) - Ad, Bd) + Dd)[0, 0])) or 1.0
        k_scale = 1.0 / g0

    def rho(k):
        return _rho(Ad, Bd, Cd, Dd, k, sign)

    ks = k_scale * 1.5 ** np.arange(-18, 30)
    r0 = rho(0.0)
    if r0 <= 1.0 + 1e-12 and rho(ks[0] * 1e-3) < 1.0:
        kmin, start = 0.0, 0
    else:
        i = next((j for j, k in enumerate(ks) if rho(k) < 1.0), None)
        if i is None:
            raise ValueError(f"the open loop is unstable (spectral radius {r0:.6f}) and no P gain in "
                             f"[{ks[0]:.3g}, {ks[-1]:.3g}] stabilises it: no critical gain")
        prev = ks[i - 1] if i > 0 else 0.0
        kmin = brentq(lambda k: rho(k) - 1.0, prev, ks[i], rtol=rtol, xtol=1e-300) if prev > 0 else 0.0
        start = i
    lo = ks[start] if kmin > 0 else 0.0
    hi = math.nan
    for k in ks[start:]:
        if k <= lo:
            continue
        if rho(k) >= 1.0:
            hi = k
            break
        lo = k
    if not math.isfinite(hi):
        return float(kmin), math.nan, math.nan
    kcr = brentq(lambda k: rho(k) - 1.0, lo, hi, rtol=rtol, xtol=1e-300)
    ev = np.linalg.eigvals(_closed_loop(Ad, Bd, Cd, Dd, kcr, sign))
    z = ev[np.argmax(np.abs(ev))]
    return float(kmin), float(kcr), float(abs(np.angle(z)) / (2 * np.pi * dt))


def critical_gain_discrete(Ad, Bd, Cd, Dd, dt: float, sign: float = 1.0, k_scale: float | None = None,
                           rtol: float = 1e-10) -> tuple[float, float]:
    """(K_cr, f_cr [Hz]) of the sampled loop x+ = Ad x + Bd u, u = -sign K y: the gain at which
    the first stable range of :func:`stable_range_discrete` ends (the smallest K at which a
    closed-loop eigenvalue reaches the unit circle, for a stable open loop)."""
    _, kcr, f = stable_range_discrete(Ad, Bd, Cd, Dd, dt, sign, k_scale, rtol)
    return kcr, f


def critical_gain_continuous(A, B, C, D, sign: float = 1.0) -> tuple[float, float]:
    """(K_cr, f_cr) of the continuous loop (no sample-and-hold), for comparison."""
    A, B, C, D = (np.atleast_2d(np.asarray(a, float)) for a in (A, B, C, D))

    def alpha(k):
        g = sign * k / (1.0 + sign * k * D[0, 0])
        return float(np.max(np.linalg.eigvals(A - g * (B @ C)).real))

    if alpha(0.0) >= 0:
        raise ValueError("the open loop is not asymptotically stable: no critical gain")
    g0 = abs(float((C @ np.linalg.solve(-A, B) + D)[0, 0]))
    ks = (1.0 / g0 if g0 > 0 else 1.0) * 1.5 ** np.arange(-18, 36)
    lo, hi = 0.0, math.nan
    for k in ks:
        if alpha(k) >= 0:
            hi = k
            break
        lo = k
    if not math.isfinite(hi):
        return math.nan, math.nan
    kcr = brentq(alpha, lo, hi, rtol=1e-10)
    g = sign * kcr / (1.0 + sign * kcr * D[0, 0])
    ev = np.linalg.eigvals(A - g * (B @ C))
    return float(kcr), float(abs(ev[np.argmax(ev.real)].imag) / (2 * np.pi))


def critical_gain_linear(plant: LinearPlant, *, sampled: bool = True, pressure: float | None = None) -> CriticalGain:
    """Critical gain of ``plant``'s P loop: sampled (ZOH at plant.dt, the engine's timing) or
    continuous.  Returns a :class:`CriticalGain` (method "linearize" or "continuous")."""
    kmin = 0.0
    if sampled:
        kmin, kcr, f = stable_range_discrete(*plant.discrete(), plant.dt, plant.sign)
    else:
        kcr, f = critical_gain_continuous(plant.A, plant.B, plant.C, plant.D, plant.sign)
    p = pressure if pressure is not None else (plant.op.setting if plant.op is not None else math.nan)
    info = {"te_s": plant.op.te if plant.op is not None else math.nan,
            "node_pressure_Pa": plant.op.pressure if plant.op is not None else math.nan,
            "dt_s": plant.dt, "delay": plant.delay, "kmin": kmin}
    return CriticalGain(float(p), "linearize" if sampled else "continuous", kcr, f, plant.gain_unit, info)


def pump_critical_gain(pset: ParameterSet, pressure: float, angle: float = DEFAULT_ANGLE, *,
                       te: float | None = None, dt: float = 1e-3, delay: int = 0,
                       sampled: bool = True) -> CriticalGain:
    """Linearised critical gain of the swashplate P loop at relief ``pressure`` [Pa]."""
    return critical_gain_linear(linearize_pump(pset, pressure, angle, te=te, dt=dt, delay=delay), sampled=sampled)


# --------------------------------------------------------------------------- amplifier gain
def calibrate_amplifier_gain(pset: ParameterSet, kcr_target: float = 0.14, pressure: float = 0.0,
                             angle: float = DEFAULT_ANGLE, *, sampled: bool = True) -> float:
    """The current-mode amplifier gain [A/V] at which the linearised P loop at ``pressure``
    [Pa] has ``Kcr = kcr_target`` [V/deg] (Table 3.1 at 0 MPa: 0.14; SPEC Conventions: the
    1 kHz loop, ``sampled=True``; ``sampled=False`` calibrates the continuous loop instead).
    K_cr scales exactly as 1/K_amp (K_amp u is the loop's only use of u), so one evaluation
    suffices; the result is checked by a second."""
    if pset["amplifier.mode"] != "current":
        raise ValueError("calibrate_amplifier_gain applies to amplifier.mode = current")

    def kcr(ps):
        return pump_critical_gain(ps, pressure, angle, sampled=sampled).kcr_deg

    k0 = pset["amplifier.gain"]
    gain = k0 * kcr(pset) / kcr_target
    if abs(kcr(pset.derive({"amplifier.gain": gain})) / kcr_target - 1.0) > 1e-6:  # pragma: no cover
        gain = brentq(lambda g: kcr(pset.derive({"amplifier.gain": g})) - kcr_target, 0.1 * gain, 10 * gain,
                      rtol=1e-10)
    return float(gain)
