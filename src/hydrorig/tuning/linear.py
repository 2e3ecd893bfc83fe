"""Linearisation of the compiled plant and the critical gain of the sampled P loop.

The thesis found every controller's critical gain and period "for the linearized model of
Appendix B ... at various operating points" (Section 3.2, step 1).  Here:

1. an operating point (a steady state of the compiled plant: circuit.steady_state);
2. the Jacobian of the circuit's generated right-hand side there by central differences (A, B,
   C, D in SI, states named as the circuit names them: ``plate.theta``, ``line.pressure``...);
3. the 1 kHz sample-and-hold: ZOH discretisation at the control period, plus the engine's
   optional extra delay of whole samples (docs/conventions.md, timing: the output computed from sample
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

SI throughout: the swashplate loop's gain is V/rad (``* DEG`` gives V/deg, the thesis's unit), the bypass loop's V/(rad/s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import matrix_balance
from scipy.optimize import brentq

from ..circuit.build import Circuit
from ..circuit.steady_state import SteadyState, steady_state_fixed_angle, steady_state_full, steady_state_pump
from ..components import servo_valve
from ..components.dc_motor import inverse_time_constant
from ..components.pump import flow_coefficient
from ..engine.protocols import PROTOCOLS
from ..engine.simulate import build_for
from ..params import ParameterSet
from ..scenarios import make_scenario
from ..units import DEG, MPA

__all__ = [
    "OperatingPoint",
    "LinearPlant",
    "CriticalGain",
    "pump_scenario",
    "full_scenario",
    "pump_operating_point",
    "full_operating_point",
    "bypass_operating_point",
    "linearize",
    "linearize_pump",
    "linearize_bypass",
    "linearize_full_swash",
    "critical_gain_discrete",
    "critical_gain_linear",
    "critical_gain_continuous",
    "stable_range_discrete",
    "pump_critical_gain",
    "calibrate_amplifier_gain",
    "DEFAULT_ANGLE",
    "PLANT_INPUTS",
]

#: the inputs a loop may be opened at: the DC motor command, the valve command, the source
PLANT_INPUTS = ("dc_cmd_V", "valve_cmd_V", "source_cmd")
_INPUT_KEYS = {"dc_cmd_V": "dc", "valve_cmd_V": "valve", "source_cmd": "source"}
_INPUT_SCALE = np.array([1.0, 1.0, 1.0])
_UNIT_SCALE = {"rad": 0.1, "rad/s": 1.0, "A": 1.0, "Pa": 1e6, "m^3/s": 1e-4, "m^3/s^2": 2e-2, "m^3": 1e-7}

#: default operating angle of the pump loop: the middle of the thesis's 2 -> 14 deg step
DEFAULT_ANGLE = 8.0 * DEG


# --------------------------------------------------------------------------- scenarios
def pump_scenario(
    pset: ParameterSet,
    pressure: float,
    angle: float = DEFAULT_ANGLE,
    *,
    duration: float = 1.0,
    times=(0.0,),
    values=None,
    name: str = "tune-pump",
    extra: dict | None = None,
):
    """A ``pump-relief`` scenario (Section 3.1.2): the test relief valve at ``pressure`` [Pa],
    a P controller (gains set later) and an angle command [rad] (default: held at ``angle``)."""
    vals = values if values is not None else (angle,)
    f = {
        "scenario.name": name,
        "scenario.circuit": "pump-relief",
        "bench.relief_setting": float(pressure),
        "scenario.duration": float(duration),
        "command.times": [float(t) for t in times],
        "command.values": [float(v) for v in vals],
        "swash_controller.kind": "pid",
        "swash_controller.kp": "0 V/deg",
        "swash_controller.ki": "0 V/(deg*s)",
        "swash_controller.kd": "0 V*s/deg",
    }
    f.update(extra or {})
    return make_scenario(params=pset, **f)


def full_scenario(
    pset: ParameterSet,
    backpressure: float,
    speed: float = 100.0,
    *,
    flywheel: bool = False,
    bypass: bool = False,
    duration: float = 1.0,
    name: str = "tune-full",
    extra: dict | None = None,
    times=(0.0,),
    values=None,
):
    """A ``full`` circuit scenario at RV2 ``backpressure`` [Pa], speed command [rad/s]."""
    vals = values if values is not None else (speed,)
    f = {
        "scenario.name": name,
        "scenario.circuit": "full",
        "load.backpressure": float(backpressure),
        "load.flywheel": bool(flywheel),
        "bypass.enabled": bool(bypass),
        "scenario.duration": float(duration),
        "command.times": [float(t) for t in times],
        "command.values": [float(v) for v in vals],
    }
    f.update(extra or {})
    return make_scenario(params=pset, **f)


# --------------------------------------------------------------------------- operating points
@dataclass(frozen=True)
class OperatingPoint:
    """A steady state of a circuit and the inputs that hold it (SI).

    ``x`` is the circuit's state vector (``circuit.state_names``), ``u`` the inputs in
    PLANT_INPUTS order."""

    circuit: Circuit
    x: np.ndarray
    u: np.ndarray
    te: float  # electrical time constant used [s]
    label: str = ""
    setting: float = 0.0  # the pressure the operator set [Pa] (relief or RV2 setting)
    ff_gain: float = 0.0  # d(theta_cmd)/dP of the D.10 feedforward [rad/Pa] (full circuit)

    def __post_init__(self) -> None:
        # parts that start in equilibrium with their node (hose wall) are set from the pressure
        self.x[:] = self.circuit.initial_states(self.x)

    @property
    def pressure(self) -> float:
        """Node (pump) pressure [Pa]."""
        return float(self.x[self.circuit.state_index("line.pressure")])

    def state(self, name: str) -> float:
        """The operating point's value of the circuit state ``name`` (``plate.theta``), SI."""
        return float(self.x[self.circuit.state_index(name)])

    def held(self) -> dict[str, float]:
        """Sliding friction modes (a sliding Coulomb term is a constant) and 1/T_e at ``te``."""
        return {"plate.mode": 1.0, "motor.mode": 1.0, "drive.inv_te": 1.0 / self.te}

    def inputs(self, u: np.ndarray | None = None) -> dict[str, float]:
        """The plant's inputs at the operating point (or ``u``) by the circuit's input names, SI."""
        uu = self.u if u is None else u
        return {_INPUT_KEYS[n]: float(v) for n, v in zip(PLANT_INPUTS, uu)}

    def residual(self) -> np.ndarray:
        """State rates at the point without the swashplate's (constant) Coulomb term: ~0.
        The motor's Coulomb friction is part of its steady state (Eq D.7) and stays."""
        c = self.circuit.with_values({"plate.t_fc": 0.0}) if self.circuit.has("plate") else self.circuit
        return c.rates(self.x, self.inputs(), self.held())[0]


