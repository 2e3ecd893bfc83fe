"""What a fit's values mean: bounds the optimum presses on, parameters that trade, physics checks.

After a fit (:func:`hydrorig.calibration.calibrate`):

- **bound flags** (:func:`bound_flags`): a fitted parameter within ``BOUND_TOL`` (1 %) of its bound
  range from a bound whose misfit still falls towards it (the one-sided derivative at the bound
  points outwards) is not determined by the data: the optimum lies beyond the bound, and the
  value is the bound's.  Such a value must not be read as a measurement; either the bound is a
  physical limit (then the model lacks something the data ask for) or it is too tight.
- **correlations** (:func:`correlations`): from the Jacobian J of the weighted residual vector
  at the optimum (on the fit's unit scale), the covariance ~ (J^T J)^-1 and its correlation
  matrix; a pair with |r| > ``TRADE_R`` (0.9) trades: the data determine one combination of the
  two, not both (named physically where known, e.g. the line's total compliance V/beta + C_wall
  for the bulk modulus and the hose wall; else the direction on the unit scale).
- **amplifier check** (:func:`amplifier_check`): the amplifier's voltage and current limits
  against the motor and amplifier data the thesis gives (Section 2.2.2: about 60 N m peak
  torque, 13 N m to destroke the pump; Appendix C: R, K_t, K_b; Figure 3.8: the 2 -> 14 deg
  step's rise time of about 16 ms above 6.9 MPa; Appendix A.8: the 0-150 V DC supply of the
  current calibration).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import ParameterSet
from ..tables import load_claims

__all__ = [
    "BOUND_TOL",
    "TRADE_R",
    "BoundFlag",
    "Correlations",
    "Check",
    "bound_flags",
    "correlations",
    "amplifier_check",
    "jacobian",
    "COMBINATIONS",
]

#: a fitted value this close to a bound (fraction of the bound range) is "at" it
BOUND_TOL = 0.01
#: a pair of parameters with |correlation| above this trades
TRADE_R = 0.9

#: Section 2.2.2: the DC motor's maximum torque "about 60 Nm"; 13 N m fully destrokes the pump
PEAK_TORQUE_NM = 60.0
DESTROKE_TORQUE_NM = 13.0
#: Appendix A.8: the DC power supply of the motor-current calibration, 0-150 V
CAL_SUPPLY_V = 150.0


@dataclass(frozen=True)
class BoundFlag:
    """A fitted parameter at a bound: ``side`` "lo"/"hi", ``distance`` from it (fraction of the
    range), ``slope`` the one-sided derivative of the misfit towards the bound per unit of the
    range (positive: the misfit still falls beyond it), ``beyond`` whether it does."""

    key: str
    side: str
    value: str
    bound: str
    distance: float
    slope: float
    beyond: bool

    @property
    def text(self) -> str:
        """What the flag means, in a sentence."""
        where = "lower" if self.side == "lo" else "upper"
        if self.beyond:
            return (
                f"{self.key} = {self.value} sits at its {where} bound {self.bound} and the misfit still falls "
                f"beyond it (one-sided derivative {self.slope:+.3g} per bound range towards it): the data ask for a "
                "value past the bound, so the fitted value is the bound's, not a measurement"
            )
        return (
            f"{self.key} = {self.value} sits at its {where} bound {self.bound} but the misfit falls away from it "
            f"(derivative {self.slope:+.3g} towards it): the minimum lies inside the bounds, and the fit has not "
            "reached it along this parameter"
        )


@dataclass
class Correlations:
    """The parameter correlations at the optimum: ``keys``, the correlation matrix ``r`` (nan for
    a parameter the residuals do not depend on), ``undetermined`` keys, the ``pairs`` with
    |r| > TRADE_R as (key a, key b, r, what the data determine)."""

    keys: list[str]
    r: np.ndarray
    undetermined: list[str] = field(default_factory=list)
    pairs: list[tuple[str, str, float, str]] = field(default_factory=list)
    singular_values: list[float] = field(default_factory=list)
    at_bound: list[str] = field(default_factory=list)  # held by a bound the optimum presses on: left out

    def as_dict(self) -> dict[str, Any]:
        """A JSON-friendly copy."""
        return {
            "keys": self.keys,
            "r": [[None if not math.isfinite(v) else round(float(v), 4) for v in row] for row in self.r],
            "undetermined": self.undetermined,
            "at_bound": self.at_bound,
            "pairs": [{"a": a, "b": b, "r": round(r, 4), "identified": w} for a, b, r, w in self.pairs],
        }


@dataclass(frozen=True)
class Check:
    """One physics check: ``name``, the ``value`` the set implies, what it is checked ``against``,
    whether it ``holds``, and the explanation ``text``."""

    name: str
    value: str
    against: str
    holds: bool
    text: str


def bound_flags(
    keys: Sequence[str],
    u: np.ndarray,
    gradient: np.ndarray,
    shown: Callable[[str, float], str] | None = None,
    bounds: Sequence[tuple[str, str]] | None = None,
    tol: float = BOUND_TOL,
) -> list[BoundFlag]:
    """The parameters at a bound (``u`` on the unit scale: 0 lower, 1 upper, within ``tol``)
    with the misfit's one-sided ``gradient`` there (per unit of the range, from the inward
    difference): flagged ``beyond`` when the misfit falls towards the bound.  ``shown(key,
    u)`` formats a value, ``bounds`` the (lower, upper) texts (for the messages)."""
    out = []
    for i, k in enumerate(keys):
        show = shown or (lambda _k, x: f"{x:.4g}")
        lo_t, hi_t = bounds[i] if bounds else ("0", "1")
        if u[i] <= tol:
            slope = float(gradient[i])  # dM/du > 0: M falls as u goes down to (and past) 0
            out.append(BoundFlag(k, "lo", show(k, float(u[i])), lo_t, float(u[i]), slope, slope > 0))
        elif u[i] >= 1.0 - tol:
            slope = -float(gradient[i])
            out.append(BoundFlag(k, "hi", show(k, float(u[i])), hi_t, float(1.0 - u[i]), slope, slope > 0))
    return out


def jacobian(
    residuals_many: Callable[[list[np.ndarray]], list[np.ndarray]], u: np.ndarray, r0: np.ndarray, h: float = 0.02
) -> np.ndarray:
    """Forward differences of the residual vector at ``u`` (unit scale; ``residuals_many``
    evaluates a batch of points), each step ``h`` taken inwards (towards the middle of the
    range, so a point at a bound gives the one-sided derivative)."""
    steps = [h if u[i] <= 0.5 else -h for i in range(u.size)]
    trials = []
    for i, st in enumerate(steps):
        v = np.array(u, float)
        v[i] += st
        trials.append(v)
    rs = residuals_many(trials) if trials else []
    cols = [(r - r0) / st if r.size == r0.size else np.full(r0.size, np.nan) for r, st in zip(rs, steps)]
    return np.column_stack(cols) if cols else np.zeros((r0.size, 0))


def _total_compliance(p: ParameterSet) -> tuple[str, float]:
    vol = float(p["pump.volume"]) + float(p["hydraulic_motor.volume"])
    c = vol / float(p["fluid.bulk_modulus"]) + float(p["line.wall_compliance"])
    return "total line compliance V/beta + C_wall", c * 1e12  # cm^3/MPa


#: pairs whose traded combination has a physical name: {a, b} -> pset -> (name, value in display unit), unit
COMBINATIONS: dict[frozenset[str], tuple[Callable[[ParameterSet], tuple[str, float]], str]] = {
    frozenset({"fluid.bulk_modulus", "line.wall_compliance"}): (_total_compliance, "cm^3/MPa"),
}


def correlations(
    keys: Sequence[str], jac: np.ndarray, pset: ParameterSet | None = None, at_bound: Sequence[str] = ()
) -> Correlations:
    """The correlation matrix of the fitted parameters from the Jacobian ``jac`` (residuals x
    parameters, unit scale) at the optimum: (J^T J)^-1 normalised; a column of zeros (a
    parameter nothing depends on) is left out and listed as undetermined; so are the
    parameters ``at_bound`` (held by a bound the misfit presses on: they are not free at the
    optimum, and their columns would make the others look correlated)."""
    keys = list(keys)
    n = len(keys)
    r = np.full((n, n), np.nan)
    jac = np.nan_to_num(np.asarray(jac, float))
    norms = np.linalg.norm(jac, axis=0) if jac.size else np.zeros(n)
    scale = max(float(norms.max()) if norms.size else 0.0, 1e-300)
    held = set(at_bound)
    live = [i for i in range(n) if norms[i] > 1e-6 * scale and keys[i] not in held]
    und = [keys[i] for i in range(n) if i not in live and keys[i] not in held]
    sv: list[float] = []
    if live:
        j = jac[:, live]
        jtj = j.T @ j
        cov = np.linalg.pinv(jtj, rcond=1e-12)
        d = np.sqrt(np.clip(np.diag(cov), 1e-300, None))
        sub = cov / np.outer(d, d)
        for a, ia in enumerate(live):
            for b, ib in enumerate(live):
                r[ia, ib] = sub[a, b]
        sv = [float(x) for x in np.linalg.svd(j, compute_uv=False)]
    pairs = []
    for a in range(n):
        for b in range(a + 1, n):
            if math.isfinite(r[a, b]) and abs(r[a, b]) > TRADE_R:
                pairs.append(
                    (keys[a], keys[b], float(r[a, b]), _identified(keys[a], keys[b], r[a, b], jac, a, b, pset))
                )
    return Correlations(keys, r, und, pairs, sv, [k for k in keys if k in held])


def _identified(ka: str, kb: str, rab: float, jac: np.ndarray, a: int, b: int, pset: ParameterSet | None) -> str:
    comb = COMBINATIONS.get(frozenset({ka, kb}))
    if comb is not None and pset is not None:
        name, v = comb[0](pset)[0], comb[0](pset)[1]
        return f"{name} = {v:.4g} {comb[1]} (one identified combination, not two values)"
    # the well-determined direction of the pair on the unit scale: the larger singular vector
    j2 = jac[:, [a, b]]
    _, _, vt = np.linalg.svd(j2, full_matrices=False)
    ca, cb = vt[0]
    return (
        f"the combination {ca:+.2f} u({ka}) {cb:+.2f} u({kb}) (unit scale of the bounds) is determined; "
        f"moving along {vt[-1][0]:+.2f}, {vt[-1][1]:+.2f} barely changes the misfit"
    )


def _figure_38_rise_ms() -> float:
    """Figure 3.8's rise time above 6.9 MPa (ms), from the claims file (F38-hiP)."""
    for c in load_claims():
        if c["claim_id"] == "F38-hiP":
            return float(c["published"])
    return 16.0  # pragma: no cover - the claims file has it


