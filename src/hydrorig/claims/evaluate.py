"""The published claims (data/claims.csv) beside the simulated values, with a verdict, the
basis of each claim for the parameter set judged, and what pins a value.

The verdict rule (stated in the report, :data:`RULE_TEXT`):

- value: "yes" within 25 % of the published value, "partly" within 50 %, else "no".
- effect (a ratio near 1, a relative efficiency near 100 %, "halves the overshoot"): judged on
  the effect, the departure from no change (ratio - 1, efficiency - 100 %): published 1.2 is an
  effect of +0.20, so a simulated 1.05 (+0.05) is "no"; "yes" within 25 % of the published
  effect, "partly" within 50 %, and the effect's sign must match (where the published effect
  is larger than its scatter); "halves the overshoot" is an effect of -0.5.
- no difference (rise time the same with and without the bypass): the absolute difference
  against a stated tolerance (1 ms, one sample of the 1 kHz acquisition): "yes" within it,
  "partly" within twice it.
- scatter: where the thesis shows repeats and states their scatter, the tolerance is the
  larger of the rule's and the published scatter ("partly": twice the scatter): the relative
  efficiencies of Figure 5.8 (three tests, "a scatter of about +/- 1 %", Section 5.2.2).
- range [low, high] (high may be open): each value "yes" inside, "partly" within 25 % of the
  nearer end, else "no"; the steady speed 99-101 rad/s "partly" within 5 %.
- operating points: a claim over several points uses every point: "yes" when every point is
  "yes", "partly" when every point is at least "partly" or at least half are "yes", else "no";
  a point with no value (no peak found, a failed run) is left out and caps the verdict at
  "partly"; a point where the run limit-cycles counts as "no" for a claim about a settled
  response (everything measured after a step).
- trend (increasing/decreasing with pressure): at least 4 points with a value; Spearman's rank
  correlation rho and its exact one-sided permutation p-value in the published direction (every
  ordering of the values over the points); "yes" when p < 0.05, "partly" when p < 0.2, else
  "no"; the p-value is shown; a limit-cycling point makes a trend of a settled response "no".
- qualitative: a computed test stated in each claim's note, "yes" when it holds at every
  operating point, "partly" at some, "no" at none (a limit-cycling point does not hold).
- one value at one point where the run limit-cycles (a metric of a response that never
  settles) is "no" with that reason; a quantity that could not be measured (a failed run, a
  missing design tool, no peak) is "no" with the reason.
- pinned: a value pinned by a hard stop (the swashplate at its 0 or 20 deg stop in the runs a
  claim rests on), a limit, or a modelled input (a parameter chosen to give it, a prescribed
  input) is labelled as such beside the verdict.

The basis of each claim for each parameter set (:func:`claim_bases`): ``derived`` (an input,
arithmetic, or met by construction for that set: the claims file's derived rows, the valve's
pilot-stage failure below 2 MPa, and any claim whose published value a parameter of the set was
chosen or calibrated to give, read from the set's source strings), ``fitted`` (a calibration
target of the targets file the set's sources name; a claim at a pressure between fitted ones is
interpolation, so fitted too) or ``predicted`` (neither).  The predicted score is the headline.
"""

from __future__ import annotations

import fnmatch
import itertools
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from scipy.stats import rankdata

from ..analysis import SOURCES
from ..experiments import load_experiment
from ..experiments.procedures.spectrum import SHORT
from ..tables import load_claims
from ..units import to_si
from .targets import find_targets, load_targets

__all__ = [
    "CLAIM_COLUMNS",
    "OBSERVATION_COLUMNS",
    "VERDICTS",
    "BASES",
    "RULE_TEXT",
    "BASIS_TEXT",
    "Rule",
    "Judgement",
    "load_claims",
    "verdict_value",
    "verdict_range",
    "verdict_trend",
    "verdict_points",
    "verdict_same",
    "verdict_fraction",
    "spearman_exact",
    "claim_bases",
    "evaluate_claims",
    "evaluate_observations",
    "basis_counts",
    "EVALUATORS",
    "OBSERVATIONS",
    "AUDIT",
    "SCATTER",
]

CLAIM_COLUMNS = [
    "claim_id",
    "thesis_ref",
    "quantity",
    "kind",
    "basis",
    "set_basis",
    "published",
    "low",
    "high",
    "simulated",
    "unit",
    "params",
    "verdict",
    "pinned",
    "note",
    "basis_reason",
]
OBSERVATION_COLUMNS = ["obs_id", "thesis_ref", "what", "test", "params", "value", "holds", "note"]
VERDICTS = ("yes", "partly", "no")
BASES = ("predicted", "fitted", "derived")
RULE_TEXT = (
    __doc__.split("The verdict rule (stated in the report, :data:`RULE_TEXT`):", 1)[1]
    .split("The basis of each claim", 1)[0]
    .strip()
)
BASIS_TEXT = " ".join(
    ("The basis of each claim" + __doc__.split("The basis of each claim", 1)[1])
    .replace(" (:func:`claim_bases`)", "")
    .replace("``", "'")
    .split()
)
ORDER = {"yes": 0, "partly": 1, "no": 2}


@dataclass(frozen=True)
class Rule:
    """Tolerances of the verdict.

    ``absolute``: in the claim's unit, else relative; ``effect``: judged on the departure from
    this no-change value (1 for a ratio, 100 for an efficiency in %); ``scatter``: the published
    scatter of repeated tests (claim's unit), the floor of the tolerance.
    """

    yes: float = 0.25
    partly: float = 0.5
    range_partly: float = 0.25
    absolute: bool = False
    effect: float | None = None
    scatter: float = 0.0


DEFAULT = Rule()
RATIO = Rule(effect=1.0)
#: Figure 5.8's three tests: "96 % with a scatter of about +/- 1 %" (Section 5.2.2)
EFFICIENCY = Rule(effect=100.0, scatter=1.0)
STEADY_SPEED = Rule(range_partly=0.05)
#: one sample of the 1 kHz acquisition: the resolution of a rise time measured on the rig
SAME_RISE_MS = 1.0

#: the published scatter of repeated tests (claim's unit), claim id -> (scatter or None, where the thesis gives it)
SCATTER: dict[str, tuple[float | None, str]] = {
    **{
        c: (1.0, "Section 5.2.2: Figure 5.8's three tests, 'a scatter of about +/- 1 %'")
        for c in ("F58-tr", "F58-ss-lo", "F58-ss-mid", "F58-ss-hi", "F58-all")
    },
    "F54-half": (
        None,
        "Figure 5.4 shows three tests; the text gives no number for their scatter and the figure's "
        "points are not in the claims data, so the rule's tolerance stands alone",
    ),
    "F38-range": (None, "Figure 3.8 shows three tests (scatter not given in the text)"),
    "F55-range": (None, "Figure 5.5 shows three tests (scatter not given in the text)"),
}


@dataclass
class Judgement:
    simulated: str
    verdict: str
    note: str
    value: float | None = None
    pinned: str = ""


# --------------------------------------------------------------------------- verdict rules
#: what the simulated column says where there is no number to show (the reason is in the note)
LIMIT_CYCLE, NOT_SETTLED, NO_PEAK, NOT_MEASURED = "limit cycle", "not settled", "no peak", "not measured"


def _fmt(v: float, unit: str = "") -> str:
    if v is None or not np.isfinite(v):
        return NOT_MEASURED
    a = abs(v)
    if a < 1e-9:  # round-off of a zero (an undershoot of 7e-15 %)
        return "0"
    s = f"{v:.3g}" if (a >= 1e-3 and a < 1e5) or a == 0 else f"{v:.3e}"
    if a >= 100 and a < 1e5:
        s = f"{v:.0f}" if a >= 1000 else f"{v:.1f}"
    return s


def _tolerances(ref: float, rule: Rule) -> tuple[float, float]:
    """(yes, partly) tolerances in the claim's unit around a published value or effect ``ref``."""
    if rule.absolute:
        ty, tp = rule.yes, rule.partly
    else:
        ty, tp = rule.yes * abs(ref), rule.partly * abs(ref)
    return max(ty, rule.scatter), max(tp, 2.0 * rule.scatter)


def verdict_value(sim: float, pub: float, rule: Rule = DEFAULT) -> tuple[str, str]:
    """(verdict, reason) of the simulated value ``sim`` against the published ``pub`` (both in the
    claim's unit) by ``rule`` (the value and effect rules)."""
    if sim is None or not np.isfinite(sim):
        return "no", "not measured"
    sc = f"; published scatter {rule.scatter:g}" if rule.scatter else ""
    if rule.effect is not None:
        e_pub, e_sim = pub - rule.effect, sim - rule.effect
        ty, tp = _tolerances(e_pub, Rule(rule.yes, rule.partly, scatter=rule.scatter))
        d = abs(e_sim - e_pub)
        v = "yes" if d <= ty else "partly" if d <= tp else "no"
        why = (
            f"effect {e_sim:+.3g} against the published {e_pub:+.3g} (no change = {rule.effect:g}; yes within "
            f"{ty:.3g}, partly within {tp:.3g}{sc})"
        )
        if abs(e_pub) > rule.scatter and e_sim * e_pub <= 0:
            return "no", why + "; the effect has the wrong sign or none"
        return v, why
    ty, tp = _tolerances(pub, rule)
    d = abs(sim - pub)
    v = "yes" if d <= ty else "partly" if d <= tp else "no"
    if rule.absolute or pub == 0:
        return v, f"{sim - pub:+.3g} from the published value (yes within {ty:g}, partly within {tp:g}{sc})"
    wide = (
        f" (tolerance widened to the published scatter {rule.scatter:g})" if rule.scatter > rule.yes * abs(pub) else ""
    )
    return v, f"{100 * (sim - pub) / abs(pub):+.0f} % from the published value{wide}"