def _x_from_ss(c: Circuit, ss: SteadyState) -> np.ndarray:
    return ss.vector(c)


def _with_te(c: Circuit, te: float | None) -> Circuit:
    """``c`` with the amplifier's T_e(P) replaced by a constant ``te`` [s] (None: as the set has it)."""
    if te is None or "drive.te_grid" not in c.tables:
        return c
    return c.with_tables({"drive.te_grid": np.full(c.tables["drive.te_grid"].shape, float(te))})


def _te_at(c: Circuit, pressure: float, te: float | None) -> float:
    if te is not None:
        if not te > 0:
            raise ValueError(f"te={te!r} s; must be > 0")
        return float(te)
    return 1.0 / float(inverse_time_constant(c.tables["drive.te_grid"], max(pressure, 0.0)))


def pump_operating_point(
    pset: ParameterSet, pressure: float, angle: float = DEFAULT_ANGLE, te: float | None = None
) -> OperatingPoint:
    """The pump against its test relief valve set at ``pressure`` [Pa], swashplate held at
    ``angle`` [rad] (Section 3.1.2).  The node pressure sits a little above the setting (the
    relief valve's override at the pump's flow); ``te`` [s] replaces T_e(P) of the set.

    ``pset``: the parameter set.
    """
    sc = pump_scenario(pset, pressure, angle)
    c = build_for(sc, friction="exact")
    ss = steady_state_pump(c, angle)
    u = np.array([ss.u_dc, 0.0, 0.0])
    te_used = _te_at(c, ss.pressure, te)
    c = _with_te(c, te)
    return OperatingPoint(c, _x_from_ss(c, ss), u, te_used, f"pump-relief {pressure / MPA:g} MPa", float(pressure))


