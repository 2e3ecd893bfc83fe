"""The published claims (data/claims.csv) beside the simulated values, with a verdict.

The verdict rule (stated in the report, :data:`RULE_TEXT`):

- value: "yes" within 25 % of the published value, "partly" within 50 %, else "no";
- range [low, high] (high may be open): each simulated value is "yes" inside, "partly" within
  25 % of the nearer end, else "no"; over several operating points the claim is "yes" when
  every point is "yes", "partly" when every point is at least "partly" or at least half are
  "yes", else "no";
- trend (increasing/decreasing with pressure): Spearman's rank correlation rho of the value
  with the pressure; "yes" when rho has the claimed sign and |rho| >= 0.7, "partly" when it has
  the claimed sign or at least a third of the steps between neighbouring points go the claimed
  way, else "no";
- qualitative: a computed test stated in the note for each claim, "yes" when it holds at every
  operating point, "partly" at some, "no" at none;
- exceptions (stated, because 25 % of a quantity near 100 % says nothing): relative
  efficiencies are judged on percentage points: "yes" within 1 pp (ranges: inside), "partly"
  within 3 pp (ranges: 2 pp); the steady speed range 99-101 rad/s is "partly" within 5 % of
  its nearer end;
- a value that presupposes a settled response (everything measured after a step) is not
  judged where the run limit-cycles: when every run the claim rests on limit-cycles, "no"
  with that reason; when some do, those points are left out and the verdict is at most
  "partly";
- a quantity that could not be measured (a failed run, a missing design tool, no peak) is
  "no" with the reason.
"""

from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from importlib import resources
from typing import Any, Callable, Mapping, Sequence

import numpy as np

__all__ = ["CLAIM_COLUMNS", "VERDICTS", "RULE_TEXT", "Rule", "Judgement", "load_claims", "verdict_value",
           "verdict_range", "verdict_trend", "verdict_fraction", "evaluate_claims", "EVALUATORS"]

CLAIM_COLUMNS = ["claim_id", "thesis_ref", "quantity", "kind", "basis", "published", "low", "high", "simulated",
                 "unit", "params", "verdict", "note"]
VERDICTS = ("yes", "partly", "no")
RULE_TEXT = __doc__.split("The verdict rule (stated in the report, :data:`RULE_TEXT`):", 1)[1].strip()


@dataclass(frozen=True)
class Rule:
    """Tolerances of the verdict: ``absolute`` in the claim's unit, else relative."""

    yes: float = 0.25
    partly: float = 0.5
    range_partly: float = 0.25
    absolute: bool = False


DEFAULT = Rule()
EFFICIENCY = Rule(1.0, 3.0, 2.0, absolute=True)
STEADY_SPEED = Rule(range_partly=0.05)


@dataclass
class Judgement:
    simulated: str
    verdict: str
    note: str
    value: float | None = None


# --------------------------------------------------------------------------- claims file
def load_claims(path=None) -> list[dict]:
    """The published claims (package data ``hydrorig/data/claims.csv`` unless ``path``)."""
    if path is None:
        text = (resources.files("hydrorig") / "data" / "claims.csv").read_text()
    else:
        with open(path) as fh:
            text = fh.read()
    return list(csv.DictReader(io.StringIO(text)))


# --------------------------------------------------------------------------- verdict rules
#: what the simulated column says where there is no number to show (the reason is in the note)
LIMIT_CYCLE, NOT_SETTLED, NO_PEAK, NOT_MEASURED = "limit cycle", "not settled", "no peak", "not measured"


def _fmt(v: float, unit: str = "") -> str:
    if v is None or not np.isfinite(v):
        return NOT_MEASURED
    a = abs(v)
    if a < 1e-9:                                  # round-off of a zero (an undershoot of 7e-15 %)
        return "0"
    s = f"{v:.3g}" if (a >= 1e-3 and a < 1e5) or a == 0 else f"{v:.3e}"
    if a >= 100 and a < 1e5:
        s = f"{v:.0f}" if a >= 1000 else f"{v:.1f}"
    return s


def verdict_value(sim: float, pub: float, rule: Rule = DEFAULT) -> tuple[str, str]:
    """(verdict, reason) of a simulated value against a published one."""
    if sim is None or not np.isfinite(sim):
        return "no", "not measured"
    if rule.absolute:
        d = abs(sim - pub)
        v = "yes" if d <= rule.yes else "partly" if d <= rule.partly else "no"
        return v, f"{sim - pub:+.3g} from the published value (yes within {rule.yes:g}, partly within {rule.partly:g})"
    if pub == 0:
        return ("yes" if sim == 0 else "no"), "published value 0"
    e = (sim - pub) / abs(pub)
    v = "yes" if abs(e) <= rule.yes else "partly" if abs(e) <= rule.partly else "no"
    return v, f"{100 * e:+.0f} % from the published value"


