"""The continuous misfit of a calibration (``loss = "normalised"``).

The report's verdicts (yes / partly / no) are steps: a fit that counts them moves in jumps and a
small parameter change can change the misfit by a whole claim.  The normalised misfit instead
measures each fitted claim by the *quantities* it compares, each at each operating point it
names, as a normalised error

    r = (simulated - published) / sigma

where ``sigma`` is the published value's stated scatter where the thesis gives one (Figure 5.8:
+/- 1 %), else the reading accuracy of the table or figure the value comes from.  ``sigma`` is
stated in the targets file per claim (glob patterns), with its justification::

    [sigma]
    "T31-k*" = { rel = 0.05, why = "Table 3.1 gives K_cr to two digits ..." }
    "F38-*"  = { abs = 1.0, why = "Figure 3.8 read to +/- 1 ms" }      # the claim's unit

(``abs``: in the claim's unit; ``rel``: a fraction of the published value, or of the threshold
for a test).  The misfit is ``sum_claims w_claim * sum_points r^2`` with the weights of
``[calibration.weights]`` (default 1): a chi-square, never a verdict count.  Each ``r`` is a
continuous function of the simulated values, so a small parameter change gives a small change
of the misfit.  What ``r`` is, by the claim's kind:

- a value (one point or several): the error above, at each point;
- a range [low, high]: the distance outside the range (0 inside) over sigma, at each point;
- a test (the qualitative claims with a computed test, e.g. "undershoot <= half the
  overshoot"): the amount by which the test fails (0 where it holds) over sigma, at each
  point; the quantity each test measures is given below (:data:`QUANTITIES`);
- a trend: the Pearson correlation c of the values with the pressure in the claimed direction,
  r = max(0, 0.8 - c) / sigma (the ranks of the report's rule are not continuous).

A value that cannot be measured (a failed run, no spectral peak) costs ``R_MISS``; every r is
softly clipped, ``R_MISS tanh(r / R_MISS)`` (smooth, bounded).  A claim with no continuous
quantity (a limit cycle present or absent, a design found or not) has none: the targets file
must exclude it from a normalised fit (:func:`check_claims` says which), so that the report does
not call it fitted.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..analysis import SOURCES
from ..claims.evaluate import Ctx, Missing
from ..claims.targets import CalibrationError, Sigma, parse_sigma, sigma_for
from ..experiments.procedures.spectrum import SHORT

__all__ = [
    "R_MISS",
    "TREND_TARGET",
    "Quantity",
    "Sigma",
    "QUANTITIES",
    "NO_CONTINUOUS",
    "parse_sigma",
    "sigma_for",
    "claim_quantities",
    "claim_parts",
    "check_claims",
    "soft_clip",
]

#: the normalised error of a value that could not be measured, and the soft clip of every error
R_MISS = 10.0
#: the correlation with the pressure in the claimed direction a trend is held to
TREND_TARGET = 0.8


@dataclass(frozen=True)
class Quantity:
    """One compared quantity of a claim at one operating point.

    ``kind``: ``"value"`` (``simulated`` against ``target``), ``"range"`` (against [``low``,
    ``high``], None an open end), ``"test"`` (``simulated`` is the amount by which a test fails,
    0 or less where it holds; ``target`` its threshold, for a relative sigma) or ``"trend"``
    (``simulated`` the correlation in the claimed direction); ``scale`` divides the error
    before sigma (to put the parts of one claim in one unit).  Units: the claim's."""

    label: str
    kind: str
    simulated: float
    target: float = 0.0
    low: float | None = None
    high: float | None = None
    scale: float = 1.0


def soft_clip(r: float) -> float:
    """``R_MISS tanh(r / R_MISS)``: about r for small r, at most R_MISS; R_MISS for a nan."""
    if r is None or not math.isfinite(r):
        return R_MISS
    return R_MISS * math.tanh(r / R_MISS)