def full_operating_point(
    pset: ParameterSet, backpressure: float, speed: float = 100.0, *, flywheel: bool = False, te: float | None = None
) -> OperatingPoint:
    """The full circuit running steadily at ``speed`` [rad/s] against RV2 at ``backpressure``
    (valve closed; the swashplate loop closes around the D.10 feedforward angle).

    ``pset``: the parameter set; ``flywheel``: with the inertial load of Section 5.3; ``te`` [s]:
    replaces T_e(P) of the set.
    """
    sc = full_scenario(pset, backpressure, speed, flywheel=flywheel)
    c = build_for(sc, friction="exact")
    ss = steady_state_full(c, speed)
    v = c.value
    if not (v("plate.th_min") < ss.theta < v("plate.th_max")):
        raise ValueError(f"speed {speed:g} rad/s needs the swashplate at a stop ({math.degrees(ss.theta):.3g} deg)")
    ct = v("pump.c_tp") + v("motor.c_m")
    ff = ct / v("pump.kq") * math.cos(ss.theta) ** 2  # d atan((D_m w + C_t P)/K_q) / dP
    te_used = _te_at(c, ss.pressure, te)
    c = _with_te(c, te)
    return OperatingPoint(
        c,
        _x_from_ss(c, ss),
        np.array([ss.u_dc, 0.0, 0.0]),
        te_used,
        f"full {backpressure / MPA:g} MPa, {speed:g} rad/s" + (", flywheel" if flywheel else ""),
        float(backpressure),
        ff,
    )


def bypass_operating_point(
    pset: ParameterSet,
    backpressure: float = 4e6,
    speed: float = 100.0,
    *,
    angle: float | None = None,
    flywheel: bool = False,
    source: bool = False,
) -> OperatingPoint:
    """Section 4.3.1: the full circuit, pump held at full stroke (``angle``, default the
    maximum stop), RV2 at ``backpressure``, the bypass valve open just enough that the motor
    runs at ``speed`` [rad/s].  ``source=True``: the engine's prescribed-flow source
    (``command.kind = "source-speed"``) delivering the same flow at that point instead of the
    held pump (the two differ only by the pump's leakage slope C_t dP).  Raises ValueError
    when the pump cannot deliver that speed or the valve cannot pass the excess within its
    rated current.

    ``pset``: the parameter set; ``flywheel``: with the inertial load of Section 5.3.
    """
    sc = full_scenario(pset, backpressure, speed, flywheel=flywheel, bypass=True)
    proto = PROTOCOLS["source-speed" if source else "fixed-angle"]
    c = build_for(sc, proto, friction="exact")
    v = c.value
    kq = flow_coefficient(
        pset["pump.speed"], pset["pump.n_pistons"], pset["pump.piston_area"], pset["pump.pitch_radius"]
    )
    th = v("plate.th_max") if angle is None else float(angle)
    ss = steady_state_full(c, speed) if not source else None
    if source:
        dm = v("motor.dm")
        pm = v("load.setting") + dm * speed / v("load.k")
        pr = pm + (v("motor.bm") * speed + v("motor.t_fm")) / dm
    else:
        assert ss is not None
        pr = ss.pressure  # P and the motor at that speed
    ct = pset["pump.leakage"] + pset["hydraulic_motor.leakage"]
    q_pump = kq * math.tan(th)
    q_v = q_pump - v("motor.dm") * speed - ct * pr
    free = steady_state_fixed_angle(c, th, kq=kq)
    if q_v <= 0.0:
        raise ValueError(
            f"at {math.degrees(th):.3g} deg the pump gives only {free.omega:.4g} rad/s at "
            f"{backpressure / MPA:g} MPa: nothing left for the bypass at {speed:g} rad/s"
        )
    spool = q_v / (servo_valve.sqrt_drop(pr, v("bypass.dp_lam")) * v("bypass.inv_sqrt_rated"))
    ic = spool / v("bypass.kq")
    if ic >= v("bypass.i_rated"):
        raise ValueError(f"the valve would need {ic * 1e3:.3g} mA (> rated {v('bypass.i_rated') * 1e3:.3g} mA)")
    x = SteadyState(th, pr, speed, 0.0, 0.0, spool).vector(c)
    u_s = 0.0
    if source:
        u_s = q_pump - ct * pr  # motor-flow part of the source (it adds C_t P itself)
    u = np.array([0.0, ic / v("bypass.ka"), u_s])
    return OperatingPoint(
        c,
        x,
        u,
        _te_at(c, pr, None),
        f"bypass {backpressure / MPA:g} MPa, {speed:g} rad/s" + (" (flow source)" if source else ""),
        float(backpressure),
    )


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
    X = M / 2.0**s
    E = np.eye(M.shape[0])
    term = np.eye(M.shape[0])
    for k in range(1, 19):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