def _range_point(v: float, low: float | None, high: float | None, rule: Rule) -> str:
    if not np.isfinite(v):
        return "no"
    if (low is None or v >= low) and (high is None or v <= high):
        return "yes"
    end = low if (low is not None and v < low) else high
    d = abs(v - end)
    lim = rule.range_partly if rule.absolute else rule.range_partly * abs(end)
    return "partly" if d <= lim else "no"


def verdict_range(values: Sequence[float], low: float | None, high: float | None, rule: Rule = DEFAULT) -> tuple[str, str]:
    """(verdict, reason) of one or several simulated values against a published range."""
    vals = [float(v) for v in values if v is not None and np.isfinite(v)]
    if not vals:
        return "no", "not measured"
    per = [_range_point(v, low, high, rule) for v in vals]
    ny, np_ = per.count("yes"), per.count("partly")
    if ny == len(per):
        v = "yes"
    elif ny + np_ == len(per) or ny >= 0.5 * len(per):
        v = "partly"
    else:
        v = "no"
    what = f"{ny} of {len(per)} inside" if len(per) > 1 else ("inside" if ny else "outside")
    return v, what


def _spearman(x, y) -> float:
    from scipy.stats import spearmanr

    x, y = np.asarray(x, float), np.asarray(y, float)
    if x.size < 3 or np.ptp(y) == 0:
        return 0.0
    r = spearmanr(x, y).statistic
    return float(r) if np.isfinite(r) else 0.0


