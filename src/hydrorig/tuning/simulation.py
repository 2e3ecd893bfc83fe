"""Critical gain by simulation (Section 3.1.2, Appendix B.3.2): raise the P gain until the
swashplate angle shows a sustained oscillation; bisect to a stated tolerance.

The run: the Chapter 3 test rig (``pump-relief``: the pump against the test relief valve at
the pressure), a P controller on the angle (``swash_controller.kind = "pid"`` with K_i = K_d =
0), the angle command stepped (the thesis used a square wave or a step; one edge is enough
for the engine, which has no noise to keep re-exciting the loop).  Each run is classified by
:func:`tuning.oscillation.classify_oscillation` over a window after the step; a gain is
unstable when the oscillation is sustained or growing.  The bracket starts from the
linearised K_cr (a guess only: the bracket is widened until it holds).

Friction: the Coulomb friction of the yoke (0.36 N m) stops small oscillations, so with
friction on the simulated rig needs a larger gain (or a larger step) to oscillate than the
linearisation says; ``friction=False`` sets ``swashplate.coulomb = 0`` and the two agree
(tests: within a few percent).  The size of the step matters with friction on (the
describing function of Coulomb friction is amplitude dependent): it is reported with the
result.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..engine import SimulationError, simulate
from ..params import ParameterSet
from ..units import DEG
from .linear import DEFAULT_ANGLE, CriticalGain, pump_critical_gain, pump_scenario
from .oscillation import Oscillation, bisect_critical_gain, classify_oscillation

__all__ = ["SimulationSetup", "run_pump_p", "critical_gain_simulated"]


@dataclass(frozen=True)
class SimulationSetup:
    """Excitation and detection settings of the simulated critical-gain test.

    The command steps from ``angle - step/2`` to ``angle + step/2`` [rad] at ``t_step`` [s];
    the oscillation is judged over ``[t_step + settle, duration)``.
    """

    angle: float = DEFAULT_ANGLE
    step: float = 4.0 * DEG
    t_step: float = 0.05
    settle: float = 0.45
    duration: float = 3.0
    floor_deg: float = 2e-3
    decay_tol: float = 0.25
    rtol: float = 0.01
    max_runs: int = 40

    def window(self) -> tuple[float, float]:
        """(start, end) [s] of the window in which the oscillation is judged."""
        return self.t_step + self.settle, self.duration


def run_pump_p(
    pset: ParameterSet,
    pressure: float,
    kp: float,
    setup: SimulationSetup = SimulationSetup(),
    *,
    friction: bool = True,
    extra: dict | None = None,
):
    """One simulated run of the pump P loop at relief ``pressure`` [Pa] with gain ``kp`` [V/rad]:
    returns (Result, Oscillation of the swashplate angle in degrees).

    ``pset``: the parameter set; ``setup``: the excitation and detection settings
    (:class:`SimulationSetup`); ``friction``: with the swashplate's Coulomb friction (``False``:
    without); ``extra``: further dotted-key overrides (units allowed).
    """
    a0, a1 = setup.angle - 0.5 * setup.step, setup.angle + 0.5 * setup.step
    over = {"swash_controller.kp": f"{kp * DEG:.12g} V/deg"}
    if not friction:
        over["swashplate.coulomb"] = "0 N*m"
    over.update(extra or {})
    sc = pump_scenario(
        pset, pressure, setup.angle, duration=setup.duration, times=(0.0, setup.t_step), values=(a0, a1), extra=over
    )
    try:
        r = simulate(sc)
    except SimulationError:
        return None, Oscillation("growing", math.inf, math.nan, math.inf)
    w0, w1 = setup.window()
    osc = classify_oscillation(r.t, r["swash_deg"], w0, w1, floor=setup.floor_deg, decay_tol=setup.decay_tol)
    return r, osc


def critical_gain_simulated(
    pset: ParameterSet,
    pressure: float,
    setup: SimulationSetup = SimulationSetup(),
    *,
    friction: bool = True,
    guess: float | None = None,
    extra: dict | None = None,
    k_max_factor: float = 64.0,
) -> CriticalGain:
    """K_cr [V/rad] and the oscillation frequency at relief ``pressure`` [Pa] by simulation.

    Bisection on the gain until ``(hi - lo)/hi <= setup.rtol``; K_cr is the bracket's middle,
    the frequency that of the run at the bracket's upper end (the first unstable gain found
    within tolerance; zero crossings of the angle, the Welch PSD peak in ``info``).
    ``info``: lo, hi, runs, the classification at hi and lo, friction, step.  Returns
    ``kcr = nan`` when no gain up to ``k_max_factor`` x the guess oscillates (friction can do
    that at low pressure with a small step).

    ``pset``: the parameter set; ``extra``: further dotted-key overrides of every run (units
    allowed).
    """
    if guess is None:
        try:
            guess = pump_critical_gain(pset, pressure, setup.angle).kcr
        except ValueError:
            guess = 0.2 / DEG
    done: list[float] = []

    def run(k: float) -> Oscillation:
        done.append(k)
        return run_pump_p(pset, pressure, k, setup, friction=friction, extra=extra)[1]

    try:
        lo, hi, test = bisect_critical_gain(
            run, guess, rtol=setup.rtol, max_runs=setup.max_runs, k_max_factor=k_max_factor
        )
    except RuntimeError:
        raise RuntimeError(
            f"the loop oscillates at every gain down to {guess / k_max_factor * DEG:.3g} V/deg at "
            f"{pressure / 1e6:g} MPa: open-loop unstable?"
        ) from None
    runs = len(done)
    if math.isnan(hi):
        info = {
            "runs": runs,
            "friction": friction,
            "step_deg": setup.step / DEG,
            "lo": lo,
            "hi": math.nan,
            "osc_lo": test(lo),
            "osc_hi": None,
            "guess": guess,
        }
        return CriticalGain(float(pressure), "simulate", math.nan, math.nan, "V/rad", info)
    o = test(hi)
    info = {
        "runs": runs,
        "friction": friction,
        "step_deg": setup.step / DEG,
        "lo": lo,
        "hi": hi,
        "osc_lo": test(lo),
        "osc_hi": o,
        "psd_peak_hz": o.psd_peak_hz,
        "rtol": setup.rtol,
        "guess": guess,
    }
    return CriticalGain(float(pressure), "simulate", 0.5 * (lo + hi), o.frequency, "V/rad", info)