# --------------------------------------------------------------------------- Jacobian
def _active_states(op: OperatingPoint) -> list[int]:
    """The states the loop has: not frozen, not of an idle part (a hose wall of zero
    compliance), and read by some rate (the motor's shaft angle is not)."""
    c = op.circuit
    A, _ = jacobian(op)
    idx = []
    for i, name in enumerate(c.state_names):
        inst = name.split(".")[0]
        comp = c.comps[inst]
        if inst in c.frozen or (comp.idle is not None and comp.idle(c.values[inst])):
            continue
        col = A[:, i].copy()
        col[i] = 0.0
        if not np.any(col != 0.0):
            continue
        idx.append(i)
    return idx


def jacobian(op: OperatingPoint, rel_step: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) over all circuit states and PLANT_INPUTS at ``op`` by central differences.

    The exact friction law with sliding modes is used (a sliding Coulomb term is a constant,
    no Jacobian); the circuit is not changed.
    """
    c = op.circuit
    held = op.held()
    scale = np.array([_UNIT_SCALE.get(u, 1.0) for u in c.state_units])
    n, m = len(c.state_names), len(PLANT_INPUTS)
    A = np.zeros((n, n))
    B = np.zeros((n, m))

    def f(x, u):
        return c.rates(x, op.inputs(u), held)[0]

    for j in range(n):
        h = rel_step * max(abs(op.x[j]), scale[j])
        xp, xm = op.x.copy(), op.x.copy()
        xp[j] += h
        xm[j] -= h
        A[:, j] = (f(xp, op.u) - f(xm, op.u)) / (2 * h)
    for j in range(m):
        h = rel_step * max(abs(op.u[j]), _INPUT_SCALE[j])
        up, um = op.u.copy(), op.u.copy()
        up[j] += h
        um[j] -= h
        B[:, j] = (f(op.x, up) - f(op.x, um)) / (2 * h)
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

    def with_(self, **changes) -> LinearPlant:
        """A copy with the fields named in ``changes`` replaced."""
        return replace(self, **changes)

    def poles(self) -> np.ndarray:
        """The continuous plant's poles [1/s] (eigenvalues of A)."""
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
            Aa[:n, n : n + 1] = Bd  # the oldest buffered command drives the plant
            for k in range(d - 1):
                Aa[n + k, n + k + 1] = 1.0
            Ba = np.zeros((n + d, 1))
            Ba[n + d - 1, 0] = 1.0
            Ad, Bd = Aa, Ba
            Cd = np.hstack([Cd, np.zeros((1, d))])
        return Ad, Bd, Cd, Dd

    def to_control(self, discrete: bool = True):
        """The plant as a python-control ``StateSpace`` (discrete with dt, or continuous)."""
        import control  # lazy: python-control imports matplotlib (seconds); only these two conversions use it

        if discrete:
            Ad, Bd, Cd, Dd = self.discrete()
            return control.ss(Ad, Bd, Cd, Dd, self.dt, inputs=[self.input], outputs=[self.output.replace(".", "_")])
        # python-control refuses dots in signal names: instance_state
        return control.ss(
            self.A,
            self.B,
            self.C,
            self.D,
            inputs=[self.input],
            outputs=[self.output.replace(".", "_")],
            states=[s.replace(".", "_") for s in self.states],
        )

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