def verdict_trend(x: Sequence[float], y: Sequence[float], direction: str) -> tuple[str, str, float]:
    """(verdict, reason, rho) of a claimed monotone trend of y with x ('increasing'/'decreasing')."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3:
        return "no", f"only {x.size} usable point(s)", math.nan
    o = np.argsort(x)
    x, y = x[o], y[o]
    sign = 1.0 if direction.startswith("incr") else -1.0
    rho = _spearman(x, y)
    steps = np.sign(np.diff(y)) * sign
    frac = float(np.mean(steps > 0))
    if rho * sign >= 0.7:
        v = "yes"
    elif rho * sign > 0 or frac >= 1 / 3:
        v = "partly"
    else:
        v = "no"
    return v, f"Spearman rho = {rho:+.2f} over {x.size} points; {int(round(frac * steps.size))} of {steps.size} steps {direction}", rho


def verdict_fraction(n_hold: int, n: int) -> str:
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


def _lc_text(s, idx, unit_x: str = "MPa") -> str:
    if not np.isfinite(s.x).all():
        return "the run"
    return ", ".join(f"{s.x[i]:g}" for i in idx) + (f" {unit_x}" if unit_x else "")


def _settled(s, idx, unit_x: str = "MPa", nan_is_bad: bool = True):
    """(usable indices, note, cap) after leaving out limit-cycling and failed points (and, with
    ``nan_is_bad``, points without a value)."""
    idx = [i for i in idx if nan_is_bad or np.isfinite(s.y[i]) or s.lc[i]]
    bad = [i for i in idx if s.lc[i] or s.failed[i] or not np.isfinite(s.y[i])]
    good = [i for i in idx if i not in bad]
    lc = [i for i in bad if s.lc[i]]
    if not good:
        if lc:
            where = "" if not np.isfinite(s.x).all() else f" at every point it rests on ({_lc_text(s, lc, unit_x)})"
            return [], (f"the run limit-cycles (no settled response){where}; "
                        "the metric of a non-settling response is not judged"), "no"
        return [], "not measured (failed runs or no value)", "no"
    note = ""
    if bad:
        note = (f"left out where the run limit-cycles or failed ({_lc_text(s, bad, unit_x)}); judged on "
                f"{len(good)} of {len(idx)} points")
    return good, note, ("partly" if bad else None)


def _cap(v: str, cap: str | None) -> str:
    if cap is None:
        return v
    order = {"yes": 0, "partly": 1, "no": 2}
    return v if order[v] >= order[cap] else cap


def _join(*parts: str) -> str:
    return "; ".join(p for p in parts if p)


# --------------------------------------------------------------------------- evaluator factories
def scalar_value(exp: str, name: str, scale: float = 1.0, rule: Rule = DEFAULT, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        v = float(c.scalar(exp, name)) * scale
        verdict, why = verdict_value(v, float(claim["published"]), rule)
        return Judgement(_fmt(v), verdict, _join(why, extra(c) if extra else ""), v)
    return ev


def value_at(exp: str, name: str, at: float, rule: Rule = DEFAULT, lc_policy: bool = True, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        idx = _points(s, at=at)
        v = float(s.y[idx[0]])
        note_x = extra(c) if extra else ""
        if lc_policy:
            good, note, cap = _settled(s, idx)
            if not good:
                return Judgement(_missing(s, idx, name), "no", _join(note, note_x), v)
        verdict, why = verdict_value(v, float(claim["published"]), rule)
        where = f"at {s.x[idx[0]]:g} MPa" if np.isfinite(s.x[idx[0]]) else ""
        return Judgement(_fmt(v), verdict, _join(where, why, note_x), v)
    return ev


def mean_over(exp: str, name: str, where=None, rule: Rule = DEFAULT, divide: str | None = None, extra: Callable | None = None):
    """The mean over the selected points (of name, or of name / divide pointwise)."""
    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        idx = _points(s, where)
        good, note, cap = _settled(s, idx)
        if divide is not None:
            d = c.series(exp, divide)
            g2, note2, cap2 = _settled(d, idx)
            good = [i for i in good if i in g2]
            note = note or note2
            cap = cap or cap2
            if not good:
                return Judgement(_missing(s, idx, name) if _missing(s, idx, name) != NOT_MEASURED else _missing(d, idx, divide),
                                 "no", note or note2, None)
            vals = s.y[good] / d.y[good]
        else:
            if not good:
                return Judgement(_missing(s, idx, name), "no", note, None)
            vals = s.y[good]
        v = float(np.mean(vals))
        verdict, why = verdict_value(v, float(claim["published"]), rule)
        rng = f"mean over {len(good)} point(s) at {_lc_text(s, good)} (each: {_fmt_list(vals)})"
        return Judgement(_fmt(v), _cap(verdict, cap), _join(rng, why, note, extra(c) if extra else ""), v)
    return ev


def range_over(exp: str, names: Sequence[str], where=None, rule: Rule = DEFAULT, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        low = float(claim["low"]) if claim.get("low") not in (None, "") else None
        high = float(claim["high"]) if claim.get("high") not in (None, "") else None
        vals, notes, caps, miss = [], [], [], []
        for n in names:
            s = c.series(exp, n)
            idx = _points(s, where)
            good, note, cap = _settled(s, idx)
            vals.extend(s.y[good].tolist())
            miss.append(_missing(s, idx, n))
            if note:
                notes.append((f"{n.split(':')[0]}: " if len(names) > 1 else "") + note)
            caps.append(cap)
        if not vals:
            sim = LIMIT_CYCLE if LIMIT_CYCLE in miss else miss[0] if miss else NOT_MEASURED
            return Judgement(sim, "no", _join(*notes, extra(c) if extra else ""), None)
        verdict, why = verdict_range(vals, low, high, rule)
        cap = "no" if "no" in caps and not vals else ("partly" if any(cp for cp in caps) else None)
        lo_s, hi_s = _fmt(min(vals)), _fmt(max(vals))
        sim = lo_s if len(vals) == 1 or lo_s == hi_s else f"{lo_s} to {hi_s}"
        return Judgement(sim, _cap(verdict, cap), _join(why, *notes, extra(c) if extra else ""), None)
    return ev


def trend(exp: str, name: str, direction: str, where=None, extra: Callable | None = None):
    def ev(c: Ctx, claim: dict) -> Judgement:
        s = c.series(exp, name)
        idx = _points(s, where)
        good, note, cap = _settled(s, idx)
        if len(good) < 3:
            return Judgement(LIMIT_CYCLE if any(s.lc[i] for i in idx) else "too few points", "no",
                             _join(note or "", f"only {len(good)} settled point(s): no trend can be judged",
                                                extra(c) if extra else ""), None)
        verdict, why, rho = verdict_trend(s.x[good], s.y[good], direction)
        return Judgement(f"rho = {rho:+.2f}", _cap(verdict, cap), _join(why, f"values {_fmt_list(s.y[good])}",
                                                                         note, extra(c) if extra else ""), rho)
    return ev


# --------------------------------------------------------------------------- claim-specific evaluators
def _settle_note(c: Ctx) -> str:
    """How the campaign's settling time was measured (its [measure] keys)."""
    try:
        e = c.outcome(CL).experiment
    except Missing:
        return ""
    band, k, ds = e.get("measure.settling_band"), e.get("measure.settling_ripple_factor"), e.get("measure.settling_despike")
    txt = f"settling: last exit from a band of {100 * band:g} % of the increment"
    if k:
        txt += f" or {k:g} RMS of the steady ripple, whichever is wider (the thesis reads 'steady state' past the ripple, Sections 5.2.1, 5.2.3)"
    if ds:
        txt += f"; single-sample spurts removed by a {1e3 * ds:g} ms running median first"
    return txt