def _reference(q: Quantity) -> float:
    """What a relative sigma is a fraction of: the published value, the violated end of a range
    (the nearer end inside it), a test's threshold."""
    if q.kind == "range":
        end = q.low if q.low is not None and (q.high is None or q.simulated < q.low) else q.high
        return end if end is not None else 1.0
    return q.target


def _error(q: Quantity, sig: Sigma) -> float:
    s = sig.of(_reference(q)) * q.scale
    v = q.simulated
    if v is None or not math.isfinite(v):
        return R_MISS
    if q.kind == "value":
        r = (v - q.target) / s
    elif q.kind == "range":
        d = 0.0
        if q.low is not None and v < q.low:
            d = q.low - v
        elif q.high is not None and v > q.high:
            d = v - q.high
        r = d / s
    elif q.kind == "test":
        r = max(0.0, v) / s
    elif q.kind == "trend":
        r = max(0.0, TREND_TARGET - v) / s
    else:  # pragma: no cover - the table below uses the four kinds
        raise ValueError(q.kind)
    return soft_clip(r)


# ----------------------------------------------------------------------------- the quantities of each claim
PS, CL, SV, BC, RS, IL, POC, CG = (
    "pump-step",
    "constant-load-campaign",
    "servo-valve-step",
    "bypass-controller-comparison",
    "ripple-spectrum",
    "inertial-load-campaign",
    "proof-of-concept",
    "critical-gain-sweep",
)
Getter = Callable[[Ctx, Mapping[str, Any]], list[Quantity]]


def _pts(s, where: Callable[[float], bool] | None = None, at: float | None = None) -> list[int]:
    if at is not None:
        i = s.at(at)
        if i is None:
            raise Missing(f"no operating point at {at:g}")
        return [i]
    return [i for i in range(s.x.size) if where is None or where(float(s.x[i]))]


def _lab(cid: str, s, i: int) -> str:
    x = float(s.x[i])
    return f"{cid}@{x:g}" if math.isfinite(x) else cid


def _value_at(exp: str, name: str, at: float) -> Getter:
    def g(c: Ctx, cl):
        s = c.series(exp, name)
        i = _pts(s, at=at)[0]
        return [Quantity(cl["claim_id"], "value", float(s.y[i]), float(cl["published"]))]

    return g


def _over(exp: str, name: str, where=None, divide: str | None = None, published: float | None = None) -> Getter:
    def g(c: Ctx, cl):
        s = c.series(exp, name)
        d = c.series(exp, divide) if divide else None
        pub = float(cl["published"]) if published is None else published
        out = []
        for i in _pts(s, where):
            v = float(s.y[i]) / float(d.y[i]) if d is not None and d.y[i] != 0 else float(s.y[i])
            out.append(Quantity(_lab(cl["claim_id"], s, i), "value", v if d is None or d.y[i] != 0 else math.nan, pub))
        return out

    return g


def _range(exp: str, names: Sequence[str], where=None) -> Getter:
    def g(c: Ctx, cl):
        lo = float(cl["low"]) if cl.get("low") not in (None, "") else None
        hi = float(cl["high"]) if cl.get("high") not in (None, "") else None
        out = []
        for n in names:
            s = c.series(exp, n)
            tag = f":{n.split(':')[0]}" if len(names) > 1 else ""
            for i in _pts(s, where):
                out.append(Quantity(_lab(cl["claim_id"] + tag, s, i), "range", float(s.y[i]), low=lo, high=hi))
        return out

    return g


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or np.ptp(x) == 0:
        return math.nan
    sy = float(np.std(y))
    if sy == 0:
        return 0.0
    return float(np.mean((x - x.mean()) * (y - y.mean())) / (np.std(x) * sy))


def _trend(exp: str, name: str, direction: str, where=None) -> Getter:
    sgn = -1.0 if direction.startswith("decreas") else 1.0

    def g(c: Ctx, cl):
        s = c.series(exp, name)
        idx = _pts(s, where)
        return [Quantity(cl["claim_id"], "trend", sgn * _pearson(s.x[idx], s.y[idx]), TREND_TARGET)]

    return g


