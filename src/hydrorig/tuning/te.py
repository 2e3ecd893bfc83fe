"""Electrical time constant T_e(P) from critical gains (Section 3.1.3, Table 3.2, Eq 3.1).

The thesis's procedure: at each pressure, apply the measured critical gain (Table 3.1) to the
model and adjust T_e "until the pump model exhibited a sustained oscillation".  Here the model
is the linearised loop (sampled at 1 kHz by default, or continuous: ``sampled=False``), so "at
that gain the loop is marginally stable" is ``K_cr(P, T_e) = K_cr,measured``, solved for T_e;
the measured frequency gives a second estimate, ``f_cr(P, T_e) = f_measured``, and both
together a least-squares estimate in log space.  Only the current row of the linearised
plant depends on T_e (current mode: di/dt = (K_amp u - i)/T_e), so one Jacobian per pressure
serves every trial T_e.

Then the fifth-order polynomial of Eq 3.1 is fitted to (P, T_e) (P in MPa), and the printed
Eq 3.1 is compared with Table 3.2 (docs/conventions.md, errata: 0.24 ms instead of 0.94 ms at 13.8 MPa).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from dataclasses import replace as _r

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from ..params import ParameterSet, thesis_table
from .linear import DEFAULT_ANGLE, LinearPlant, critical_gain_linear, linearize_pump

__all__ = [
    "TeEstimate",
    "plant_with_te",
    "kcr_of_te",
    "identify_te",
    "identify_te_table",
    "fit_eq31",
    "eval_eq31",
    "EQ31_PRINTED",
    "eq31_vs_table_3_2",
    "te_sensitivity",
]

#: Eq 3.1 as printed, highest power first (P in MPa, T_e in s)
EQ31_PRINTED = (-2.52e-7, 1.15e-5, -2.07e-4, 1.89e-3, -9.61e-3, 0.026)
TE_BOUNDS = (1e-5, 1.0)  # s


def plant_with_te(plant: LinearPlant, te: float) -> LinearPlant:
    """The same linearised plant with the amplifier's current lag at ``te`` [s]."""
    if plant.op is None or "drive.i" not in plant.states:
        raise ValueError("the plant has no amplifier current state")
    if "drive.te_grid" not in plant.op.circuit.tables:
        raise ValueError("T_e identification applies to the current-mode amplifier (amplifier.mode = current)")
    j = plant.states.index("drive.i")
    s = plant.op.te / te
    A, B = plant.A.copy(), plant.B.copy()
    A[j, :] *= s
    B[j, :] *= s

    return plant.with_(A=A, B=B, op=_r(plant.op, te=float(te)))


def kcr_of_te(plant: LinearPlant, te: float, sampled: bool = True) -> tuple[float, float]:
    """(K_cr [V/deg], f_cr [Hz]) of the pump loop with T_e = te.

    ``plant``: the linearised pump loop (:func:`linearize_pump`); ``te`` [s]; ``sampled``: the 1 kHz
    sample-and-hold loop (``False``: continuous).
    """
    cg = critical_gain_linear(plant_with_te(plant, te), sampled=sampled)
    return cg.kcr_deg, cg.freq_hz


def te_sensitivity(plant: LinearPlant, te: float, sampled: bool = True, rel: float = 0.05) -> tuple[float, float]:
    """(d ln K_cr / d ln T_e, d ln f_cr / d ln T_e) at te: how much the critical gain and
    frequency tell about T_e (near 0: hardly at all).

    ``plant``: the linearised pump loop; ``te`` [s]: the T_e at which the derivatives are taken;
    ``sampled``: the 1 kHz loop (``False``: continuous); ``rel``: the relative step of T_e.
    """
    k1, f1 = kcr_of_te(plant, te * (1 + rel), sampled)
    k0, f0 = kcr_of_te(plant, te / (1 + rel), sampled)
    d = 2 * math.log(1 + rel)
    return math.log(k1 / k0) / d, math.log(f1 / f0) / d


