"""Inertial-load redesign of the swashplate controller (Section 5.3, Figures 5.12-5.13).

The thesis's procedure with the flywheel on the motor and a fixed backpressure:
1. raise the P gain of the DC motor controller until the hydraulic system limit-cycles;
2. PSD of the motor speed and of the swashplate angle: two dominant modes (the thesis: a
   narrow 30 Hz peak at the swashplate, a broad 11 Hz one in the motor speed);
3. Ziegler-Nichols on each mode (K_cr from step 1, P_cr = 1/f_mode): the 30 Hz design still
   oscillated at 11 Hz, the 11 Hz design worked (below 12 MPa);
4. repeat at 0, 3.45 and 6.9 MPa.

Here each step is a run of the full circuit (Chapter 5 step, 40 -> 100 rad/s) with the
flywheel; the PSD is Eq E.3 (analysis.psd_e3, 4096 points) and the peaks come from
analysis.find_peaks_psd; a limit cycle is analysis.has_limit_cycle on the motor speed.
The probe of step 1 scans P gains upward by a factor 1.5 from ``k_start``, by default the
set's own controller's proportional gain at the operating point's steady pump pressure (the
thesis "increased" the gain of the controller it had: below it a P-only loop with the
flywheel may fail in other ways -- the swashplate sinking to its stop, or a slow pressure-torque
cycle -- that are not the mode the procedure looks for).  A gain counts as critical when the
motor speed or the swashplate angle limit-cycles (the thesis saw the angle's 30 Hz cycle).  If
the first gain already cycles (the literal thesis set does: the pressure torque closes a
positive loop that a P controller cannot stabilise with the flywheel on, see docs/tuning.md),
that is reported and the modes are taken at that gain.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis import find_peaks_psd, has_limit_cycle, psd_e3
from ..control.schedule import scheduled_gains
from ..engine import SimulationError, simulate
from ..params import ParameterSet
from .linear import full_operating_point, full_scenario
from .zn import Design, ziegler_nichols

__all__ = ["ModeProbe", "RedesignCheck", "controller_p_gain", "probe_modes", "redesign", "check_controller"]


def _pid_over(kp: float, ki: float = 0.0, kd: float = 0.0) -> dict:
    return {
        "swash_controller.kind": "pid",
        "swash_controller.kp": f"{kp:.10g} V/deg",
        "swash_controller.ki": f"{ki:.10g} V/(deg*s)",
        "swash_controller.kd": f"{kd:.10g} V*s/deg",
    }


def _step_run(pset, backpressure, extra, duration, t_step, w0, w1):
    sc = full_scenario(
        pset, backpressure, w0, flywheel=True, duration=duration, times=(0.0, t_step), values=(w0, w1), extra=extra
    )
    try:
        return simulate(sc)
    except SimulationError:
        return None


def _peaks(x, n=3, f_range=(2.0, 200.0)):
    if x.size < 4096 or np.ptp(x[-4096:]) == 0.0:
        return np.empty(0)
    f, p = psd_e3(x[-4096:])
    try:
        fp, _ = find_peaks_psd(f, p, n=n, f_range=f_range)
    except ValueError:
        return np.empty(0)
    return fp


@dataclass(frozen=True)
class ModeProbe:
    """Step 1-2 at one backpressure: the first P gain [V/deg] that limit-cycles, the PSD peaks
    [Hz] of the motor speed and of the swashplate angle there, and whether every gain tried
    cycled (``cycles_at_every_gain``)."""

    backpressure: float
    kcr: float
    speed_peaks_hz: tuple[float, ...]
    swash_peaks_hz: tuple[float, ...]
    cycles_at_every_gain: bool
    gains_tried: tuple[float, ...] = ()
    info: dict = field(default_factory=dict, compare=False)


def controller_p_gain(pset: ParameterSet, backpressure: float, speed: float = 100.0) -> float:
    """The set's swashplate controller's proportional gain [V/deg] at the steady pump pressure
    of the full circuit at ``speed`` against ``backpressure`` (Eq 3.2 for the scheduled kind)."""
    if pset["swash_controller.kind"] != "scheduled":
        return float(pset["swash_controller.kp"]) * math.pi / 180.0

    try:
        p = full_operating_point(pset, backpressure, speed, flywheel=True).pressure
    except ValueError:
        p = float(backpressure)

    return float(scheduled_gains(p, pset)[0]) * math.pi / 180.0  # V/rad -> V/deg


def probe_modes(
    pset: ParameterSet,
    backpressure: float,
    *,
    k_start: float | None = None,
    k_max: float = 2.0,
    duration: float = 6.0,
    t_step: float = 1.0,
    w0: float = 40.0,
    w1: float = 100.0,
) -> ModeProbe:
    """Steps 1-2 of the Section 5.3 procedure (gains in V/deg); ``k_start`` None: the set's
    controller gain (:func:`controller_p_gain`)."""
    k = controller_p_gain(pset, backpressure, w1) if k_start is None else float(k_start)
    tried = []
    while k <= k_max:
        tried.append(k)
        r = _step_run(pset, backpressure, _pid_over(k), duration, t_step, w0, w1)
        w = r["motor_speed_rad_s"] if r is not None else None
        if (
            r is None
            or has_limit_cycle(r.t, w, t_step + 1.0, duration).flag
            or has_limit_cycle(r.t, r["swash_deg"], t_step + 1.0, duration).flag
        ):
            sp = _peaks(w) if r is not None else np.empty(0)
            sw = _peaks(r["swash_deg"]) if r is not None else np.empty(0)
            return ModeProbe(
                float(backpressure),
                float(k),
                tuple(map(float, sp)),
                tuple(map(float, sw)),
                len(tried) == 1,
                tuple(tried),
            )
        k *= 1.5
    return ModeProbe(float(backpressure), math.nan, (), (), False, tuple(tried))


@dataclass(frozen=True)
class RedesignCheck:
    """A controller on the Chapter 5 step with the flywheel: limit cycle (motor speed, from
    t_step + 1 s) with its amplitude [rad/s] and frequency [Hz], and the steady mean speed."""

    label: str
    backpressure: float
    limit_cycle: bool
    amplitude: float
    frequency: float
    mean_speed: float
    design: Design | None = None


def check_controller(
    pset: ParameterSet,
    backpressure: float,
    label: str,
    extra: dict | None = None,
    design: Design | None = None,
    *,
    duration: float = 6.0,
    t_step: float = 1.0,
    w0: float = 40.0,
    w1: float = 100.0,
) -> RedesignCheck:
    """Run the step with the set's controller (``extra`` None) or with overrides."""
    r = _step_run(pset, backpressure, extra or {}, duration, t_step, w0, w1)
    if r is None:
        return RedesignCheck(label, float(backpressure), True, math.inf, math.nan, math.nan, design)
    w = r["motor_speed_rad_s"]
    lc = has_limit_cycle(r.t, w, t_step + 1.0, duration)
    return RedesignCheck(
        label,
        float(backpressure),
        bool(lc.flag),
        lc.amplitude,
        lc.frequency,
        float(np.mean(w[r.t >= t_step + 1.0])),
        design,
    )