def _scalar(exp: str, name: str) -> Getter:
    def g(c: Ctx, cl):
        return [Quantity(cl["claim_id"], "value", float(c.scalar(exp, name)), float(cl["published"]))]

    return g


# tests: the amount by which each fails (0 or less where it holds)
def _undershoot(c: Ctx, cl):
    """F39-under: undershoot - 0.5 overshoot at each pressure (percentage points)."""
    o, u = c.series(PS, "run:percent_overshoot"), c.series(PS, "run:undershoot_percent")
    return [Quantity(_lab(cl["claim_id"], o, i), "test", float(u.y[i] - 0.5 * o.y[i]), 1.0) for i in range(o.x.size)]


def _tracking(c: Ctx, cl):
    """F36-track: the largest tracking error at 3.45 MPa less the visible error (deg)."""
    s = c.series("pump-steady-ramp", "max_abs_error")
    vis = float(c.scalar("pump-steady-ramp", "visible_error_deg"))
    i = _pts(s, at=3.45)[0]
    return [Quantity(cl["claim_id"], "test", float(s.y[i]) - vis, vis)]


def _valve_flat(c: Ctx, cl):
    """F43-flat: the relative change of the rise time from 6.9 to 7.6 MPa beyond 10 %, and the
    overshoot's change beyond 5 points (scaled by 50: 5 points count as 0.10)."""
    r, o = c.series(SV, "run:rise_time_ms"), c.series(SV, "run:percent_overshoot")
    i, j = _pts(r, at=6.9)[0], _pts(r, at=7.59)[0]
    dr = abs(r.y[j] - r.y[i]) / r.y[i] if r.y[i] else math.nan
    do = abs(o.y[j] - o.y[i])
    return [
        Quantity(cl["claim_id"] + ":rise", "test", float(dr) - 0.10, 0.10),
        Quantity(cl["claim_id"] + ":overshoot", "test", float(do) - 5.0, 0.10, scale=50.0),
    ]


def _bypass_kcr(which: str) -> Getter:
    def g(c: Ctx, cl):
        o = c.outcome(BC)
        key = f"{which}:simulate" if f"{which}:simulate" in o.scalars else f"{which}:linearize"
        if key not in o.scalars:
            raise Missing("bypass critical gain not computed")
        return [Quantity(cl["claim_id"], "value", float(o.scalars[key]), float(cl["published"]))]

    return g


def _pipid(c: Ctx, cl):
    """F46-PIPID: the plain PI and PID overshoots against the range (%)."""
    lo, hi = float(cl["low"]), float(cl["high"])
    return [
        Quantity(f"{cl['claim_id']}:{n}", "range", float(c.scalar(BC, f"{n}:overshoot_percent")), low=lo, high=hi)
        for n in ("pi", "pid")
    ]


def _best(c: Ctx, cl):
    """F410-best: the resettable PID's overshoot less the lowest of the resettable PI's and the P's (points)."""
    r = float(c.scalar(BC, "resettable-pid:overshoot_percent"))
    m = min(float(c.scalar(BC, f"{n}:overshoot_percent")) for n in ("resettable-pi", "p"))
    return [Quantity(cl["claim_id"], "test", r - m, 1.0)]


def _poc_os(c: Ctx, cl):
    """F411-os: (with - without) / without for the overshoot and for the first lobe's duration (fractions)."""
    out = []
    for part, name in (("overshoot", "percent_overshoot"), ("lobe", "overshoot_duration_ms")):
        a, b = float(c.series(POC, f"bypass:{name}").y[0]), float(c.series(POC, f"no-bypass:{name}").y[0])
        out.append(Quantity(f"{cl['claim_id']}:{part}", "test", (a - b) / b if b else math.nan, 1.0))
    return out


def _lower_above(c: Ctx, cl):
    """F57-hi: the steady mean with bypass less without, above 6.9 MPa (rad/s)."""
    a, b = c.series(CL, "bypass:steady_mean"), c.series(CL, "no-bypass:steady_mean")
    return [
        Quantity(_lab(cl["claim_id"], a, i), "test", float(a.y[i] - b.y[i]), 1.0) for i in _pts(a, lambda x: x > 6.9)
    ]