def linearize(
    op: OperatingPoint,
    input: str,
    output: str | np.ndarray,
    *,
    dt: float = 1e-3,
    delay: int = 0,
    sign: float = 1.0,
    gain_unit: str = "V/rad",
) -> LinearPlant:
    """SISO linear plant at ``op`` from ``input`` (a PLANT_INPUTS name) to ``output`` (a
    circuit state name such as ``plate.theta``, or a row over all the circuit's states), keeping
    the loop's states (:func:`_active_states`).

    ``dt`` [s]: the sample period of the loop (1 ms); ``delay``: extra whole samples of delay;
    ``sign``: the P controller is ``u = -sign K y``; ``gain_unit``: the unit of the loop's gains
    (``V/rad`` or ``V/(rad/s)``).
    """
    A, B = jacobian(op)
    keep = _active_states(op)
    names = op.circuit.state_names
    if isinstance(output, str):
        row = np.zeros(len(names))
        row[names.index(output)] = 1.0
        out_name = output
    else:
        row = np.asarray(output, float)
        out_name = "y"
    dropped = [i for i in range(len(names)) if i not in keep and row[i] != 0.0]
    if dropped:
        raise ValueError(f"output uses states the configuration does not have: {[names[i] for i in dropped]}")
    j = PLANT_INPUTS.index(input)
    return LinearPlant(
        A[np.ix_(keep, keep)],
        B[keep, j : j + 1],
        row[keep][None, :],
        np.zeros((1, 1)),
        tuple(names[i] for i in keep),
        input,
        out_name,
        dt,
        delay,
        sign,
        op,
        gain_unit,
    )


def linearize_pump(
    pset: ParameterSet,
    pressure: float,
    angle: float = DEFAULT_ANGLE,
    *,
    te: float | None = None,
    dt: float = 1e-3,
    delay: int = 0,
) -> LinearPlant:
    """Swashplate loop of the Chapter 3 test rig (pump against its relief valve at ``pressure``):
    DC motor command [V] to swashplate angle [rad]; states angle, speed, current, pressure.

    ``pset``: the parameter set; ``te`` [s]: replaces T_e(P) of the set; ``dt`` [s]: the sample
    period of the loop (1 ms); ``delay``: extra whole samples of delay.
    """
    op = pump_operating_point(pset, pressure, angle, te)
    return linearize(op, "dc_cmd_V", "plate.theta", dt=dt, delay=delay, sign=1.0)


def linearize_full_swash(
    pset: ParameterSet,
    backpressure: float,
    speed: float = 100.0,
    *,
    flywheel: bool = False,
    te: float | None = None,
    dt: float = 1e-3,
    delay: int = 0,
) -> LinearPlant:
    """Swashplate loop inside the full circuit (Section 5.3): command [V] to the loop's error
    signal theta - d(theta_ff)/dP P (the D.10 feedforward reads the measured pressure).

    ``pset``: the parameter set; ``backpressure`` [Pa]: RV2's setting; ``speed`` [rad/s]: the motor
    speed; ``flywheel``: with the inertial load; ``te`` [s]: replaces T_e(P); ``dt`` [s]: the sample
    period of the loop (1 ms); ``delay``: extra whole samples of delay.
    """
    op = full_operating_point(pset, backpressure, speed, flywheel=flywheel, te=te)
    names = op.circuit.state_names
    row = np.zeros(len(names))
    row[names.index("plate.theta")], row[names.index("line.pressure")] = 1.0, -op.ff_gain
    return linearize(op, "dc_cmd_V", row, dt=dt, delay=delay, sign=1.0)