def redesign(pset: ParameterSet, backpressure: float, **kw) -> tuple[ModeProbe, list[RedesignCheck]]:
    """Steps 1-4 at one backpressure: the probe, then the original controller and a ZN PID
    on each dominant mode (the swashplate's strongest peak and the motor speed's strongest
    peak below it, e.g. 30 Hz and 11 Hz in the thesis), each checked on the step."""
    probe = probe_modes(pset, backpressure, **kw)
    checks = [check_controller(pset, backpressure, "original (set's controller)")]
    if not math.isfinite(probe.kcr):
        return probe, checks
    modes = []
    if probe.swash_peaks_hz:
        modes.append(("swashplate mode", probe.swash_peaks_hz[0]))
    low = [f for f in probe.speed_peaks_hz if not modes or f < 0.8 * modes[0][1]]
    if low:
        modes.append(("motor-speed mode", low[0]))
    elif probe.speed_peaks_hz and not modes:
        modes.append(("motor-speed mode", probe.speed_peaks_hz[0]))
    for name, f in modes:
        d = ziegler_nichols(probe.kcr, 1.0 / f, "pid", backpressure)
        checks.append(
            check_controller(pset, backpressure, f"ZN PID on the {name} ({f:.1f} Hz)", _pid_over(d.kp, d.ki, d.kd), d)
        )
    return probe, checks