PS, CL, SV, BC, RS, IL = ("pump-step", "constant-load-campaign", "servo-valve-step", "bypass-controller-comparison",
                          "ripple-spectrum", "inertial-load-campaign")


def _hits_stop(c: Ctx) -> str:
    try:
        s = c.series(PS, "run:peak")
    except Missing:
        return ""
    if np.nanmax(s.y) >= 19.9:
        n = int(np.sum(s.y >= 19.9))
        return (f"the peak reaches the 20 deg hard stop at {n} of {s.x.size} pressures, which caps the overshoot of a "
                "2 -> 14 deg step at 50 %")
    return ""


def _undershoot_small(c: Ctx, claim) -> Judgement:
    o, u = c.series(PS, "run:percent_overshoot"), c.series(PS, "run:undershoot_percent")
    idx = _points(o)
    good, note, cap = _settled(o, idx)
    hold = [i for i in good if np.isfinite(u.y[i]) and u.y[i] <= 0.5 * o.y[i]]
    zero = [i for i in good if np.isfinite(u.y[i]) and u.y[i] < 0.5]
    v = _cap(verdict_fraction(len(hold), len(good)), cap)
    return Judgement(f"{len(hold)} of {len(good)} points", v, _join(
        "test: undershoot <= half the overshoot at each pressure", f"undershoot {_fmt_list(u.y[i] for i in good)} % "
        f"against overshoot {_fmt_list(o.y[i] for i in good)} %", f"zero (< 0.5 %) at {len(zero)} point(s)", note))


def _tracking(c: Ctx, claim) -> Judgement:
    s = c.series("pump-steady-ramp", "max_abs_error")
    vis = float(c.scalar("pump-steady-ramp", "visible_error_deg"))
    i = _points(s, at=3.45)[0]
    e = float(s.y[i])
    v = "no" if not np.isfinite(e) else "yes" if e <= vis else "partly" if e <= 2 * vis else "no"
    return Judgement(f"max error {_fmt(e)} deg", v, f"test: largest |angle - command| while ramping <= {vis:g} deg "
                     f"(visible on a 0-20 deg plot above that; partly up to {2 * vis:g} deg)", e)


def _valve_fail(c: Ctx, claim) -> Judgement:
    s = c.series(SV, "run:reached")
    idx = _points(s, where=lambda x: x < 2.0)
    fail = [i for i in idx if s.y[i] < 0.5]
    return Judgement(f"not reached at {len(fail)} of {len(idx)} points", verdict_fraction(len(fail), len(idx)),
                     f"test: the flow never reaches 98 % of 15.1 l/min at the pressures below 2 MPa "
                     f"({_lc_text(s, idx)} MPa)")


def _valve_flat(c: Ctx, claim) -> Judgement:
    r, o = c.series(SV, "run:rise_time_ms"), c.series(SV, "run:percent_overshoot")
    i, j = _points(r, at=6.9)[0], _points(r, at=7.59)[0]
    good, note, cap = _settled(r, [i, j])
    if len(good) < 2:
        return Judgement(_missing(r, [i, j]), "no", _join(note, "needs settled runs at 6.9 and 7.6 MPa"))
    dr = abs(r.y[j] - r.y[i]) / r.y[i]
    do = abs(o.y[j] - o.y[i])
    n = int(dr <= 0.10) + int(do <= 5.0)
    v = "yes" if n == 2 else "partly" if n == 1 else "no"
    return Judgement(f"rise {_fmt(r.y[i])} -> {_fmt(r.y[j])} ms, overshoot {_fmt(o.y[i])} -> {_fmt(o.y[j])} %", v,
                     "test: from 6.9 to 7.6 MPa the rise time changes by <= 10 % and the overshoot by <= 5 points")