def verdict_same(diff: float, tol: float) -> tuple[str, str]:
    """(verdict, reason) of a 'no difference' claim: the simulated difference ``diff`` against
    the stated tolerance ``tol`` (both in the claim's unit); "partly" within twice ``tol``."""
    if diff is None or not np.isfinite(diff):
        return "no", "not measured"
    v = "yes" if abs(diff) <= tol else "partly" if abs(diff) <= 2 * tol else "no"
    return v, f"difference {diff:+.3g} (yes within {tol:g}, partly within {2 * tol:g})"


def _range_point(v: float, low: float | None, high: float | None, rule: Rule) -> str:
    if not np.isfinite(v):
        return "no"
    if (low is None or v >= low) and (high is None or v <= high):
        return "yes"
    end = low if (low is not None and v < low) else high
    assert end is not None  # v is outside [low, high], so past an end that is given
    d = abs(v - end)
    ref = end - rule.effect if rule.effect is not None else end  # an effect range: 25 % of the effect at that end
    lim = rule.range_partly if rule.absolute else rule.range_partly * abs(ref)
    return "partly" if d <= max(lim, rule.scatter) else "no"


def verdict_points(verdicts: Sequence[str | None]) -> tuple[str, str]:
    """(verdict, reason) of a claim over operating points from ``verdicts``, the verdict at each
    point (None: the point has no value; it is left out and caps the verdict at "partly")."""
    judged = [v for v in verdicts if v is not None]
    missing = len(verdicts) - len(judged)
    if not judged:
        return "no", f"no value at any of the {len(verdicts)} point(s)"
    ny, np_ = judged.count("yes"), judged.count("partly")
    if ny == len(judged):
        v = "yes"
    elif ny + np_ == len(judged) or ny >= 0.5 * len(judged):
        v = "partly"
    else:
        v = "no"
    what = f"{ny} of {len(judged)} points yes, {np_} partly" if len(verdicts) > 1 else ""
    if missing:
        v = _cap(v, "partly")
        what = _join(what, f"{missing} of {len(verdicts)} point(s) without a value (at most 'partly')")
    return v, what


def verdict_range(
    values: Sequence[float], low: float | None, high: float | None, rule: Rule = DEFAULT
) -> tuple[str, str]:
    """(verdict, reason) of one or several simulated ``values`` against the published range
    [``low``, ``high``] (the claim's unit; None: open at that end) by ``rule`` (a nan value is a
    point without a value: left out, at most "partly")."""
    vals = [float(v) if v is not None else math.nan for v in values]
    if not vals or not any(np.isfinite(vals)):
        return "no", "not measured"
    per = [_range_point(v, low, high, rule) if np.isfinite(v) else None for v in vals]
    v, _ = verdict_points(per)
    ny, n = per.count("yes"), sum(p is not None for p in per)
    what = f"{ny} of {n} inside" if len(per) > 1 else ("inside" if ny else "outside")
    if n < len(per):
        what += f"; {len(per) - n} of {len(per)} point(s) without a value (at most 'partly')"
    return v, what


@lru_cache(maxsize=12)
def _permutations(n: int) -> np.ndarray:
    return np.array(list(itertools.permutations(range(n))), dtype=np.int8)


def _ranks(a: np.ndarray) -> np.ndarray:
    return rankdata(a)


def spearman_exact(x, y, direction: str = "increasing") -> tuple[float, float]:
    """(rho, p): Spearman's rank correlation and its exact one-sided permutation p-value in
    ``direction`` (the share of all orderings of y over x with a correlation at least as strong
    in that direction; ties share ranks).  Above 9 points, 200000 seeded random orderings."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    n = x.size
    if n < 2:
        return 0.0, 1.0
    rx, ry = _ranks(x) - (n + 1) / 2.0, _ranks(y) - (n + 1) / 2.0
    den = math.sqrt(float(rx @ rx) * float(ry @ ry))
    if den == 0:
        return 0.0, 1.0
    rho = float(rx @ ry) / den
    sign = -1.0 if direction.startswith("decr") else 1.0
    if n <= 9:
        perms = ry[_permutations(n)]
    else:  # pragma: no cover - no claim has more than 9 points
        rng = np.random.default_rng(0)
        perms = np.array([ry[rng.permutation(n)] for _ in range(200000)])
    dist = sign * (perms @ rx) / den
    p = float(np.mean(dist >= sign * rho - 1e-9))
    return rho, p


def verdict_trend(
    x: Sequence[float] | np.ndarray, y: Sequence[float] | np.ndarray, direction: str
) -> tuple[str, str, float]:
    """(verdict, reason, rho) of a claimed monotone trend of y with x ('increasing'/'decreasing'):
    at least 4 points; "yes" when the exact permutation p-value in the published direction is
    below 0.05, "partly" below 0.2."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 4:
        return "no", f"only {x.size} point(s) with a value: a trend needs at least 4", math.nan
    o = np.argsort(x)
    x, y = x[o], y[o]
    rho, p = spearman_exact(x, y, direction)
    v = "yes" if p < 0.05 else "partly" if p < 0.2 else "no"
    return (
        v,
        (
            f"Spearman rho = {rho:+.2f} over {x.size} points, exact one-sided p = {p:.3g} for "
            f"'{direction.split(' (')[0]}' (yes below 0.05, partly below 0.2)"
        ),
        rho,
    )


def verdict_fraction(n_hold: int, n: int) -> str:
    """The verdict of a claim that holds at ``n_hold`` of ``n`` cases: "yes" at all, "partly" at
    some, "no" at none (or without cases)."""
    if n == 0:
        return "no"
    return "yes" if n_hold == n else "partly" if n_hold > 0 else "no"


# --------------------------------------------------------------------------- evaluation context
class Missing(Exception):
    """The quantity a claim needs was not produced (reason in the message)."""


class Ctx:
    """The outcomes of one parameter set, by experiment name."""

    def __init__(self, outcomes: Mapping[str, Any], failures: Mapping[str, str] | None = None):
        self.outcomes = outcomes
        self.failures = dict(failures or {})

    def outcome(self, exp: str):
        o = self.outcomes.get(exp)
        if o is None:
            why = self.failures.get(exp, "the experiment was not run")
            raise Missing(f"experiment {exp} not available: {why}")
        return o

    def _get(self, exp: str, name: str, table: str):
        o = self.outcome(exp)
        values = getattr(o, table)
        if name not in values:
            if o.scalars.get("tuning_available") is False:
                raise Missing("not available: hydrorig.tuning could not be imported")
            raise Missing(f"{exp} produced no {name!r}")
        return values[name]

    def series(self, exp: str, name: str):
        return self._get(exp, name, "series")

    def scalar(self, exp: str, name: str):
        return self._get(exp, name, "scalars")

    def maybe(self, exp: str, name: str):
        """The series or None (for labels and notes that are not the claim's value)."""
        try:
            return self.series(exp, name)
        except Missing:
            return None


def _points(s, where: Callable[[np.ndarray], np.ndarray] | None = None, at: float | None = None):
    """Indices of the series' points selected by ``where`` or the one nearest ``at``."""
    if at is not None:
        i = s.at(at)
        if i is None:
            raise Missing(f"no operating point at {at:g} (points: {', '.join(f'{v:g}' for v in s.x)})")
        return np.array([i])
    idx = np.arange(s.x.size) if where is None else np.nonzero(where(s.x))[0]
    if idx.size == 0:
        raise Missing("no operating point in the claimed range")
    return idx


def _fmt_list(values) -> str:
    """Comma-separated values; those below 1e-4 of the largest are round-off: shown as 0."""
    vals = [float(v) for v in values]
    big = max((abs(v) for v in vals if np.isfinite(v)), default=0.0)
    return ", ".join("0" if np.isfinite(v) and abs(v) <= 1e-4 * big else _fmt(v) for v in vals)


def _missing(s, idx, name: str = "") -> str:
    """The simulated column's text where no settled value exists: 'limit cycle' when a run at one
    of the points limit-cycles, 'not settled' for a settling time that was never reached, else
    'not measured'."""
    if any(bool(s.lc[i]) for i in idx):
        return LIMIT_CYCLE
    if "settling" in name:
        return NOT_SETTLED
    return NOT_MEASURED


def _xs(s, idx, unit_x: str = "MPa") -> str:
    if not np.isfinite(s.x).all():
        return "the run"
    return ", ".join(f"{s.x[i]:g}" for i in idx) + (f" {unit_x}" if unit_x else "")


_lc_text = _xs


def _cap(v: str, cap: str | None) -> str:
    if cap is None:
        return v
    return v if ORDER[v] >= ORDER[cap] else cap


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


def _status(s, i, settled: bool = True, other=None, never: bool = False) -> str:
    """'lc' (the run at point i limit-cycles: a settled-response claim is 'no' there), 'never'
    (with ``never``: a rise or settling time that was never reached, 'no' there too),
    'missing' (no value: a failed run, no peak; left out) or 'ok'."""
    qs = [q for q in (s, other) if q is not None]
    if settled and any(bool(q.lc[i]) for q in qs):
        return "lc"
    if any(bool(q.failed[i]) for q in qs):
        return "missing"
    if any(not np.isfinite(q.y[i]) for q in qs):
        return "never" if never else "missing"
    return "ok"


def _never(name: str) -> bool:
    return "rise_time" in name or "settling_time" in name


def _judge_points(statuses: Sequence[str], verdicts: Sequence[str | None]) -> list[str | None]:
    return ["no" if st in ("lc", "never") else None if st == "missing" else v for st, v in zip(statuses, verdicts)]


def _point_notes(s, idx, statuses, unit_x: str = "MPa") -> str:
    lc = [i for i, st in zip(idx, statuses) if st == "lc"]
    mi = [i for i, st in zip(idx, statuses) if st == "missing"]
    nv = [i for i, st in zip(idx, statuses) if st == "never"]
    out = []
    if lc:
        out.append(f"limit cycle at {_xs(s, lc, unit_x)} (no settled response there): 'no' at those points")
    if nv:
        out.append(f"never reached at {_xs(s, nv, unit_x)}: 'no' there")
    if mi:
        out.append(f"no value at {_xs(s, mi, unit_x)} (failed run or nothing measured): left out, at most 'partly'")
    return "; ".join(out)