@dataclass(frozen=True)
class TeEstimate:
    """T_e identified at one pressure [Pa] from a measured K_cr [V/deg] and frequency [Hz].

    te_gain: from the gain alone (the thesis's procedure); te_freq: from the frequency alone;
    te_both: least squares on both in log space; nan where the model cannot reach the value
    at any T_e in TE_BOUNDS.  sens_gain/sens_freq: d ln K_cr/d ln T_e and d ln f/d ln T_e at
    te_gain.  kcr_model/freq_model: the model's K_cr and f at te_both.
    """

    pressure: float
    kcr: float
    freq_hz: float
    te_gain: float
    te_freq: float
    te_both: float
    sens_gain: float = math.nan
    sens_freq: float = math.nan
    kcr_model: float = math.nan
    freq_model: float = math.nan
    info: dict = field(default_factory=dict, compare=False)


def _solve(fun, target: float, prior: float | None = None) -> tuple[float, list[float]]:
    """Roots T_e of fun(T_e) = target on a log grid over TE_BOUNDS, refined by Brent's method.
    K_cr(T_e) need not be monotone (at 0 MPa it has a flat minimum near 40 ms), so every root
    is returned, and the one nearest ``prior`` (in log) is chosen; nan when there is none."""
    lo, hi = math.log(TE_BOUNDS[0]), math.log(TE_BOUNDS[1])
    xs = np.linspace(lo, hi, 21)

    def g(y):
        return math.log(fun(math.exp(y))) - math.log(target)

    vals = []
    for x in xs:
        try:
            vals.append(g(x))
        except (ValueError, ZeroDivisionError):
            vals.append(math.nan)
    roots = []
    for i in range(len(xs) - 1):
        a, b = vals[i], vals[i + 1]
        if np.isfinite(a) and np.isfinite(b) and a * b <= 0:
            roots.append(float(math.exp(brentq(g, xs[i], xs[i + 1], xtol=1e-10))))
    if not roots:
        return math.nan, []
    if prior is None or not math.isfinite(prior):
        return roots[0], roots
    best = min(roots, key=lambda r: abs(math.log(r / prior)))
    return best, roots


def identify_te(
    pset: ParameterSet,
    pressure: float,
    kcr_deg: float,
    freq_hz: float = math.nan,
    *,
    angle: float = DEFAULT_ANGLE,
    sampled: bool = True,
    dt: float = 1e-3,
    prior: float | None = None,
) -> TeEstimate:
    """T_e at relief ``pressure`` [Pa] such that the model's loop is critical at ``kcr_deg``
    [V/deg] (and oscillates at ``freq_hz``, if given).  Where several T_e fit (K_cr(T_e) has a
    minimum near 40 ms at low pressure), the one nearest ``prior`` [s] (default: the set's
    T_e(P)) is taken; ``info["roots_gain"]`` lists them all.

    ``pset``: the parameter set; ``angle`` [rad]: the held swashplate angle; ``sampled``: the 1 kHz
    sample-and-hold loop (``False``: continuous); ``dt`` [s]: its sample period.
    """
    plant = linearize_pump(pset, pressure, angle, dt=dt)
    assert plant.op is not None  # linearize_pump keeps its operating point
    prior = plant.op.te if prior is None else prior
    te_g, roots_g = _solve(lambda te: kcr_of_te(plant, te, sampled)[0], kcr_deg, prior)
    te_f, roots_f = (
        _solve(lambda te: kcr_of_te(plant, te, sampled)[1], freq_hz, prior)
        if math.isfinite(freq_hz)
        else (math.nan, [])
    )
    if math.isfinite(freq_hz):

        def cost(x):
            k, f = kcr_of_te(plant, math.exp(x), sampled)
            return math.log(k / kcr_deg) ** 2 + math.log(f / freq_hz) ** 2

        starts = [v for v in (te_g, te_f) if math.isfinite(v)]
        if starts:
            c = math.log(float(np.exp(np.mean(np.log(starts)))))
            res = minimize_scalar(cost, bounds=(c - 2.5, c + 2.5), method="bounded", options={"xatol": 1e-6})
        else:
            res = minimize_scalar(cost, bounds=tuple(math.log(v) for v in TE_BOUNDS), method="bounded")
        te_b = float(math.exp(res.x))
    else:
        te_b = te_g
    sg = sf = math.nan
    if math.isfinite(te_g):
        sg, sf = te_sensitivity(plant, te_g, sampled)
    km = fm = math.nan
    if math.isfinite(te_b):
        km, fm = kcr_of_te(plant, te_b, sampled)
    return TeEstimate(
        float(pressure),
        float(kcr_deg),
        float(freq_hz),
        te_g,
        te_f,
        te_b,
        sg,
        sf,
        km,
        fm,
        {
            "sampled": sampled,
            "node_pressure_Pa": plant.op.pressure,
            "te_set_s": plant.op.te,
            "roots_gain": roots_g,
            "roots_freq": roots_f,
        },
    )