def _bypass_kcr(which: str):
    def ev(c: Ctx, claim) -> Judgement:
        o = c.outcome(BC)
        key = f"{which}:simulate" if f"{which}:simulate" in o.scalars else f"{which}:linearize"
        if key not in o.scalars:
            raise Missing("bypass critical gain not computed" + (" (hydrorig.tuning not available)" if o.scalars.get("tuning_available") is False else ""))
        v = float(o.scalars[key])
        verdict, why = verdict_value(v, float(claim["published"]))
        lin = o.scalars.get(f"{which}:linearize")
        return Judgement(_fmt(v), verdict, _join(f"{key.split(':')[1]}d at 4 MPa, 100 rad/s", why,
                                                 f"linearised: {_fmt(lin)}" if lin is not None else ""), v)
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
        return (f"this set's bypass loop has K_cr = {k:.3g} V/(rad/s) against the corrected 0.021: Table 4.1's "
                f"K_p (0.0095-0.013) is {0.0105 / k:.2f}-{0.013 / k:.2f} x K_cr, so the P, PID and resettable loops oscillate")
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
    return Judgement(f"resettable PID {_fmt(r)} %; resettable PI {_fmt(others['resettable-pi'])} %; P {_fmt(others['p'])} %", v,
                     _join("test: the resettable PID's overshoot is the lowest of the three", _unstable_gains(c)))


def _poc_rise(c: Ctx, claim) -> Judgement:
    a, b = c.series("proof-of-concept", "bypass:rise_time_ms"), c.series("proof-of-concept", "no-bypass:rise_time_ms")
    good_a, note_a, _ = _settled(a, [0])
    good_b, note_b, _ = _settled(b, [0])
    d = float(a.y[0] - b.y[0])
    if not good_a or not good_b:
        return Judgement(f"{_fmt(d)} ms", "no", _join(note_a or note_b, f"rise times {_fmt(a.y[0])} and {_fmt(b.y[0])} ms"), d)
    v = "yes" if abs(d) <= 1.0 else "partly" if abs(d) <= 3.0 else "no"
    return Judgement(f"{_fmt(d)} ms", v, f"test: |rise with bypass - without| <= 1 ms (partly <= 3 ms); {_fmt(a.y[0])} vs {_fmt(b.y[0])} ms", d)


def _poc_os(c: Ctx, claim) -> Judgement:
    E = "proof-of-concept"
    oa, ob = c.series(E, "bypass:percent_overshoot"), c.series(E, "no-bypass:percent_overshoot")
    da, db = c.series(E, "bypass:overshoot_duration_ms"), c.series(E, "no-bypass:overshoot_duration_ms")
    ga, na, _ = _settled(oa, [0])
    gb, nb, _ = _settled(ob, [0])
    sim = f"overshoot {_fmt(oa.y[0])} vs {_fmt(ob.y[0])} %, lobe {_fmt(da.y[0])} vs {_fmt(db.y[0])} ms"
    if not ga or not gb:
        return Judgement(sim, "no", na or nb)
    n = int(oa.y[0] < ob.y[0]) + int(da.y[0] < db.y[0])
    return Judgement(sim, "yes" if n == 2 else "partly" if n == 1 else "no",
                     "test: with bypass the percent overshoot is lower and the first overshoot lobe shorter")


def _same_rise(c: Ctx, claim) -> Judgement:
    a, b = c.series(CL, "bypass:rise_time_ms"), c.series(CL, "no-bypass:rise_time_ms")
    idx = _points(a)
    ga, na, _ = _settled(a, idx)
    gb, nb, _ = _settled(b, idx)
    good = [i for i in ga if i in gb]
    bad = [i for i in idx if i not in good]
    if not good:
        return Judgement(_missing(a, idx) if _missing(a, idx) != NOT_MEASURED else _missing(b, idx), "no", na or nb)
    hold = [i for i in good if abs(a.y[i] - b.y[i]) <= max(1.0, 0.05 * b.y[i])]
    v = _cap(verdict_fraction(len(hold), len(good)), "partly" if bad else None)
    return Judgement(f"same at {len(hold)} of {len(good)} points", v, _join(
        "test: |rise with - without bypass| <= max(1 ms, 5 %) at each backpressure",
        f"left out (limit cycle): {_lc_text(a, bad)} MPa" if bad else ""))