def linearize_bypass(
    pset: ParameterSet,
    backpressure: float = 4e6,
    speed: float = 100.0,
    *,
    angle: float | None = None,
    flywheel: bool = False,
    dt: float = 1e-3,
    delay: int = 0,
    source: bool = False,
) -> LinearPlant:
    """Bypass loop of Section 4.3.1: valve command [V] to motor speed [rad/s], pump at full
    stroke (or the engine's flow source, ``source=True``); the controller acts on
    omega - omega_cmd (sign -1).

    ``pset``: the parameter set; ``backpressure`` [Pa]: RV2's setting; ``angle`` [rad]: the held
    swashplate angle (default its maximum stop); ``flywheel``: with the inertial load; ``dt`` [s]:
    the sample period of the loop (1 ms); ``delay``: extra whole samples of delay.
    """
    op = bypass_operating_point(pset, backpressure, speed, angle=angle, flywheel=flywheel, source=source)
    return linearize(op, "valve_cmd_V", "motor.omega", dt=dt, delay=delay, sign=-1.0, gain_unit="V/(rad/s)")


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
        """The critical period P_cr = 1/freq_hz [s] (nan without an oscillation)."""
        return 1.0 / self.freq_hz if self.freq_hz > 0 else math.nan

    @property
    def kcr_deg(self) -> float:
        """Kcr in V/deg (swashplate loop; the thesis's unit)."""
        return self.kcr * DEG

    @property
    def kcr_display(self) -> float:
        """K_cr in :attr:`display_unit` (V/deg for the swashplate loop, else as computed)."""
        return self.kcr * DEG if self.gain_unit == "V/rad" else self.kcr

    @property
    def display_unit(self) -> str:
        """The unit the thesis shows the gain in: V/deg for the swashplate loop, else
        :attr:`gain_unit`."""
        return "V/deg" if self.gain_unit == "V/rad" else self.gain_unit


def _closed_loop(Ad, Bd, Cd, Dd, k: float, sign: float) -> np.ndarray:
    # u = -sign k (C x + D u)  ->  u = -sign k C x / (1 + sign k D)
    g = sign * k / (1.0 + sign * k * Dd[0, 0])
    return Ad - g * (Bd @ Cd)


def _rho(Ad, Bd, Cd, Dd, k, sign) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(_closed_loop(Ad, Bd, Cd, Dd, k, sign)))))


def stable_range_discrete(
    Ad, Bd, Cd, Dd, dt: float, sign: float = 1.0, k_scale: float | None = None, rtol: float = 1e-10
) -> tuple[float, float, float]:
    """(K_min, K_cr, f_cr [Hz]) of the sampled loop x+ = Ad x + Bd u, u = -sign K y: the first
    range of gains K > 0 in which every closed-loop eigenvalue lies inside the unit circle, and
    the frequency at which the loop leaves it at K_cr.

    K_min is 0 for an asymptotically stable open loop (and for poles on the unit circle that a
    small gain stabilises, e.g. an integrator); it is > 0 when the open loop is unstable but a
    P gain stabilises it (the full circuit: the pressure torque K_p1 P closes a positive loop,
    docs/modelling.md).  Gains are scanned from 1e-3 to 1e5 x the inverse DC gain in steps of a factor 1.5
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
        if not (math.isfinite(g0) and g0 > 0):  # an integrating plant: scale by the gain at Nyquist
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
            raise ValueError(
                f"the open loop is unstable (spectral radius {r0:.6f}) and no P gain in "
                f"[{ks[0]:.3g}, {ks[-1]:.3g}] stabilises it: no critical gain"
            )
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


def critical_gain_discrete(
    Ad, Bd, Cd, Dd, dt: float, sign: float = 1.0, k_scale: float | None = None, rtol: float = 1e-10
) -> tuple[float, float]:
    """(K_cr, f_cr [Hz]) of the sampled loop x+ = Ad x + Bd u, u = -sign K y: the gain at which
    the first stable range of :func:`stable_range_discrete` ends (the smallest K at which a
    closed-loop eigenvalue reaches the unit circle, for a stable open loop).

    ``Ad``, ``Bd``, ``Cd``, ``Dd``: the sampled state-space matrices; ``dt`` [s]: their sample
    period; ``sign`` as in the loop above; ``k_scale``: the gain around which the scan is centred
    (default the inverse DC gain); ``rtol``: the relative tolerance of the refined K_cr.
    """
    _, kcr, f = stable_range_discrete(Ad, Bd, Cd, Dd, dt, sign, k_scale, rtol)
    return kcr, f


def critical_gain_continuous(A, B, C, D, sign: float = 1.0) -> tuple[float, float]:
    """(K_cr, f_cr) of the continuous loop (no sample-and-hold), for comparison.

    ``A``, ``B``, ``C``, ``D``: the continuous state-space matrices (SI: input V, output rad or
    rad/s); ``sign``: the P controller is ``u = -sign K y``. K_cr in the input's unit per output
    unit, f_cr [Hz].
    """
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
    continuous.  Returns a :class:`CriticalGain` (method "linearize" or "continuous").

    ``pressure`` [Pa]: the operating point's set pressure to record (default the plant's).
    """
    kmin = 0.0
    if sampled:
        kmin, kcr, f = stable_range_discrete(*plant.discrete(), plant.dt, plant.sign)
    else:
        kcr, f = critical_gain_continuous(plant.A, plant.B, plant.C, plant.D, plant.sign)
    p = pressure if pressure is not None else (plant.op.setting if plant.op is not None else math.nan)
    info = {
        "te_s": plant.op.te if plant.op is not None else math.nan,
        "node_pressure_Pa": plant.op.pressure if plant.op is not None else math.nan,
        "dt_s": plant.dt,
        "delay": plant.delay,
        "kmin": kmin,
    }
    return CriticalGain(float(p), "linearize" if sampled else "continuous", kcr, f, plant.gain_unit, info)