def identify_te_table(
    pset: ParameterSet,
    pressures: Sequence[float],
    kcr_deg: Sequence[float],
    freq_hz: Sequence[float] | None = None,
    *,
    angle: float = DEFAULT_ANGLE,
    sampled: bool = True,
    callback=None,
) -> list[TeEstimate]:
    """:func:`identify_te` at each pressure [Pa]; ``callback()`` after each (progress bars).

    ``pset``: the parameter set; ``pressures`` [Pa]; ``kcr_deg`` [V/deg] and ``freq_hz`` [Hz]: the
    critical gains and frequencies to match, one per pressure; ``angle`` [rad]; ``sampled`` as for
    :func:`identify_te`.
    """
    out = []
    fs = list(freq_hz) if freq_hz is not None else [math.nan] * len(pressures)
    for p, k, f in zip(pressures, kcr_deg, fs):
        out.append(identify_te(pset, float(p), float(k), float(f), angle=angle, sampled=sampled))
        if callback:
            callback()
    return out


def fit_eq31(p_mpa: Sequence[float] | np.ndarray, te: Sequence[float] | np.ndarray, degree: int = 5) -> np.ndarray:
    """Least-squares polynomial T_e(P) (P in MPa), highest power first (Eq 3.1's form).
    Degree is reduced to len-1 when there are fewer points.

    ``p_mpa``: the pressures [MPa]; ``te`` [s]: T_e at each; ``degree``: the polynomial's degree.
    """
    x = np.asarray(p_mpa, float)
    y = np.asarray(te, float)
    ok = np.isfinite(x) & np.isfinite(y)
    deg = min(degree, int(ok.sum()) - 1)
    if deg < 1:
        raise ValueError("need at least two identified T_e values to fit a polynomial")
    return np.polyfit(x[ok], y[ok], deg)


def eval_eq31(coeffs: Sequence[float] | np.ndarray, p_mpa) -> np.ndarray:
    """Eq 3.1's polynomial T_e(P) [s] with ``coeffs`` (highest power first) at the pressures
    ``p_mpa`` [MPa]."""
    return np.polyval(np.asarray(coeffs, float), np.asarray(p_mpa, float))


def eq31_vs_table_3_2() -> dict[str, np.ndarray]:
    """Printed Eq 3.1 against Table 3.2, and a fifth-order refit of Table 3.2 with its
    coefficients rounded to 3 significant figures as printed (to show the rounding is what
    breaks Eq 3.1 at high pressure).  Columns: pressure_MPa, te_table_s, te_eq31_s,
    rel_err_eq31, te_refit_s, rel_err_refit, te_refit_rounded_s."""
    t = thesis_table("3.2")
    x, y = np.asarray(t["pressure_MPa"]), np.asarray(t["te_s"])
    printed = eval_eq31(EQ31_PRINTED, x)
    c = fit_eq31(x, y)
    refit = eval_eq31(c, x)
    rounded = np.array([float(f"{v:.3g}") for v in c])
    return {
        "pressure_MPa": x,
        "te_table_s": y,
        "te_eq31_s": printed,
        "rel_err_eq31": printed / y - 1.0,
        "te_refit_s": refit,
        "rel_err_refit": refit / y - 1.0,
        "te_refit_rounded_s": eval_eq31(rounded, x),
        "refit_coeffs": c,
        "refit_coeffs_rounded": rounded,
    }