def _lower_above(c: Ctx, claim) -> Judgement:
    a, b = c.series(CL, "bypass:steady_mean"), c.series(CL, "no-bypass:steady_mean")
    idx = _points(a, where=lambda x: x > 6.9)
    ga, na, _ = _settled(a, idx)
    gb, nb, _ = _settled(b, idx)
    good = [i for i in ga if i in gb]
    if not good:
        return Judgement(_missing(a, idx) if _missing(a, idx) != NOT_MEASURED else _missing(b, idx), "no", na or nb)
    hold = [i for i in good if a.y[i] < b.y[i]]
    v = _cap(verdict_fraction(len(hold), len(good)), "partly" if len(good) < len(idx) else None)
    return Judgement(f"lower at {len(hold)} of {len(good)} points", v, "test: steady mean with bypass < without, "
                     f"above 6.9 MPa; with {_fmt_list(a.y[i] for i in good)}, without {_fmt_list(b.y[i] for i in good)} rad/s")


def _peak_freq(short: str):
    def ev(c: Ctx, claim) -> Judgement:
        s = c.series(RS, f"no-bypass:freq_{short}_Hz")
        idx = _points(s)
        good, note, cap = _settled(s, idx, nan_is_bad=False)
        if not good:
            return Judgement(LIMIT_CYCLE if good == [] and all(s.lc[idx]) else NO_PEAK, "no",
                             _join(note if any(s.lc[idx]) else "", "no spectral peak attributed to this source among "
                                                "the strongest peaks at any backpressure (no-bypass runs)"))
        v = float(np.median(s.y[good]))
        verdict, why = verdict_value(v, float(claim["published"]))
        return Judgement(_fmt(v), _cap(verdict, cap), _join(f"median over the {len(good)} backpressure(s) where a peak is "
                                                            f"attributed to this source (of {len(idx)})", why, note), v)
    return ev


def _psd_trend(c: Ctx, claim) -> Judgement:
    from ..analysis import SOURCES
    from ..experiments.procedures.spectrum import SHORT

    ups, texts, caps = 0, [], []
    for src in SOURCES:
        s = c.series(RS, f"no-bypass:psd_{SHORT[src]}_dB")
        good, note, cap = _settled(s, _points(s))
        caps.append(cap)
        if len(good) < 3:
            texts.append(f"{src}: too few settled points")
            continue
        rho = _spearman(s.x[good], s.y[good])
        ups += int(rho >= 0.5)
        texts.append(f"{src} rho {rho:+.2f}")
    v = "yes" if ups >= 4 else "partly" if ups >= 1 else "no"
    v = _cap(v, "partly" if any(caps) else None)
    return Judgement(f"{ups} of 6 increasing", v, _join("test: PSD at each source frequency against backpressure, Spearman rho "
                                                         ">= 0.5 counts as increasing; 'most' = at least 4 of 6", "; ".join(texts)))


def _psd_bypass(c: Ctx, claim) -> Judgement:
    from ..analysis import SOURCES
    from ..experiments.procedures.spectrum import SHORT

    a0 = c.series(RS, "bypass:psd_pump_dB")
    idx = _points(a0)
    larger, usable, bad = 0, 0, []
    for i in idx:
        sa = [c.series(RS, f"bypass:psd_{SHORT[s]}_dB") for s in SOURCES]
        sb = [c.series(RS, f"no-bypass:psd_{SHORT[s]}_dB") for s in SOURCES]
        if sa[0].lc[i] or sb[0].lc[i]:
            bad.append(i)
            continue
        usable += 1
        n = sum(1 for x, y in zip(sa, sb) if np.isfinite(x.y[i]) and np.isfinite(y.y[i]) and x.y[i] > y.y[i])
        larger += int(n >= 4)
    if usable == 0:
        return Judgement(LIMIT_CYCLE, "no", f"the runs limit-cycle at every backpressure ({_lc_text(a0, bad)} MPa)")
    v = "yes" if larger > usable / 2 else "partly" if larger > 0 else "no"
    v = _cap(v, "partly" if bad else None)
    return Judgement(f"larger at {larger} of {usable} backpressures", v, _join(
        "test: at a backpressure the PSD with bypass is larger at >= 4 of the 6 source frequencies; 'most pressures' = more "
        "than half", f"left out (limit cycle with or without bypass): {_lc_text(a0, bad)} MPa" if bad else ""))