def pump_critical_gain(
    pset: ParameterSet,
    pressure: float,
    angle: float = DEFAULT_ANGLE,
    *,
    te: float | None = None,
    dt: float = 1e-3,
    delay: int = 0,
    sampled: bool = True,
) -> CriticalGain:
    """Linearised critical gain of the swashplate P loop at relief ``pressure`` [Pa].

    ``pset``: the parameter set; ``angle`` [rad]: the held swashplate angle; ``te`` [s]: replaces
    T_e(P); ``dt`` [s]: the sample period of the loop (1 ms); ``delay``: extra whole samples of
    delay; ``sampled``: the 1 kHz sample-and-hold loop (``False``: continuous).
    """
    return critical_gain_linear(linearize_pump(pset, pressure, angle, te=te, dt=dt, delay=delay), sampled=sampled)


# --------------------------------------------------------------------------- amplifier gain
def calibrate_amplifier_gain(
    pset: ParameterSet,
    kcr_target: float = 0.14,
    pressure: float = 0.0,
    angle: float = DEFAULT_ANGLE,
    *,
    sampled: bool = True,
) -> float:
    """The current-mode amplifier gain [A/V] at which the linearised P loop at ``pressure``
    [Pa] has ``Kcr = kcr_target`` [V/deg] (Table 3.1 at 0 MPa: 0.14; docs/modelling.md: the
    1 kHz loop, ``sampled=True``; ``sampled=False`` calibrates the continuous loop instead).
    K_cr scales exactly as 1/K_amp (K_amp u is the loop's only use of u), so one evaluation
    suffices; the result is checked by a second.

    ``pset``: the parameter set (its other values kept); ``angle`` [rad]: the swashplate angle of
    the operating point.
    """
    if pset["amplifier.mode"] != "current":
        raise ValueError("calibrate_amplifier_gain applies to amplifier.mode = current")

    def kcr(ps):
        return pump_critical_gain(ps, pressure, angle, sampled=sampled).kcr_deg

    k0 = pset["amplifier.gain"]
    gain = k0 * kcr(pset) / kcr_target
    if abs(kcr(pset.derive({"amplifier.gain": gain})) / kcr_target - 1.0) > 1e-6:  # pragma: no cover
        gain = brentq(lambda g: kcr(pset.derive({"amplifier.gain": g})) - kcr_target, 0.1 * gain, 10 * gain, rtol=1e-10)
    return float(gain)