def amplifier_check(p: ParameterSet) -> list[Check]:
    """The amplifier's limits of the set ``p`` against the thesis's motor and amplifier data
    (module docstring); each :class:`Check` says what holds and what it means."""
    r_w, kt, kb = float(p["dc_motor.resistance"]), float(p["dc_motor.torque_constant"]), float(p["dc_motor.back_emf"])
    i_max = float(p["amplifier.current_limit"])
    limited = str(p["amplifier.voltage_limited"]) == "yes"
    v_max = float(p["amplifier.voltage_limit"]) if limited else math.inf
    out = []
    i_stall = v_max / r_w
    i_avail = min(i_max, i_stall)
    t_avail = kt * i_avail
    out.append(
        Check(
            "current limit reachable",
            f"V_max / R = {i_stall:.3g} A" if limited else "no voltage limit",
            f"amplifier.current_limit {i_max:.3g} A (rated about {PEAK_TORQUE_NM:g} N m / K_t {kt:g} N m/A)",
            i_stall >= i_max,
            "the voltage limit caps the winding current below the current limit even at standstill: the current "
            "limit never acts"
            if i_stall < i_max
            else "the current limit is reachable",
        )
    )
    out.append(
        Check(
            "peak torque (Section 2.2.2)",
            f"K_t min(I_max, V_max/R) = {t_avail:.3g} N m",
            f"about {PEAK_TORQUE_NM:g} N m (Section 2.2.2)",
            t_avail >= 0.8 * PEAK_TORQUE_NM,
            f"the set's amplifier can give {t_avail:.3g} N m at standstill, {100 * t_avail / PEAK_TORQUE_NM:.0f} % of "
            f"the motor's quoted peak; the peak needs {PEAK_TORQUE_NM / kt:.3g} A, i.e. "
            f"{PEAK_TORQUE_NM / kt * r_w:.3g} V across the winding at standstill",
        )
    )
    out.append(
        Check(
            "destroking torque (Section 2.2.2)",
            f"{t_avail:.3g} N m available",
            f"{DESTROKE_TORQUE_NM:g} N m to fully destroke the pump",
            t_avail >= DESTROKE_TORQUE_NM,
            "enough torque to destroke the pump at standstill"
            if t_avail >= DESTROKE_TORQUE_NM
            else "not enough torque to destroke the pump",
        )
    )
    rise = _figure_38_rise_ms() * 1e-3
    # a 2 -> 14 deg step: 10-90 % of 12 deg in the rise time is the mean speed over the rise
    w_rise = math.radians(0.8 * 12.0) / rise
    emf = kb * w_rise
    if limited:
        headroom = v_max - emf
        out.append(
            Check(
                "back-EMF at Figure 3.8's rise",
                f"K_b omega = {emf:.3g} V at {w_rise:.3g} rad/s (0.8 x 12 deg in {1e3 * rise:g} ms)",
                f"amplifier.voltage_limit {v_max:.3g} V",
                headroom > 0.5 * v_max,
                f"at the mean swashplate speed of Figure 3.8's {1e3 * rise:g} ms rise the back-EMF takes "
                f"{100 * emf / v_max:.0f} % of the supply, leaving {headroom:.3g} V for R i + L di/dt "
                f"({max(headroom, 0) / r_w:.3g} A at most)"
                + (
                    ": the limit sets the rise-time plateau through the motor's back-EMF, a speed limit, not a "
                    "torque limit"
                    if headroom <= 0.5 * v_max
                    else ": the supply does not limit the swashplate's speed at that rise"
                ),
            )
        )
        out.append(
            Check(
                "supply against Appendix A.8",
                f"{v_max:.3g} V",
                f"the 0-{CAL_SUPPLY_V:g} V DC supply of the current calibration (Appendix A.8)",
                v_max >= PEAK_TORQUE_NM / kt * r_w,
                f"a {v_max:.3g} V supply cannot drive the {PEAK_TORQUE_NM / kt:.3g} A the quoted peak torque needs "
                f"(that takes {PEAK_TORQUE_NM / kt * r_w:.3g} V at standstill); the thesis gives no amplifier "
                "supply, so a limit this low is the fit's stand-in for whatever slows the rig's swashplate "
                "(Figure 3.8's plateau), not the rig's supply"
                if v_max < PEAK_TORQUE_NM / kt * r_w
                else "the supply can drive the quoted peak torque at standstill",
            )
        )
    return out