def _il_lc(c: Ctx, claim) -> Judgement:
    s = c.series(IL, "original-no-bypass:limit_cycle")
    f = c.series(IL, "original-no-bypass:lc_frequency_Hz")
    i = _points(s, at=3.45)[0]
    lc = bool(s.y[i] > 0)
    return Judgement(f"limit cycle at {_fmt(f.y[i])} Hz" if lc else "settles", "yes" if lc else "no",
                     "test: the motor speed oscillates (limit cycle) after the step")


def _il_by(c: Ctx, claim) -> Judgement:
    s = c.series(IL, "original-bypass:limit_cycle")
    st = c.series(IL, "original-bypass:settling_time_ms")
    us = c.series(IL, "original-bypass:undershoot_percent")
    f = c.series(IL, "original-bypass:lc_frequency_Hz")
    i = _points(s, at=3.45)[0]
    if s.y[i] > 0:
        return Judgement(f"limit cycle at {_fmt(f.y[i])} Hz", "no", "test: with the bypass the motor speed settles (no limit cycle)")
    return Judgement(f"settles in {_fmt(st.y[i])} ms, undershoot {_fmt(us.y[i])} %", "yes",
                     "test: with the bypass the motor speed settles (no limit cycle)")


def _il_mode(name: str, which: str):
    def ev(c: Ctx, claim) -> Judgement:
        s = c.series(IL, name)
        k = c.series(IL, "probe:kcr")
        every = c.series(IL, "probe:cycles_at_every_gain")
        i = _points(s, at=3.45)[0]
        v = float(s.y[i])
        if not np.isfinite(v):
            return Judgement("no mode found", "no", f"no {which} found in the PSD at the probe's critical gain "
                             f"({_fmt(k.y[i])} V/deg)")
        verdict, why = verdict_value(v, float(claim["published"]))
        return Judgement(_fmt(v), verdict, _join(why, f"probe critical gain {_fmt(k.y[i])} V/deg",
                                                 "the first gain tried already cycles" if every.y[i] > 0 else ""), v)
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
            return Judgement(f"limit cycle at {_fmt(fr)} Hz", v, "test: a limit cycle within 25 % of 11 Hz (partly: at another frequency)")
        return (Judgement("settles", "yes", "test: the motor speed settles (no limit cycle)") if not lc else
                Judgement(f"limit cycle at {_fmt(float(f.y[i]))} Hz", "no", "test: the motor speed settles (no limit cycle)"))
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
    return Judgement(_fmt(v), verdict, _join("the redesigned (motor-mode) controller without bypass at 3.45 MPa, 5 % band", why), v)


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
    return Judgement(what, "yes" if bad else "no", f"test at {o.series['probe:kcr'].x[i]:g} MPa with the {name} redesign: not "
                     f"acceptable = a limit cycle or no settling within {lim:g} ms")


def _table33_note(key: str):
    def f(c: Ctx) -> str:
        try:
            return f"fit through this model's own ZN designs: {_fmt(float(c.scalar('critical-gain-sweep', f'schedule_model.{key}')))}"
        except Missing:
            return ""
    return f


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
    return (f"ripple check (pump as a steady flow source, settled bypass loop): steady efficiency "
            f"{_fmt(s.y[0])} % at {s.x[0]:g} MPa to {_fmt(s.y[-1])} % at {s.x[-1]:g} MPa with the ripple sources on, "
            f"{_fmt(float(np.nanmin(s0.y)))}-{_fmt(float(np.nanmax(s0.y)))} % with them off")


