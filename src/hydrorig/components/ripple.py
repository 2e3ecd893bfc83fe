"""Ripple and noise sources (Section 5.2.3, Figures 5.9, 5.10) - a modelling choice.

The thesis attributes the steady-state speed ripple to wear of the used pump and motor
(Section 5.2.3): peaks at the pump shaft (about 30 Hz), the motor shaft (16 Hz at 100 rad/s)
and its 2nd and 4th harmonics, piston passing (9 x pump shaft), the tachometer's commutator
(22 x motor shaft) and random spurts of the amplifier's 22 kHz PWM sampled at 1 kHz.  The
thesis gives no model, so hydrorig adds:
- pump flow ripple: Q_p -> Q_p (1 + a_1(P) cos(phi_p) + a_9(P) cos(9 phi_p)), phi_p the pump
  shaft angle (constant speed);
- motor torque ripple: T_r = P D_m (m_1(P) cos(phi_m) + m_2(P) cos(2 phi_m) + m_4(P) cos(4 phi_m)),
  phi_m the motor shaft angle;
- tachometer commutator ripple on the *measured* speed: c omega cos(22 phi_m);
- PWM spurts on the measured speed: Poisson events (rate r) of random sign and magnitude s.
Each amplitude grows linearly with pressure, x(P) = x_0 + x_1 P / 10 MPa; each source is
switched off by setting its amplitudes to zero; all phases and spurts come from the scenario
seed.  Phasors are rotated each step (a complex multiply), not sin() per evaluation
(docs/conventions.md, numerics).
"""

from __future__ import annotations

import numpy as np

from ._jit import jit

P_REF = 10e6  # Pa, pressure at which x_1 is quoted


@jit
def amplitude(x0: float, x1: float, p: float) -> float:
    """x(P) = x_0 + x_1 P / 10 MPa (P floored at 0)."""
    return x0 + x1 * max(p, 0.0) * (1.0 / P_REF)


@jit
def rotate(c: float, s: float, cr: float, sr: float) -> tuple[float, float]:
    """(c + i s) (cr + i sr): advance a unit phasor by the angle whose cos, sin are cr, sr."""
    return c * cr - s * sr, c * sr + s * cr


@jit
def small_rotation(a: float) -> tuple[float, float]:
    """cos(a), sin(a) to 4th/5th order for |a| << 1 (a = omega dt per plant step)."""
    a2 = a * a
    return 1.0 - 0.5 * a2 * (1.0 - a2 / 12.0), a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0))


def spurts(n: int, dt: float, rate: float, size: float, rng: np.random.Generator) -> np.ndarray:
    """Additive spurt noise per sample [rad/s]: Poisson events of random sign, |x| ~ U(0.5, 1) size."""
    out = np.zeros(n)
    if rate <= 0.0 or size <= 0.0:
        return out
    hits = rng.random(n) < rate * dt
    k = int(hits.sum())
    out[hits] = rng.choice([-1.0, 1.0], k) * size * rng.uniform(0.5, 1.0, k)
    return out