def _psd_trend(c: Ctx, cl):
    """F510-trend: the correlation of each source's PSD level with the backpressure (six parts)."""
    out = []
    for src in SOURCES:
        s = c.series(RS, f"no-bypass:psd_{SHORT[src]}_dB")
        out.append(Quantity(f"{cl['claim_id']}:{SHORT[src]}", "trend", _pearson(s.x, s.y), TREND_TARGET))
    return out


def _psd_bypass(c: Ctx, cl):
    """F510-bypass: at each backpressure, minus the median over the sources of (with - without) (dB)."""
    a0 = c.series(RS, "bypass:psd_pump_dB")
    out = []
    for i in range(a0.x.size):
        d = [
            float(c.series(RS, f"bypass:psd_{SHORT[s]}_dB").y[i] - c.series(RS, f"no-bypass:psd_{SHORT[s]}_dB").y[i])
            for s in SOURCES
        ]
        d = [x for x in d if math.isfinite(x)]
        out.append(Quantity(_lab(cl["claim_id"], a0, i), "test", -float(np.median(d)) if d else math.nan, 1.0))
    return out


def _il_value(name: str) -> Getter:
    return _value_at(IL, name, 3.45)


def _build() -> dict[str, Getter]:
    q: dict[str, Getter] = {}
    p9 = (0.0, 1.73, 3.45, 5.18, 6.9, 8.63, 10.35, 12.08, 13.8)
    for k, p in enumerate(p9):
        q[f"T31-k{k}"] = _value_at(CG, "kcr", p)
        q[f"T31-f{k}"] = _value_at(CG, "freq", p)
    for k, p in ((0, 0.0), (2, 6.9), (4, 13.8)):
        for gn in ("kp", "ki", "kd"):
            q[f"T33-{gn}{k}"] = _value_at(CG, f"zn:{gn}", p)
    q["F38-range"] = _range(PS, ["run:rise_time_ms"])
    q["F38-hiP"] = _over(PS, "run:rise_time_ms", where=lambda x: x > 6.95)
    q["F37-6.9"] = _value_at(PS, "run:rise_time_ms", 6.9)
    q["F38-trend"] = _trend(PS, "run:rise_time_ms", "decreasing", where=lambda x: x <= 6.95)
    q["F39-range"] = _range(PS, ["run:percent_overshoot"])
    q["F39-trend"] = _trend(PS, "run:percent_overshoot", "increasing")
    q["F39-under"] = _undershoot
    q["F36-track"] = _tracking
    q["F43-3.45"] = _value_at(SV, "run:rise_time_ms", 3.45)
    q["F43-hi"] = _over(SV, "run:rise_time_ms", where=lambda x: x > 6.0)
    q["F43-flat"] = _valve_flat
    q["T41-kcr"] = _bypass_kcr("kcr")
    q["T41-pcr"] = _bypass_kcr("pcr")
    q["F46-P"] = _scalar(BC, "p:overshoot_percent")
    q["F46-PIPID"] = _pipid
    q["F48-delay"] = _scalar(BC, "pi:t_valve_open_s")
    q["F410-best"] = _best
    q["F411-os"] = _poc_os
    q["F52-rise"] = _value_at(CL, "no-bypass:rise_time_ms", 5.19)
    q["F55-range"] = _range(CL, ["no-bypass:rise_time_ms"])
    q["F55-trend"] = _trend(CL, "no-bypass:rise_time_ms", "decreasing")
    q["F54-none"] = _range(CL, ["no-bypass:percent_overshoot"])
    q["F54-half"] = _over(CL, "bypass:percent_overshoot", divide="no-bypass:percent_overshoot")
    q["F53-trend"] = _trend(CL, "no-bypass:percent_overshoot", "increasing")
    q["F54-settle"] = _over(CL, "no-bypass:settling_time_ms")
    q["F57-ss"] = _range(CL, ["no-bypass:steady_mean", "bypass:steady_mean"], where=lambda x: x < 6.9)
    q["F57-hi"] = _lower_above
    q["F56-ratio"] = _over(CL, "bypass:rms_ripple", divide="no-bypass:rms_ripple")
    q["F56-trend"] = _trend(CL, "no-bypass:rms_ripple", "increasing")
    q["F58-tr"] = _over(CL, "efficiency:pointwise:transient", published=96.0)
    q["F58-ss-lo"] = _value_at(CL, "efficiency:pointwise:steady", 0.0)
    q["F58-ss-mid"] = _value_at(CL, "efficiency:pointwise:steady", 8.65)
    q["F58-ss-hi"] = _value_at(CL, "efficiency:pointwise:steady", 12.11)
    q["F58-all"] = _over(CL, "efficiency:pointwise:whole", where=lambda x: x < 6.9)
    q["F510-trend"] = _psd_trend
    q["F510-bypass"] = _psd_bypass
    q["F512-swash"] = _il_value("probe:swash_mode_Hz")
    q["F512-motor"] = _il_value("probe:motor_mode_Hz")
    q["F513-settle"] = _il_value("design-motor-mode:settling_time_ms")
    return q