def _build() -> dict[str, Callable]:
    E = {}
    mc = "model-constants"
    for cid, key in (("B6-num", "b6.num"), ("B6-s1", "b6.s1"), ("B6-s0", "b6.s0"), ("B6-wn", "b6.wn"), ("B6-zeta", "b6.zeta"),
                     ("C-Dp", "pump.max_displacement")):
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
        E[cid] = scalar_value(cg, f"schedule_table_3_3.{key}", extra=_table33_note(key))
    E["F38-range"] = range_over(PS, ["run:rise_time_ms"])
    E["F38-hiP"] = mean_over(PS, "run:rise_time_ms", where=lambda x: x > 6.95)
    E["F37-6.9"] = value_at(PS, "run:rise_time_ms", 6.9)
    E["F38-trend"] = trend(PS, "run:rise_time_ms", "decreasing", where=lambda x: x <= 6.95)
    E["F39-range"] = range_over(PS, ["run:percent_overshoot"], extra=_hits_stop)
    E["F39-trend"] = trend(PS, "run:percent_overshoot", "increasing", extra=_hits_stop)
    E["F39-under"] = _undershoot_small
    E["F36-track"] = _tracking
    E["F43-fail"] = _valve_fail
    E["F43-3.45"] = value_at(SV, "run:rise_time_ms", 3.45)
    E["F43-hi"] = mean_over(SV, "run:rise_time_ms", where=lambda x: x > 6.0)
    E["F43-flat"] = _valve_flat
    E["T41-kcr"] = _bypass_kcr("kcr")
    E["T41-pcr"] = _bypass_kcr("pcr")
    E["F46-none-os"] = scalar_value(BC, "none:overshoot_percent")
    E["F46-none-us"] = scalar_value(BC, "none:undershoot_percent")
    E["F46-P"] = scalar_value(BC, "p:overshoot_percent", extra=_unstable_gains)
    E["F46-PIPID"] = _pipid
    E["F48-delay"] = scalar_value(BC, "pi:t_valve_open_s", extra=lambda c: (
        f"the speed first exceeds 100 rad/s (after the dip) at {_fmt(float(c.scalar(BC, 'pi:t_first_above_s')))} s; "
        f"opening delay {_fmt(float(c.scalar(BC, 'pi:opening_delay_s')))} s (the thesis's own times give about 0.036 s: docs/conventions.md, errata)"))
    E["F410-best"] = _best
    E["F411-rise"] = _poc_rise
    E["F411-os"] = _poc_os
    E["F52-rise"] = value_at(CL, "no-bypass:rise_time_ms", 5.19)
    E["F55-range"] = range_over(CL, ["no-bypass:rise_time_ms"])
    E["F55-trend"] = trend(CL, "no-bypass:rise_time_ms", "decreasing")
    E["F55-same"] = _same_rise
    E["F54-none"] = range_over(CL, ["no-bypass:percent_overshoot"])
    E["F54-half"] = mean_over(CL, "bypass:percent_overshoot", divide="no-bypass:percent_overshoot")
    E["F53-trend"] = trend(CL, "no-bypass:percent_overshoot", "increasing")
    E["F54-settle"] = mean_over(CL, "no-bypass:settling_time_ms", extra=_settle_note)
    E["F57-ss"] = range_over(CL, ["no-bypass:steady_mean", "bypass:steady_mean"], where=lambda x: x < 6.9, rule=STEADY_SPEED)
    E["F57-hi"] = _lower_above
    E["F56-ratio"] = mean_over(CL, "bypass:rms_ripple", divide="no-bypass:rms_ripple")
    E["F56-trend"] = trend(CL, "no-bypass:rms_ripple", "increasing")
    E["F58-tr"] = range_over(CL, ["efficiency:pointwise:transient"], rule=EFFICIENCY, extra=_eff_note)
    E["F58-ss-lo"] = value_at(CL, "efficiency:pointwise:steady", 0.0, rule=EFFICIENCY, extra=_eff_note)
    E["F58-ss-mid"] = value_at(CL, "efficiency:pointwise:steady", 8.65, rule=EFFICIENCY, extra=_eff_note)
    E["F58-ss-hi"] = value_at(CL, "efficiency:pointwise:steady", 12.11, rule=EFFICIENCY, extra=_eff_note)
    E["F58-all"] = mean_over(CL, "efficiency:pointwise:whole", where=lambda x: x < 6.9, rule=EFFICIENCY, extra=_eff_note)
    for cid, short in (("F59-f1", "motor"), ("F59-f2", "pump"), ("F59-f3", "motor2"), ("F59-f4", "motor4"),
                       ("F59-f5", "piston"), ("F59-f6", "commutator")):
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


def evaluate_claims(outcomes: Mapping[str, Any], params: str, claims: list[dict] | None = None,
                    failures: Mapping[str, str] | None = None) -> list[dict]:
    """One row per claim (the CLAIM_COLUMNS) for the outcomes of one parameter set."""
    claims = claims if claims is not None else load_claims()
    c = Ctx(outcomes, failures)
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
        rows.append({"claim_id": cl["claim_id"], "thesis_ref": cl["thesis_ref"], "quantity": cl["quantity"],
                     "kind": cl["kind"], "basis": cl["basis"], "published": cl["published"], "low": cl.get("low", ""),
                     "high": cl.get("high", ""), "simulated": j.simulated, "unit": cl["unit"], "params": params,
                     "verdict": j.verdict, "note": j.note,
                     "_experiment": cl.get("experiment", ""), "_condition": cl.get("condition", ""), "_value": j.value})
    return rows