def _all_lc_note(s, idx, unit_x: str = "MPa") -> str:
    where = "" if not np.isfinite(s.x).all() else f" at every point it rests on ({_xs(s, idx, unit_x)})"
    return f"the run limit-cycles (no settled response){where}; the metric of a non-settling response is not judged"


# --------------------------------------------------------------------------- evaluator factories
def scalar_value(exp: str, name: str, scale: float = 1.0, rule: Rule = DEFAULT, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        v = float(c.scalar(exp, name)) * scale
        verdict, why = verdict_value(v, float(claim["published"]), rule)
        return Judgement(_fmt(v), verdict, _join(why, extra(c) if extra else ""), v)

    return ev


def value_at(
    exp: str, name: str, at: float, rule: Rule = DEFAULT, lc_policy: bool = True, extra: Callable | None = None
):
    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        idx = _points(s, at=at)
        v = float(s.y[idx[0]])
        note_x = extra(c) if extra else ""
        if lc_policy and s.lc[idx[0]]:
            return Judgement(LIMIT_CYCLE, "no", _join(_all_lc_note(s, idx), note_x), v)
        verdict, why = verdict_value(v, float(claim["published"]), rule)
        if not np.isfinite(v):
            return Judgement(_missing(s, idx, name), "no", _join("not measured", note_x), None)
        where = f"at {s.x[idx[0]]:g} MPa" if np.isfinite(s.x[idx[0]]) else ""
        return Judgement(_fmt(v), verdict, _join(where, why, note_x), v)

    return ev


def over_points(
    exp: str,
    name: str,
    where=None,
    rule: Rule = DEFAULT,
    divide: str | None = None,
    published: float | None = None,
    settled: bool = True,
    extra: Callable | None = None,
):
    """A value (or effect) claim over several operating points (of ``name``, or of ``name`` /
    ``divide`` pointwise): every point judged, then the points rule."""

    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        d = c.series(exp, divide) if divide is not None else None
        idx = list(_points(s, where))
        pub = float(claim["published"]) if published is None else published
        st = [_status(s, i, settled, d, never=_never(name)) for i in idx]
        vals = np.array([s.y[i] / d.y[i] if d is not None else s.y[i] for i in idx], float)
        per = [verdict_value(float(v), pub, rule)[0] if ok == "ok" else None for v, ok in zip(vals, st)]
        per = _judge_points(st, per)
        note_x = extra(c) if extra else ""
        if all(x == "lc" for x in st):
            return Judgement(LIMIT_CYCLE, "no", _join(_all_lc_note(s, idx), note_x), None)
        verdict, agg = verdict_points(per)
        good = [k for k, x in enumerate(st) if x == "ok"]
        if not good:
            return Judgement(
                _missing(s, idx, name)
                if d is None or _missing(s, idx, name) != NOT_MEASURED
                else _missing(d, idx, divide or ""),
                "no",
                _join(_point_notes(s, idx, st), note_x),
                None,
            )
        gv = vals[good]
        mean = float(np.mean(gv))
        lo, hi = _fmt(float(np.min(gv))), _fmt(float(np.max(gv)))
        sim = lo if lo == hi else f"{lo} to {hi}"
        _, why_mean = verdict_value(mean, pub, rule)
        each = (
            f"each: {_fmt_list(gv)} at {_xs(s, [idx[k] for k in good])}"
            if len(idx) > 1
            else (f"at {_xs(s, idx)}" if np.isfinite(s.x[idx[0]]) else "")
        )
        return Judgement(
            sim,
            verdict,
            _join(
                agg,
                each,
                f"mean {_fmt(mean)}: {why_mean}" if len(good) > 1 else why_mean,
                _point_notes(s, idx, st),
                note_x,
            ),
            mean,
        )

    return ev


def range_over(
    exp: str,
    names: Sequence[str],
    where=None,
    rule: Rule = DEFAULT,
    settled: bool = True,
    extra: Callable | None = None,
):
    def ev(c: Ctx, claim: dict) -> Judgement:
        low = float(claim["low"]) if claim.get("low") not in (None, "") else None
        high = float(claim["high"]) if claim.get("high") not in (None, "") else None
        per: list[str | None] = []
        vals, notes, sts, miss = [], [], [], []
        for n in names:
            s = c.series(exp, n)
            idx = list(_points(s, where))
            st = [_status(s, i, settled, never=_never(n)) for i in idx]
            sts += st
            for i, x in zip(idx, st):
                if x == "ok":
                    vals.append(float(s.y[i]))
                    per.append(_range_point(float(s.y[i]), low, high, rule))
                else:
                    per.append("no" if x in ("lc", "never") else None)
            miss.append(_missing(s, idx, n))
            pn = _point_notes(s, idx, st)
            if pn:
                notes.append((f"{n.split(':')[0]}: " if len(names) > 1 else "") + pn)
        note_x = extra(c) if extra else ""
        if not vals:
            sim = LIMIT_CYCLE if LIMIT_CYCLE in miss else miss[0] if miss else NOT_MEASURED
            why = _all_lc_note(s, idx) if all(x == "lc" for x in sts) else ""
            return Judgement(sim, "no", _join(why, *notes, note_x), None)
        verdict, agg = verdict_points(per)
        ny = per.count("yes")
        inside = f"{ny} of {len(per)} points inside" if len(per) > 1 else ("inside" if ny else "outside")
        lo_s, hi_s = _fmt(min(vals)), _fmt(max(vals))
        sim = lo_s if len(vals) == 1 or lo_s == hi_s else f"{lo_s} to {hi_s}"
        return Judgement(sim, verdict, _join(inside, agg if "without" in agg else "", *notes, note_x), None)

    return ev


def trend(exp: str, name: str, direction: str, where=None, settled: bool = True, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        idx = list(_points(s, where))
        st = [_status(s, i, settled, never=_never(name)) for i in idx]
        good = [i for i, x in zip(idx, st) if x == "ok"]
        note = _point_notes(s, idx, st)
        note_x = extra(c) if extra else ""
        if "lc" in st or "never" in st:
            return Judgement(
                LIMIT_CYCLE,
                "no",
                _join(
                    note, "a trend of a settled response's metric cannot hold where the response never settles", note_x
                ),
                None,
            )
        if len(good) < 4:
            return Judgement(
                "too few points",
                "no",
                _join(note, f"only {len(good)} point(s) with a value: a trend needs at least 4", note_x),
                None,
            )
        verdict, why, rho = verdict_trend(s.x[good], s.y[good], direction)
        _, p = spearman_exact(s.x[good], s.y[good], direction)
        verdict = _cap(verdict, "partly" if "missing" in st else None)
        return Judgement(
            f"rho = {rho:+.2f}, p = {p:.2g}",
            verdict,
            _join(why, f"values {_fmt_list(s.y[good])} at {_xs(s, good)}", note, note_x),
            rho,
        )

    return ev


# --------------------------------------------------------------------------- claim-specific evaluators
PS, CL, SV, BC, RS, IL, POC = (
    "pump-step",
    "constant-load-campaign",
    "servo-valve-step",
    "bypass-controller-comparison",
    "ripple-spectrum",
    "inertial-load-campaign",
    "proof-of-concept",
)


def _settle_note(c: Ctx) -> str:
    """How the campaign's settling time was measured (its [measure] keys)."""
    try:
        e = c.outcome(CL).experiment
    except Missing:
        return ""
    band, k, ds = (
        e.get("measure.settling_band"),
        e.get("measure.settling_ripple_factor"),
        e.get("measure.settling_despike"),
    )
    txt = f"settling: last exit from a band of {100 * band:g} % of the increment"
    if k:
        txt += f" or {k:g} RMS of the steady ripple, whichever is wider (the thesis reads 'steady state' past the ripple, Sections 5.2.1, 5.2.3)"
    if ds:
        txt += f"; single-sample spurts removed by a {1e3 * ds:g} ms running median first"
    return txt


def _qual(c_hold: Sequence[bool | None], statuses: Sequence[str]) -> tuple[str, int, int]:
    """(verdict, holds, judged) of a per-point test: a limit-cycling point does not hold, a point
    without a value is left out and caps the verdict at 'partly'."""
    holds = sum(1 for h, st in zip(c_hold, statuses) if st == "ok" and h)
    judged = sum(1 for st in statuses if st in ("ok", "lc"))
    v = verdict_fraction(holds, judged)
    return _cap(v, "partly" if "missing" in statuses else None), holds, judged


def _undershoot_small(c: Ctx, claim) -> Judgement:
    o, u = c.series(PS, "run:percent_overshoot"), c.series(PS, "run:undershoot_percent")
    idx = list(_points(o))
    st = [_status(o, i, True, u) for i in idx]
    hold = [bool(u.y[i] <= 0.5 * o.y[i]) if s_ == "ok" else None for i, s_ in zip(idx, st)]
    v, n_hold, n = _qual(hold, st)
    good = [i for i, s_ in zip(idx, st) if s_ == "ok"]
    zero = [i for i in good if u.y[i] < 0.5]
    return Judgement(
        f"{n_hold} of {n} points",
        v,
        _join(
            "test: undershoot <= half the overshoot at each pressure",
            f"undershoot {_fmt_list(u.y[i] for i in good)} % against overshoot {_fmt_list(o.y[i] for i in good)} %",
            f"zero (< 0.5 %) at {len(zero)} point(s)",
            _point_notes(o, idx, st),
        ),
    )


def _tracking(c: Ctx, claim) -> Judgement:
    s = c.series("pump-steady-ramp", "max_abs_error")
    vis = float(c.scalar("pump-steady-ramp", "visible_error_deg"))
    i = _points(s, at=3.45)[0]
    e = float(s.y[i])
    v = "no" if not np.isfinite(e) else "yes" if e <= vis else "partly" if e <= 2 * vis else "no"
    return Judgement(
        f"max error {_fmt(e)} deg",
        v,
        f"test: largest |angle - command| while ramping <= {vis:g} deg "
        f"(visible on a 0-20 deg plot above that; partly up to {2 * vis:g} deg)",
        e,
    )


def _valve_fail(c: Ctx, claim) -> Judgement:
    s = c.series(SV, "run:reached")
    idx = _points(s, where=lambda x: x < 2.0)
    fail = [i for i in idx if s.y[i] < 0.5]
    return Judgement(
        f"not reached at {len(fail)} of {len(idx)} points",
        verdict_fraction(len(fail), len(idx)),
        f"test: the flow never reaches 98 % of 15.1 l/min at the pressures below 2 MPa ({_xs(s, idx)})",
    )


def _valve_flat(c: Ctx, claim) -> Judgement:
    r, o = c.series(SV, "run:rise_time_ms"), c.series(SV, "run:percent_overshoot")
    i, j = _points(r, at=6.9)[0], _points(r, at=7.59)[0]
    st = [_status(r, k, True, o) for k in (i, j)]
    if st != ["ok", "ok"]:
        return Judgement(
            _missing(r, [i, j]), "no", _join(_point_notes(r, [i, j], st), "needs settled runs at 6.9 and 7.6 MPa")
        )
    dr = abs(r.y[j] - r.y[i]) / r.y[i]
    do = abs(o.y[j] - o.y[i])
    n = int(dr <= 0.10) + int(do <= 5.0)
    v = "yes" if n == 2 else "partly" if n == 1 else "no"
    return Judgement(
        f"rise {_fmt(r.y[i])} -> {_fmt(r.y[j])} ms, overshoot {_fmt(o.y[i])} -> {_fmt(o.y[j])} %",
        v,
        "test: from 6.9 to 7.6 MPa the rise time changes by <= 10 % and the overshoot by <= 5 points",
    )


def _bypass_kcr(which: str):
    def ev(c: Ctx, claim) -> Judgement:
        o = c.outcome(BC)
        key = f"{which}:simulate" if f"{which}:simulate" in o.scalars else f"{which}:linearize"
        if key not in o.scalars:
            raise Missing(
                "bypass critical gain not computed"
                + (" (hydrorig.tuning not available)" if o.scalars.get("tuning_available") is False else "")
            )
        v = float(o.scalars[key])
        verdict, why = verdict_value(v, float(claim["published"]))
        lin = o.scalars.get(f"{which}:linearize")
        return Judgement(
            _fmt(v),
            verdict,
            _join(
                f"{key.split(':')[1]}d at 4 MPa, 100 rad/s", why, f"linearised: {_fmt(lin)}" if lin is not None else ""
            ),
            v,
        )

    return ev


def _unstable_gains(c: Ctx) -> str:
    try:
        k = float(c.scalar(BC, "kcr:simulate"))
    except Missing:
        try:
            k = float(c.scalar(BC, "kcr:linearize"))
        except Missing:
            return ""
    if 0.013 > k:
        return (
            f"this set's bypass loop has K_cr = {k:.3g} V/(rad/s) against the corrected 0.021: Table 4.1's "
            f"K_p (0.0095-0.013) is {0.0105 / k:.2f}-{0.013 / k:.2f} x K_cr, so the P, PID and resettable loops oscillate"
        )
    return ""


def _pipid(c: Ctx, claim) -> Judgement:
    vals = [float(c.scalar(BC, f"{n}:overshoot_percent")) for n in ("pi", "pid")]
    verdict, why = verdict_range(vals, float(claim["low"]), float(claim["high"]))
    return Judgement(f"PI {_fmt(vals[0])}, PID {_fmt(vals[1])}", verdict, _join(why, _unstable_gains(c)))


def _best(c: Ctx, claim) -> Judgement:
    r = float(c.scalar(BC, "resettable-pid:overshoot_percent"))
    others = {n: float(c.scalar(BC, f"{n}:overshoot_percent")) for n in ("resettable-pi", "p")}
    n = sum(r <= v for v in others.values())
    v = "yes" if n == 2 else "partly" if n == 1 else "no"
    return Judgement(
        f"resettable PID {_fmt(r)} %; resettable PI {_fmt(others['resettable-pi'])} %; P {_fmt(others['p'])} %",
        v,
        _join("test: the resettable PID's overshoot is the lowest of the three", _unstable_gains(c)),
    )


def _poc_rise(c: Ctx, claim) -> Judgement:
    a, b = c.series(POC, "bypass:rise_time_ms"), c.series(POC, "no-bypass:rise_time_ms")
    d = float(a.y[0] - b.y[0])
    st = _status(a, 0, True, b)
    if st != "ok":
        return Judgement(
            _missing(a, [0]) if st == "lc" else NOT_MEASURED,
            "no",
            _join(_point_notes(a, [0], [st]), f"rise times {_fmt(a.y[0])} and {_fmt(b.y[0])} ms"),
            None,
        )
    v, why = verdict_same(d, SAME_RISE_MS)
    return Judgement(
        f"{_fmt(d)} ms",
        v,
        _join(
            f"test: |rise with bypass - without| in ms, the published 'equal within "
            f"1 ms'; {_fmt(a.y[0])} vs {_fmt(b.y[0])} ms",
            why,
        ),
        d,
    )


def _poc_os(c: Ctx, claim) -> Judgement:
    oa, ob = c.series(POC, "bypass:percent_overshoot"), c.series(POC, "no-bypass:percent_overshoot")
    da, db = c.series(POC, "bypass:overshoot_duration_ms"), c.series(POC, "no-bypass:overshoot_duration_ms")
    sim = f"overshoot {_fmt(oa.y[0])} vs {_fmt(ob.y[0])} %, lobe {_fmt(da.y[0])} vs {_fmt(db.y[0])} ms"
    st = _status(oa, 0, True, ob)
    if st != "ok":
        return Judgement(sim, "no", _point_notes(oa, [0], [st]))
    n = int(oa.y[0] < ob.y[0]) + int(da.y[0] < db.y[0])
    return Judgement(
        sim,
        "yes" if n == 2 else "partly" if n == 1 else "no",
        "test: with bypass the percent overshoot is lower and the first overshoot lobe shorter",
    )


def _same_rise(c: Ctx, claim) -> Judgement:
    a, b = c.series(CL, "bypass:rise_time_ms"), c.series(CL, "no-bypass:rise_time_ms")
    idx = list(_points(a))
    st = [_status(a, i, True, b) for i in idx]
    diffs = [float(a.y[i] - b.y[i]) for i in idx]
    per = _judge_points(st, [verdict_same(d, SAME_RISE_MS)[0] if s_ == "ok" else None for d, s_ in zip(diffs, st)])
    if all(s_ == "lc" for s_ in st):
        return Judgement(LIMIT_CYCLE, "no", _all_lc_note(a, idx))
    v, agg = verdict_points(per)
    good = [d for d, s_ in zip(diffs, st) if s_ == "ok"]
    n_same = sum(abs(d) <= SAME_RISE_MS for d in good)
    return Judgement(
        f"same at {n_same} of {len(idx)} points",
        v,
        _join(
            f"test: |rise with - without bypass| <= {SAME_RISE_MS:g} ms at each backpressure (partly within "
            f"{2 * SAME_RISE_MS:g} ms)",
            f"differences {_fmt_list(good)} ms" if good else "",
            agg,
            _point_notes(a, idx, st),
        ),
        max((abs(d) for d in good), default=None),
    )


def _lower_above(c: Ctx, claim) -> Judgement:
    a, b = c.series(CL, "bypass:steady_mean"), c.series(CL, "no-bypass:steady_mean")
    idx = list(_points(a, where=lambda x: x > 6.9))
    st = [_status(a, i, True, b) for i in idx]
    if all(s_ == "lc" for s_ in st):
        return Judgement(LIMIT_CYCLE, "no", _all_lc_note(a, idx))
    hold = [bool(a.y[i] < b.y[i]) if s_ == "ok" else None for i, s_ in zip(idx, st)]
    v, n_hold, n = _qual(hold, st)
    good = [i for i, s_ in zip(idx, st) if s_ == "ok"]
    return Judgement(
        f"lower at {n_hold} of {n} points",
        v,
        _join(
            "test: steady mean with bypass < without, above 6.9 MPa",
            f"with {_fmt_list(a.y[i] for i in good)}, without {_fmt_list(b.y[i] for i in good)} rad/s",
            _point_notes(a, idx, st),
        ),
    )


def _peak_freq(short: str):
    def ev(c: Ctx, claim) -> Judgement:
        s = c.series(RS, f"no-bypass:freq_{short}_Hz")
        idx = list(_points(s))
        pub = float(claim["published"])
        st = [_status(s, i, True) for i in idx]
        per = _judge_points(st, [verdict_value(float(s.y[i]), pub)[0] if x == "ok" else None for i, x in zip(idx, st)])
        good = [i for i, x in zip(idx, st) if x == "ok"]
        if not good:
            return Judgement(
                LIMIT_CYCLE if all(x == "lc" for x in st) else NO_PEAK,
                "no",
                _join(
                    _point_notes(s, idx, st),
                    "no spectral peak attributed to this source among the strongest peaks at any "
                    "backpressure (no-bypass runs)",
                ),
            )
        v, agg = verdict_points(per)
        lo, hi = _fmt(float(np.min(s.y[good]))), _fmt(float(np.max(s.y[good])))
        return Judgement(
            lo if lo == hi else f"{lo} to {hi}",
            v,
            _join(
                f"the peak attributed to this source at each backpressure (no-bypass runs): {_fmt_list(s.y[good])} Hz",
                agg,
                verdict_value(float(np.median(s.y[good])), pub)[1] + " (median)",
                _point_notes(s, idx, st),
            ),
            float(np.median(s.y[good])),
        )

    return ev


def _psd_trend(c: Ctx, claim) -> Judgement:
    n_yes, n_part, texts, miss = 0, 0, [], False
    for src in SOURCES:
        s = c.series(RS, f"no-bypass:psd_{SHORT[src]}_dB")
        idx = list(_points(s))
        st = [_status(s, i, True) for i in idx]
        good = [i for i, x in zip(idx, st) if x == "ok"]
        miss |= "missing" in st
        if "lc" in st:
            texts.append(f"{src}: limit cycle at {_xs(s, [i for i, x in zip(idx, st) if x == 'lc'])}")
            continue
        if len(good) < 4:
            texts.append(f"{src}: only {len(good)} point(s)")
            continue
        rho, p = spearman_exact(s.x[good], s.y[good], "increasing")
        n_yes += int(p < 0.05)
        n_part += int(p < 0.2)
        texts.append(f"{src} rho {rho:+.2f}, p {p:.2g}")
    v = "yes" if n_yes >= 4 else "partly" if n_part >= 4 else "no"
    v = _cap(v, "partly" if miss else None)
    return Judgement(
        f"{n_yes} of 6 increasing (p < 0.05)",
        v,
        _join(
            "test: the PSD at each source frequency against backpressure, Spearman rho with its exact one-sided p-value; "
            "'most' = at least 4 of 6: yes with p < 0.05, partly with p < 0.2",
            "; ".join(texts),
        ),
    )


def _psd_bypass(c: Ctx, claim) -> Judgement:
    a0 = c.series(RS, "bypass:psd_pump_dB")
    idx = _points(a0)
    larger, judged, bad = 0, 0, []
    for i in idx:
        sa = [c.series(RS, f"bypass:psd_{SHORT[s]}_dB") for s in SOURCES]
        sb = [c.series(RS, f"no-bypass:psd_{SHORT[s]}_dB") for s in SOURCES]
        judged += 1
        if sa[0].lc[i] or sb[0].lc[i]:
            bad.append(i)
            continue
        n = sum(1 for x, y in zip(sa, sb) if np.isfinite(x.y[i]) and np.isfinite(y.y[i]) and x.y[i] > y.y[i])
        larger += int(n >= 4)
    if len(bad) == judged:
        return Judgement(LIMIT_CYCLE, "no", f"the runs limit-cycle at every backpressure ({_xs(a0, bad)})")
    v = "yes" if larger > judged / 2 else "partly" if larger > 0 else "no"
    return Judgement(
        f"larger at {larger} of {judged} backpressures",
        v,
        _join(
            "test: at a backpressure the PSD with bypass is larger at >= 4 of the 6 source frequencies; 'most pressures' = more "
            "than half",
            f"limit cycle with or without bypass (counted as not larger): {_xs(a0, bad)}" if bad else "",
        ),
    )


def _il_lc(c: Ctx, claim) -> Judgement:
    s = c.series(IL, "original-no-bypass:limit_cycle")
    f = c.series(IL, "original-no-bypass:lc_frequency_Hz")
    i = _points(s, at=3.45)[0]
    lc = bool(s.y[i] > 0)
    return Judgement(
        f"limit cycle at {_fmt(f.y[i])} Hz" if lc else "settles",
        "yes" if lc else "no",
        "test: the motor speed oscillates (limit cycle) after the step",
    )


def _il_by(c: Ctx, claim) -> Judgement:
    s = c.series(IL, "original-bypass:limit_cycle")
    st = c.series(IL, "original-bypass:settling_time_ms")
    us = c.series(IL, "original-bypass:undershoot_percent")
    f = c.series(IL, "original-bypass:lc_frequency_Hz")
    i = _points(s, at=3.45)[0]
    if s.y[i] > 0:
        return Judgement(
            f"limit cycle at {_fmt(f.y[i])} Hz", "no", "test: with the bypass the motor speed settles (no limit cycle)"
        )
    return Judgement(
        f"settles in {_fmt(st.y[i])} ms, undershoot {_fmt(us.y[i])} %",
        "yes",
        "test: with the bypass the motor speed settles (no limit cycle)",
    )


def _il_mode(name: str, which: str):
    def ev(c: Ctx, claim) -> Judgement:
        s = c.series(IL, name)
        k = c.series(IL, "probe:kcr")
        every = c.series(IL, "probe:cycles_at_every_gain")
        i = _points(s, at=3.45)[0]
        v = float(s.y[i])
        if not np.isfinite(v):
            return Judgement(
                "no mode found",
                "no",
                f"no {which} found in the PSD at the probe's critical gain ({_fmt(k.y[i])} V/deg)",
            )
        verdict, why = verdict_value(v, float(claim["published"]))
        return Judgement(
            _fmt(v),
            verdict,
            _join(
                why,
                f"probe critical gain {_fmt(k.y[i])} V/deg",
                "the first gain tried already cycles" if every.y[i] > 0 else "",
            ),
            v,
        )

    return ev


def _il_design(name: str, expect_lc: bool):
    def ev(c: Ctx, claim) -> Judgement:
        s = c.series(IL, f"{name}:limit_cycle")
        f = c.series(IL, f"{name}:lc_frequency_Hz")
        i = _points(s, at=3.45)[0]
        if not np.isfinite(s.y[i]):
            return Judgement("not designed", "no", "the probe found no such mode, so no controller was designed on it")
        lc = s.y[i] > 0
        if expect_lc:
            if not lc:
                return Judgement("settles", "no", "test: the 30-Hz design oscillates near 11 Hz")
            fr = float(f.y[i])
            v = "yes" if np.isfinite(fr) and abs(fr - 11.0) <= 0.25 * 11.0 else "partly"
            return Judgement(
                f"limit cycle at {_fmt(fr)} Hz",
                v,
                "test: a limit cycle within 25 % of 11 Hz (partly: at another frequency)",
            )
        return (
            Judgement("settles", "yes", "test: the motor speed settles (no limit cycle)")
            if not lc
            else Judgement(
                f"limit cycle at {_fmt(float(f.y[i]))} Hz", "no", "test: the motor speed settles (no limit cycle)"
            )
        )

    return ev


def _il_settle(c: Ctx, claim) -> Judgement:
    s = c.series(IL, "design-motor-mode:settling_time_ms")
    lc = c.series(IL, "design-motor-mode:limit_cycle")
    i = _points(s, at=3.45)[0]
    if not np.isfinite(lc.y[i]):
        return Judgement("not designed", "no", "no redesigned (11 Hz-mode) controller: the probe found no such mode")
    if lc.y[i] > 0:
        return Judgement(LIMIT_CYCLE, "no", "the redesigned controller limit-cycles: no settling time")
    v = float(s.y[i])
    verdict, why = verdict_value(v, float(claim["published"]))
    return Judgement(
        _fmt(v), verdict, _join("the redesigned (motor-mode) controller without bypass at 3.45 MPa, 5 % band", why), v
    )


def _il_high(c: Ctx, claim) -> Judgement:
    o = c.outcome(IL)
    hi = [i for i, v in enumerate(o.series["probe:kcr"].x) if v > 12.0]
    if not hi:
        raise Missing("no backpressure above 12 MPa in the inertial campaign")
    i = hi[0]
    name = "design-motor-mode" if np.isfinite(o.series["design-motor-mode:limit_cycle"].y[i]) else "design-swash-mode"
    lc = o.series[f"{name}:limit_cycle"].y[i]
    st = o.series[f"{name}:settling_time_ms"].y[i]
    if not np.isfinite(lc):
        return Judgement("not designed", "no", "no redesigned controller at this pressure (no mode found)")
    lim = 1000.0 * float(o.experiment.get("inertial.acceptable_settling") or 1.0)
    bad = lc > 0 or not np.isfinite(st) or st > lim
    what = "limit cycle" if lc > 0 else f"settles in {_fmt(st)} ms"
    return Judgement(
        what,
        "yes" if bad else "no",
        f"test at {o.series['probe:kcr'].x[i]:g} MPa with the {name} redesign: not "
        f"acceptable = a limit cycle or no settling within {lim:g} ms",
    )


def _schedule_note(c: Ctx) -> str:
    try:
        s = c.series("critical-gain-sweep", "zn:kp")
    except Missing:
        return ""
    return (
        f"the Eq 3.2-3.4 fit through this set's own Ziegler-Nichols designs at {_xs(s, range(s.x.size))} "
        "(Table 3.3's pressures), as the thesis fitted its Table 3.3; the published coefficients are the thesis's fit "
        "of its own designs, which the fitting code gives back from Table 3.3 (a test of the code, not a result)"
    )


def _sim_kcr_note(at: float, what: str = "kcr"):
    def f(c: Ctx) -> str:
        try:
            s = c.series("critical-gain-sweep", f"simulate:{what}")
        except Missing:
            return ""
        i = s.at(at)
        return f"simulated rig (friction on): {_fmt(s.y[i])}" if i is not None else ""

    return f


def _eff_note(c: Ctx) -> str:
    try:
        s = c.series(CL, "ripple_check:steady_efficiency")
        s0 = c.series(CL, "ripple_check:steady_efficiency_no_ripple")
    except Missing:
        return ""
    return (
        f"ripple check (pump as a steady flow source, settled bypass loop): steady efficiency "
        f"{_fmt(s.y[0])} % at {s.x[0]:g} MPa to {_fmt(s.y[-1])} % at {s.x[-1]:g} MPa with the ripple sources on, "
        f"{_fmt(float(np.nanmin(s0.y)))}-{_fmt(float(np.nanmax(s0.y)))} % with them off"
    )


def _build() -> dict[str, Callable]:
    E = {}
    mc = "model-constants"
    for cid, key in (
        ("B6-num", "b6.num"),
        ("B6-s1", "b6.s1"),
        ("B6-s0", "b6.s0"),
        ("B6-wn", "b6.wn"),
        ("B6-zeta", "b6.zeta"),
        ("C-Dp", "pump.max_displacement"),
    ):
        E[cid] = scalar_value(mc, key)
    cg = "critical-gain-sweep"
    P9 = (0.0, 1.73, 3.45, 5.18, 6.9, 8.63, 10.35, 12.08, 13.8)
    for k, p in enumerate(P9):
        E[f"T31-k{k}"] = value_at(cg, "kcr", p, lc_policy=False, extra=_sim_kcr_note(p))
        E[f"T31-f{k}"] = value_at(cg, "freq", p, lc_policy=False, extra=_sim_kcr_note(p, "freq"))
    for k in (0, 2, 4, 6, 8):
        E[f"T32-te{k}"] = value_at(cg, "te:identified", P9[k], lc_policy=False)
    for k, p in ((0, 0.0), (2, 6.9), (4, 13.8)):
        for g in ("kp", "ki", "kd"):
            E[f"T33-{g}{k}"] = value_at(cg, f"zn:{g}", p, lc_policy=False)
    for cid, key in (("E32-a", "kp_a"), ("E32-b", "kp_b"), ("E33-a", "ki_a"), ("E33-b", "ki_b")):
        E[cid] = scalar_value(cg, f"schedule_model.{key}", extra=_schedule_note)
    E["F38-range"] = range_over(PS, ["run:rise_time_ms"])
    E["F38-hiP"] = over_points(PS, "run:rise_time_ms", where=lambda x: x > 6.95)
    E["F37-6.9"] = value_at(PS, "run:rise_time_ms", 6.9)
    E["F38-trend"] = trend(PS, "run:rise_time_ms", "decreasing", where=lambda x: x <= 6.95)
    E["F39-range"] = range_over(PS, ["run:percent_overshoot"])
    E["F39-trend"] = trend(PS, "run:percent_overshoot", "increasing")
    E["F39-under"] = _undershoot_small
    E["F36-track"] = _tracking
    E["F43-fail"] = _valve_fail
    E["F43-3.45"] = value_at(SV, "run:rise_time_ms", 3.45)
    E["F43-hi"] = over_points(SV, "run:rise_time_ms", where=lambda x: x > 6.0)
    E["F43-flat"] = _valve_flat
    E["T41-kcr"] = _bypass_kcr("kcr")
    E["T41-pcr"] = _bypass_kcr("pcr")
    E["F46-none-os"] = scalar_value(BC, "none:overshoot_percent")
    E["F46-none-us"] = scalar_value(BC, "none:undershoot_percent")
    E["F46-P"] = scalar_value(BC, "p:overshoot_percent", extra=_unstable_gains)
    E["F46-PIPID"] = _pipid
    E["F48-delay"] = scalar_value(
        BC,
        "pi:t_valve_open_s",
        extra=lambda c: (
            f"the speed first exceeds 100 rad/s (after the dip) at {_fmt(float(c.scalar(BC, 'pi:t_first_above_s')))} s; "
            f"opening delay {_fmt(float(c.scalar(BC, 'pi:opening_delay_s')))} s (the thesis's own times give about 0.036 s: docs/conventions.md, errata)"
        ),
    )
    E["F410-best"] = _best
    E["F411-rise"] = _poc_rise
    E["F411-os"] = _poc_os
    E["F52-rise"] = value_at(CL, "no-bypass:rise_time_ms", 5.19)
    E["F55-range"] = range_over(CL, ["no-bypass:rise_time_ms"])
    E["F55-trend"] = trend(CL, "no-bypass:rise_time_ms", "decreasing")
    E["F55-same"] = _same_rise
    E["F54-none"] = range_over(CL, ["no-bypass:percent_overshoot"])
    E["F54-half"] = over_points(CL, "bypass:percent_overshoot", divide="no-bypass:percent_overshoot", rule=RATIO)
    E["F53-trend"] = trend(CL, "no-bypass:percent_overshoot", "increasing")
    E["F54-settle"] = over_points(CL, "no-bypass:settling_time_ms", extra=_settle_note)
    E["F57-ss"] = range_over(
        CL, ["no-bypass:steady_mean", "bypass:steady_mean"], where=lambda x: x < 6.9, rule=STEADY_SPEED
    )
    E["F57-hi"] = _lower_above
    E["F56-ratio"] = over_points(CL, "bypass:rms_ripple", divide="no-bypass:rms_ripple", rule=RATIO)
    E["F56-trend"] = trend(CL, "no-bypass:rms_ripple", "increasing")
    E["F58-tr"] = over_points(CL, "efficiency:pointwise:transient", rule=EFFICIENCY, published=96.0, extra=_eff_note)
    E["F58-ss-lo"] = value_at(CL, "efficiency:pointwise:steady", 0.0, rule=EFFICIENCY, extra=_eff_note)
    E["F58-ss-mid"] = value_at(CL, "efficiency:pointwise:steady", 8.65, rule=EFFICIENCY, extra=_eff_note)
    E["F58-ss-hi"] = value_at(CL, "efficiency:pointwise:steady", 12.11, rule=EFFICIENCY, extra=_eff_note)
    E["F58-all"] = over_points(
        CL, "efficiency:pointwise:whole", where=lambda x: x < 6.9, rule=EFFICIENCY, extra=_eff_note
    )
    for cid, short in (
        ("F59-f1", "motor"),
        ("F59-f2", "pump"),
        ("F59-f3", "motor2"),
        ("F59-f4", "motor4"),
        ("F59-f5", "piston"),
        ("F59-f6", "commutator"),
    ):
        E[cid] = _peak_freq(short)
    E["F510-pump"] = range_over(RS, ["no-bypass:freq_pump_Hz"])
    E["F510-trend"] = _psd_trend
    E["F510-bypass"] = _psd_bypass
    E["F511-lc"] = _il_lc
    E["F511-by"] = _il_by
    E["F512-swash"] = _il_mode("probe:swash_mode_Hz", "swashplate mode")
    E["F512-motor"] = _il_mode("probe:motor_mode_Hz", "lower motor-speed mode")
    E["F512-30"] = _il_design("design-swash-mode", True)
    E["F512-11"] = _il_design("design-motor-mode", False)
    E["F513-settle"] = _il_settle
    E["F513-12"] = _il_high
    return E


#: claim_id -> evaluator(ctx, claim) -> Judgement
EVALUATORS: dict[str, Callable] = _build()


# --------------------------------------------------------------------------- what pins a value
_INPUT_SPEEDS = (
    "modelled input: the source frequencies follow the shaft speeds (pump.speed, constant; the motor at "
    "its 100 rad/s command)"
)
_BYPASS_SHUT = (
    "limit: the one-sided bypass is shut while the speed is below its set point (its command is clipped "
    "at closed), so the rise is the same with and without it by construction"
)
#: values pinned whatever the set: claim id -> label
PINNED: dict[str, str] = {
    "F46-none-os": "modelled input: the prescribed pump flow (102 - 10 sin(2 pi 5 Hz t)) rad/s of motor speed gives "
    "112 rad/s at its crest (docs/conventions.md, bypass input)",
    "F46-none-us": "modelled input: the prescribed pump flow (102 - 10 sin(2 pi 5 Hz t)) rad/s of motor speed gives "
    "92 rad/s at its trough (docs/conventions.md, bypass input)",
    "F43-fail": "modelled input: the servo valve's pilot stage (servo_valve.pilot_min_pressure, pilot_full_pressure) is "
    "a modelling choice made after Figure 4.3 to reproduce the failure below about 2 MPa",
    "F510-pump": "modelled input: the pump's shaft speed is the parameter pump.speed (no slip of the AC motor under load)",
    **{f"F59-f{k}": _INPUT_SPEEDS for k in range(1, 7)},
    "F411-rise": _BYPASS_SHUT,
    "F55-same": _BYPASS_SHUT,
}

#: the runs whose swashplate contact with a stop pins an overshoot claim: experiment -> stop-fraction series
_STOP_SERIES = {
    PS: ("run:stop_fraction",),
    CL: ("no-bypass:stop_fraction", "bypass:stop_fraction"),
    POC: ("no-bypass:stop_fraction", "bypass:stop_fraction"),
    IL: ("original-no-bypass:stop_fraction", "original-bypass:stop_fraction"),
}


def _stop_pin(c: Ctx, claim: dict) -> str:
    """'hard stop: ...' where the runs an overshoot claim rests on put the swashplate on a stop."""
    if "overshoot" not in claim.get("quantity", "") or claim.get("experiment") not in _STOP_SERIES:
        return ""
    exp = claim["experiment"]
    at = _single_point(claim)
    hits, worst = [], 0.0
    for name in _STOP_SERIES[exp]:
        s = c.maybe(exp, name)
        if s is None:
            continue
        pr = s.per_repeat if s.per_repeat is not None else s.y[:, None]
        for i in range(s.x.size):
            if at is not None and (not np.isfinite(s.x[i]) or abs(s.x[i] - at) > 0.1):
                continue
            f = np.asarray(pr[i], float)
            if np.any(np.nan_to_num(f) > 0):
                hits.append(s.x[i])
                worst = max(worst, float(np.nanmax(f)))
    if not hits and exp == PS:  # older outcomes: the peak at the 20 deg stop
        s = c.maybe(PS, "run:peak")
        if s is not None and np.nanmax(s.y) >= 19.9:
            hits = [x for x, y in zip(s.x, s.y) if y >= 19.9]
    if not hits:
        return ""
    pts = sorted({float(x) for x in hits if np.isfinite(x)})
    where = f" at {', '.join(f'{x:g}' for x in pts)} MPa" if pts else ""
    return (
        f"hard stop: the swashplate reaches its stop{where}"
        + (f" (up to {100 * worst:.2g} % of the time after the step)" if worst else "")
        + ", which caps the overshoot"
    )


# --------------------------------------------------------------------------- the basis for a set
#: claims met by construction whatever the set, beyond the claims file's derived rows
BY_CONSTRUCTION: dict[str, str] = {
    "F43-fail": "met by construction: the servo valve's pilot-stage model (components/servo_valve.py) is a modelling "
    "choice made to reproduce the failure below about 2 MPa",
}
_DERIVED_MARK = re.compile(r"(?i)\b(chosen so|sized so|calibrated:|recalibrated|set by hand)")
_CHOICE_MARK = re.compile(r"(?i)\b(chosen so|sized so|calibrat|set by hand|why:)")
_TARGETS_REF = re.compile(r"hydrorig calibrate \(([^,()\s]+\.toml)")


def _ref_base(ref: str) -> str:
    m = re.match(r"\s*(Figure|Table|Eq|Section)\s+([A-Z]?\d+(?:\.\d+)?)", ref)
    return f"{m.group(1)} {m.group(2)}" if m else ""


def _names_value(text: str, value: float, unit: str) -> bool:
    pat = r"(?<![\w.])(\d+(?:\.\d+)?(?:e[-+]?\d+)?)\s*" + re.escape(unit) + r"(?![\w/^])"
    return any(math.isclose(float(m.group(1)), value, rel_tol=1e-6) for m in re.finditer(pat, text))


def _chosen_for(pset, claims: Sequence[dict]) -> dict[str, list[tuple[str, bool]]]:
    """claim id -> [(parameter key, derived?)] for every parameter whose source says it was chosen,
    sized or calibrated to give the claim's published value (the source names the claim's
    figure or table and the value with its unit); ``derived`` for a choice or a calibration on
    that one number, not for a fit by hydrorig calibrate (those claims are fitted)."""
    out: dict[str, list[tuple[str, bool]]] = {}
    if pset is None:
        return out
    for key, src in pset.sources.items():
        if not src or not _CHOICE_MARK.search(src):
            continue
        for c in claims:
            if c.get("kind") != "value" or c.get("unit") in ("", "-"):
                continue
            try:
                val = float(c["published"])
            except ValueError:
                continue
            ref = _ref_base(c.get("thesis_ref", ""))
            if ref and re.search(re.escape(ref) + r"(?![\d.])", src) and _names_value(src, val, c["unit"]):
                derived = bool(_DERIVED_MARK.search(src)) and "hydrorig calibrate" not in src
                out.setdefault(c["claim_id"], []).append((key, derived))
    return out


def _single_point(claim: dict) -> float | None:
    """The claim's one operating point in MPa ('5.18 MPa', 'flywheel 3.45 MPa'), or None."""
    m = re.match(r"^\s*(?:flywheel\s+)?([0-9.]+)\s*MPa\s*$", claim.get("condition", ""))
    return float(m.group(1)) if m else None


def targets_of(pset) -> list[dict]:
    """The calibration targets files a set is the output of: ``{"path", "spec", "used", "why"}``.
    A file counts when the set's sources name it and every free parameter of the file still has
    the value the calibration gave it (its source names the file): a set that changes a fitted
    parameter is no longer the calibration's output, so nothing is fitted for it."""
    if pset is None:
        return []
    names = sorted({m.group(1) for src in pset.sources.values() for m in _TARGETS_REF.finditer(src or "")})
    out = []
    for name in names:
        path = find_targets(name, pset)
        if path is None:
            out.append({"path": name, "spec": None, "used": False, "why": f"targets file {name} not found"})
            continue
        spec = load_targets(path)
        changed = [f.key for f in spec.free if f"({name}" not in pset.sources.get(f.key, "")]
        out.append(
            {
                "path": str(path),
                "name": name,
                "spec": spec,
                "used": not changed,
                "why": ""
                if not changed
                else f"{', '.join(changed)} changed since the calibration with {name}: nothing of it counts as fitted",
            }
        )
    return out


def _fit_points(spec, exp_name: str) -> list[float] | None:
    """The operating points (MPa) at which the calibration ran ``exp_name``; None: no points."""
    pts = (spec.experiments.get(exp_name) or {}).get("points")
    if pts is not None:
        return [to_si(p, "Pa") / 1e6 if isinstance(p, str) else float(p) / 1e6 for p in pts]
    try:
        e = load_experiment(exp_name)
    except Exception:  # an experiment that is not shipped: no points to bound the claim
        return None
    return [p / 1e6 for p in e.points] if e.points and e.points_key else None


def claim_bases(pset, claims: Sequence[dict] | None = None) -> dict[str, tuple[str, str]]:
    """claim id -> (basis, reason) for a parameter set: 'derived', 'fitted' or 'predicted'
    (module docstring).  ``pset`` None: the claims file's basis (derived / predicted) and the
    claims met by construction whatever the set."""
    claims = list(claims if claims is not None else load_claims())
    chosen = _chosen_for(pset, claims)
    files = targets_of(pset)
    out: dict[str, tuple[str, str]] = {}
    for c in claims:
        cid = c["claim_id"]
        if c.get("basis") == "derived":
            out[cid] = (
                "derived",
                "an input, a calibration point or arithmetic of published values (the claims file's basis)",
            )
            continue
        if cid in BY_CONSTRUCTION:
            out[cid] = ("derived", BY_CONSTRUCTION[cid])
            continue
        ch = [k for k, d in chosen.get(cid, []) if d]
        if ch:
            out[cid] = (
                "derived",
                f"met by construction for this set: {', '.join(ch)} was chosen or calibrated to give "
                "it (its source names this result)",
            )
            continue
        why = ""
        for f in files:
            spec = f["spec"]
            if spec is None or not f["used"]:
                why = why or f["why"]
                continue
            if (
                c.get("basis") not in spec.basis
                or not any(fnmatch.fnmatchcase(cid, p) for p in spec.claims)
                or any(fnmatch.fnmatchcase(cid, p) for p in spec.exclude)
                or any(fnmatch.fnmatchcase(cid, p) for p in spec.holdout_claims)
            ):
                continue
            pts = _fit_points(spec, c.get("experiment", ""))
            x = _single_point(c)
            if x is None or not pts:
                out[cid] = ("fitted", f"a calibration target of {f['name']}")
                break
            lo, hi = min(pts), max(pts)
            if lo - 0.15 <= x <= hi + 0.15:
                at = any(abs(x - p) <= 0.15 for p in pts)
                out[cid] = (
                    "fitted",
                    f"a calibration target of {f['name']}"
                    + (
                        ""
                        if at
                        else f": {x:g} MPa lies between fitted pressures ({', '.join(f'{p:g}' for p in pts)} MPa), "
                        "interpolation"
                    ),
                )
                break
            why = (
                f"a target of {f['name']}, but {x:g} MPa lies outside the pressures it was fitted at "
                f"({lo:g}-{hi:g} MPa): extrapolation"
            )
        if cid not in out:
            out[cid] = (
                "predicted",
                why
                or (
                    "no calibration targets file: a prediction of the model"
                    if not files
                    else "not a calibration target of this set"
                ),
            )
    return out


def basis_counts(rows: Sequence[dict], params: str | None = None) -> dict[str, dict[str, int]]:
    """basis -> verdict -> count (rows of one set, or of ``params``)."""
    out = {b: {v: 0 for v in VERDICTS} for b in BASES}
    for r in rows:
        if params is not None and r.get("params") != params:
            continue
        b = r.get("set_basis") or ("derived" if r.get("basis") == "derived" else "predicted")
        out[b][r["verdict"]] += 1
    return out


# --------------------------------------------------------------------------- the claims of one set
def evaluate_claims(
    outcomes: Mapping[str, Any],
    params: str,
    claims: list[dict] | None = None,
    failures: Mapping[str, str] | None = None,
    pset=None,
) -> list[dict]:
    """One row per claim (the CLAIM_COLUMNS) for the ``outcomes`` (experiment name -> outcome) of
    the parameter set named ``params``; ``claims``: the claims to judge (default the claims
    file's); ``failures``: experiment name -> error of the experiments that failed; ``pset`` (the
    :class:`~hydrorig.params.ParameterSet`) gives each claim's basis for that set and the values
    its parameters were chosen to give (without it: the claims file's basis)."""
    claims = claims if claims is not None else load_claims()
    c = Ctx(outcomes, failures)
    bases = claim_bases(pset, claims)
    chosen = _chosen_for(pset, claims)
    rows = []
    for cl in claims:
        ev = EVALUATORS.get(cl["claim_id"])
        try:
            if ev is None:
                raise Missing("no evaluator for this claim")
            j = ev(c, cl)
        except Missing as exc:
            j = Judgement(NOT_MEASURED, "no", f"not measured: {exc}")
        except (KeyError, IndexError, ValueError, TypeError, ZeroDivisionError) as exc:
            j = Judgement("not evaluated", "no", f"could not be evaluated: {type(exc).__name__}: {exc}")
        if j.verdict not in VERDICTS:  # pragma: no cover - defensive
            j = Judgement(j.simulated, "no", j.note)
        pins = [j.pinned, PINNED.get(cl["claim_id"], "")]
        try:
            pins.append(_stop_pin(c, cl))
        except Missing:
            pass
        for key, _ in chosen.get(cl["claim_id"], []):
            kind = "limit" if "limit" in key else "modelled input"
            pins.append(f"{kind}: {key} was chosen or fitted to give this value (its source names it)")
        sc = SCATTER.get(cl["claim_id"])
        note = j.note if sc is None or sc[0] is not None else _join(j.note, sc[1])
        basis, why = bases.get(cl["claim_id"], ("predicted", ""))
        rows.append(
            {
                "claim_id": cl["claim_id"],
                "thesis_ref": cl["thesis_ref"],
                "quantity": cl["quantity"],
                "kind": cl["kind"],
                "basis": cl["basis"],
                "set_basis": basis,
                "basis_reason": why,
                "published": cl["published"],
                "low": cl.get("low", ""),
                "high": cl.get("high", ""),
                "simulated": j.simulated,
                "unit": cl["unit"],
                "params": params,
                "verdict": j.verdict,
                "pinned": "; ".join(p for p in dict.fromkeys(pins) if p),
                "note": note,
                "_experiment": cl.get("experiment", ""),
                "_condition": cl.get("condition", ""),
                "_value": j.value,
            }
        )
    return rows


# --------------------------------------------------------------------------- observations
#: the swashplate angle transducer's published scatter: +/- 0.02 V at 0.125 V/deg (Appendix A)
RVIT_SCATTER_DEG = 0.02 / 0.125
#: the thesis's maximum pump flow, 19 l/min (5 GPM; Sections 2.3.3, 4.2.1), and the tolerance of the test
PUMP_MAX_LPM, PUMP_MAX_TOL = 19.0, 0.05
STOP_LIMIT = 0.01


def _obs_undershoot(c: Ctx):
    os_b, os_n = c.series(CL, "bypass:percent_overshoot"), c.series(CL, "no-bypass:percent_overshoot")
    us_b, us_n = c.series(CL, "bypass:undershoot_percent"), c.series(CL, "no-bypass:undershoot_percent")
    i = _points(os_b, at=5.19)[0]
    val = (
        f"undershoot {_fmt(us_n.y[i])} % without, {_fmt(us_b.y[i])} % with the bypass; overshoot {_fmt(os_n.y[i])} % "
        f"without, {_fmt(os_b.y[i])} % with"
    )
    if os_b.lc[i] or os_n.lc[i]:
        return val, "no", "the run limit-cycles at 5.19 MPa: no settled response"
    vals = [us_b.y[i], us_n.y[i], os_b.y[i], os_n.y[i]]
    if not all(np.isfinite(vals)) or os_n.y[i] <= 0:
        return val, "no", "not measured"
    r_os = 1.0 - os_b.y[i] / os_n.y[i]
    r_us = 1.0 - us_b.y[i] / us_n.y[i] if us_n.y[i] > 0.5 else 0.0
    holds = r_us < r_os
    return (
        val,
        "yes" if holds else "no",
        (f"the bypass removes {100 * r_os:.0f} % of the overshoot and {100 * r_us:.0f} % of the undershoot"),
    )


def _obs_chatter(c: Ctx):
    out, ok, n = [], 0, 0
    for name, what in (("original-no-bypass", "without"), ("original-bypass", "with")):
        s = c.series(IL, f"{name}:swash_rms_deg")
        i = _points(s, at=0.0)[0]
        v = float(s.y[i])
        out.append(f"{_fmt(v)} deg {what} the bypass")
        n += 1
        ok += int(np.isfinite(v) and v <= RVIT_SCATTER_DEG)
    return (
        ", ".join(out),
        verdict_fraction(ok, n),
        (
            f"test: RMS <= {RVIT_SCATTER_DEG:g} deg (the angle transducer's "
            "+/- 0.02 V scatter: chatter below it would not show on the rig)"
        ),
    )


def _obs_stops(c: Ctx):
    parts, bad, total = [], 0, 0
    ch5 = {CL: ("no-bypass", "bypass"), RS: ("no-bypass", "bypass"), IL: ("original-no-bypass", "original-bypass")}
    for exp, variants in ((PS, ("run",)), (POC, ("no-bypass", "bypass")), *ch5.items()):
        n_runs, touch, worst, over = 0, 0, 0.0, 0
        for v in variants:
            s = c.maybe(exp, f"{v}:stop_fraction")
            if s is None:
                continue
            pr = np.asarray(s.per_repeat if s.per_repeat is not None else s.y[:, None], float)
            f = pr[np.isfinite(pr)]
            n_runs += f.size
            touch += int(np.sum(f > 0))
            over += int(np.sum(f > STOP_LIMIT))
            worst = max(worst, float(f.max()) if f.size else 0.0)
        if not n_runs:
            continue
        parts.append(f"{exp}: {touch} of {n_runs} runs touch a stop (at most {100 * worst:.2g} % of the time)")
        if exp in ch5:
            total += n_runs
            bad += over
    if not total:
        return "; ".join(parts) or NOT_MEASURED, "no", "not measured: no Chapter 5 campaign ran"
    v = "yes" if bad == 0 else "partly" if bad < 0.5 * total else "no"
    return (
        "; ".join(parts),
        v,
        (
            f"test: no run of the Chapter 5 campaigns (constant load, spectrum, flywheel with the "
            f"original controller) at a stop more than {100 * STOP_LIMIT:g} % of the time after "
            f"its step ({bad} of {total} are)"
        ),
    )


def _obs_pump_flow(c: Ctx):
    q = c.series(SV, "run:pump_flow_max_lpm")
    d = c.series(SV, "run:pump_delivered_max_lpm")
    ok = np.isfinite(d.y)
    if not ok.any():
        return NOT_MEASURED, "no", "not measured"
    lo, hi = float(np.min(d.y[ok])), float(np.max(d.y[ok]))
    holds = [abs(v - PUMP_MAX_LPM) <= PUMP_MAX_TOL * PUMP_MAX_LPM for v in d.y[ok]]
    return (
        f"ideal {_fmt(float(np.nanmax(q.y)))} l/min; delivered (less leakage) {_fmt(lo)} to {_fmt(hi)} l/min over "
        f"{_xs(d, np.nonzero(ok)[0])}",
        verdict_fraction(sum(holds), len(holds)),
        f"test: the delivered maximum within {100 * PUMP_MAX_TOL:g} % of {PUMP_MAX_LPM:g} l/min at every supply "
        "pressure (Appendix C's pump values give 21.4 l/min ideal: docs/conventions.md, errata)",
    )


def _obs_ripple(c: Ctx):
    texts = {}
    for v in ("no-bypass", "bypass"):
        ss = [c.series(RS, f"{v}:psd_{SHORT[src]}_dB") for src in SOURCES]
        dom = []
        for i in range(ss[0].x.size):
            vals = np.array([s.y[i] for s in ss], float)
            dom.append(SOURCES[int(np.nanargmax(vals))] if np.isfinite(vals).any() else "")
        texts[v] = (ss[0].x, dom)
    x, dom = texts["no-bypass"]
    want = ["pump shaft" if xi <= 10.0 else "motor shaft" for xi in x]
    hold = sum(d == w for d, w in zip(dom, want))
    val = "; ".join(f"{xi:g} MPa: {d or 'none'}" for xi, d in zip(x, dom))
    xb, db = texts["bypass"]
    return (
        f"without bypass: {val}",
        verdict_fraction(hold, len(x)),
        _join(
            f"test: the pump shaft's line is the strongest of the six sources up to 10 MPa and the motor shaft's above "
            f"(no-bypass runs; holds at {hold} of {len(x)} backpressures)",
            "with bypass: " + "; ".join(f"{xi:g} MPa: {d or 'none'}" for xi, d in zip(xb, db)),
        ),
    )


#: (id, thesis ref, what, evaluator)
OBSERVATIONS: tuple[tuple[str, str, str, Callable], ...] = (
    (
        "O-undershoot",
        "Section 4.3.2; Chapter 6, conclusion 1",
        "undershoot with and without bypass at 5.18 MPa: the bypass removes the overshoot, not the undershoot "
        "(test: it removes a smaller part of the undershoot than of the overshoot)",
        _obs_undershoot,
    ),
    (
        "O-chatter",
        "Figure 5.13",
        "steady swashplate chatter: RMS of the angle after settling (4-6 s), flywheel, 0 MPa, original controller",
        _obs_chatter,
    ),
    (
        "O-stops",
        "Sections 3.3.1, 3.3.3 (stops at 0 and 20 deg)",
        "hard-stop contact per run: the fraction of the time after the step with the swashplate at a stop",
        _obs_stops,
    ),
    (
        "O-pump-flow",
        "Sections 2.3.3, 4.2.1 (19 l/min)",
        "maximum pump flow at full stroke on the valve bench against the thesis's 19 l/min",
        _obs_pump_flow,
    ),
    (
        "O-ripple-source",
        "Section 5.2.3, Figure 5.10",
        "the ripple source that dominates the speed PSD at each backpressure (the thesis: the pump's rotation, the "
        "motor's above 10 MPa without bypass)",
        _obs_ripple,
    ),
)


def evaluate_observations(
    outcomes: Mapping[str, Any], params: str, failures: Mapping[str, str] | None = None
) -> list[dict]:
    """One row per observation (OBSERVATION_COLUMNS) for the ``outcomes`` (experiment name ->
    outcome) of the set named ``params``: the computed test and its value; ``failures``:
    experiment name -> error of the experiments that failed."""
    c = Ctx(outcomes, failures)
    rows = []
    for oid, ref, what, fn in OBSERVATIONS:
        try:
            value, holds, note = fn(c)
        except Missing as exc:
            value, holds, note = NOT_MEASURED, "no", f"not measured: {exc}"
        except (KeyError, IndexError, ValueError, TypeError, ZeroDivisionError) as exc:
            value, holds, note = "not evaluated", "no", f"could not be evaluated: {type(exc).__name__}: {exc}"
        test = note.split("; ", 1)[0] if note.startswith("test:") else ""
        rows.append(
            {
                "obs_id": oid,
                "thesis_ref": ref,
                "what": what,
                "test": test,
                "params": params,
                "value": value,
                "holds": holds,
                "note": note,
            }
        )
    return rows


# --------------------------------------------------------------------------- the audit
#: claims whose "simulated" value was an input or the published number: id -> (what was wrong, what it is now)
AUDIT: dict[str, tuple[str, str]] = {
    **{
        cid: (
            "the refit of the published Table 3.3 (the thesis's own designs), the same for every set: it could not fail",
            "the fit through the set's own Ziegler-Nichols designs at the Table 3.3 pressures (linearised 1 kHz loop)",
        )
        for cid in ("E32-a", "E32-b", "E33-a", "E33-b")
    },
}