#: claim id -> the quantities it compares (from the experiments' outcomes)
QUANTITIES: dict[str, Getter] = _build()

#: the prediction claims without a continuous quantity, and why (excluded from a normalised fit)
NO_CONTINUOUS: dict[str, str] = {
    "F43-fail": "met by construction (the pilot-stage model was chosen to reproduce it)",
    "F511-lc": "a limit cycle present or absent: no continuous measure",
    "F511-by": "settles or not: no continuous measure",
    "F512-30": "a limit cycle present or absent: no continuous measure",
    "F512-11": "settles or not: no continuous measure",
    "F513-12": "acceptable or not, with a design found or not: no continuous measure",
}


def claim_quantities(outcomes: Mapping[str, Any], claim: Mapping[str, Any], failures=None) -> list[Quantity]:
    """The quantities ``claim`` compares, from ``outcomes`` (experiment name -> outcome); an
    experiment or value that is missing gives one quantity without a value."""
    g = QUANTITIES.get(claim["claim_id"])
    if g is None:
        return []
    try:
        return g(Ctx(outcomes, failures), claim)
    except (Missing, KeyError, IndexError, ValueError, TypeError, ZeroDivisionError):
        return [Quantity(claim["claim_id"], "value", math.nan)]


def claim_parts(
    outcomes: Mapping[str, Any], claim: Mapping[str, Any], sigmas: Sequence[Sigma], failures=None
) -> tuple[tuple[str, float], ...]:
    """(label, normalised error) of each quantity of ``claim`` (module docstring)."""
    sig = sigma_for(sigmas, claim["claim_id"])
    if sig is None:
        raise CalibrationError(
            "targets", f"sigma.{claim['claim_id']}", "no scatter for a fitted claim", "a [sigma] row"
        )
    return tuple((q.label, _error(q, sig)) for q in claim_quantities(outcomes, claim, failures))


def check_claims(origin: str, claims: Sequence[Mapping[str, Any]], sigmas: Sequence[Sigma]) -> None:
    """For a normalised fit: every fitted claim has a continuous quantity and a sigma; one
    :class:`CalibrationError` names the first that has not (and the remedy)."""
    for c in claims:
        cid = c["claim_id"]
        if cid not in QUANTITIES:
            why = NO_CONTINUOUS.get(cid, "no continuous quantity is defined for it")
            raise CalibrationError(
                origin, f"claims ({cid})", f"{cid} cannot be fitted with loss = 'normalised': {why}", "exclude it"
            )
        if sigma_for(sigmas, cid) is None:
            raise CalibrationError(
                origin,
                f"sigma.{cid}",
                "no scatter or reading accuracy for this fitted claim",
                "a [sigma] row matching it, e.g. " + f'"{cid}" = {{ rel = 0.1, why = "..." }}',
            )
