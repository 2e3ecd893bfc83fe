"""Honest scoring: every simulated value comes from the model, verdicts that can fail, and the
basis of each claim (derived / fitted / predicted) for each parameter set.

The rules on synthetic values (no simulation), then the model-made schedule coefficients, the
bases of the shipped sets, and a deliberately wrong set scored against thesis-calibrated on a
shortened campaign."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from types import SimpleNamespace

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.claims import evaluate as C
from hydrorig.claims.evaluate import (
    EFFICIENCY,
    EVALUATORS,
    RATIO,
    claim_bases,
    evaluate_claims,
    load_claims,
    spearman_exact,
    verdict_points,
    verdict_same,
    verdict_trend,
    verdict_value,
)
from hydrorig.experiments.context import Series

CLAIMS = {c["claim_id"]: c for c in load_claims()}
P8 = np.array([0, 1.73, 3.46, 5.19, 6.92, 8.65, 10.38, 12.11])


def _outcome(series: dict | None = None, scalars: dict | None = None):
    return SimpleNamespace(series=dict(series or {}), scalars=dict(scalars or {}), experiment=None)


def _judge(cid: str, outcomes: dict):
    return EVALUATORS[cid](C.Ctx(outcomes), CLAIMS[cid])


# --------------------------------------------------------------------------- the effect rule
@pytest.mark.parametrize(
    "sim, verdict",
    [
        (1.05, "no"),  # effect +0.05 against +0.20: 75 % off
        (1.16, "yes"),
        (1.24, "yes"),
        (1.12, "partly"),
        (1.29, "partly"),
        (1.31, "no"),
        (0.98, "no"),
        (1.0, "no"),
    ],
)  # the sign must match
def test_a_ratio_near_one_is_judged_on_its_effect(sim, verdict):
    assert verdict_value(sim, 1.2, RATIO)[0] == verdict
    # the plain value rule would call every one of them "yes" (within 25 % of 1.2)
    assert verdict_value(sim, 1.2)[0] == "yes"


def test_halving_the_overshoot_is_an_effect_of_minus_one_half():
    assert verdict_value(0.61, 0.5, RATIO)[0] == "yes"  # effect -0.39
    assert verdict_value(0.70, 0.5, RATIO)[0] == "partly"  # -0.30: 40 % off
    assert verdict_value(0.80, 0.5, RATIO)[0] == "no"  # -0.20: 60 % off
    assert verdict_value(1.05, 0.5, RATIO)[0] == "no"  # the bypass adds overshoot: wrong sign
    assert "effect" in verdict_value(0.61, 0.5, RATIO)[1]


def test_efficiency_effect_with_the_published_scatter_as_floor():
    # Figure 5.8's three tests: a scatter of about +/- 1 % (Section 5.2.2) is the floor of the tolerance
    assert verdict_value(99.3, 100.0, EFFICIENCY)[0] == "yes"
    assert verdict_value(98.5, 100.0, EFFICIENCY)[0] == "partly"
    assert verdict_value(97.9, 100.0, EFFICIENCY)[0] == "no"
    assert verdict_value(93.8, 95.0, EFFICIENCY)[0] == "yes"  # effect -6.2 against -5: 24 % off
    assert verdict_value(97.0, 95.0, EFFICIENCY)[0] == "partly"  # -3 against -5: 40 % off
    assert verdict_value(99.0, 95.0, EFFICIENCY)[0] == "no"  # -1 against -5
    assert verdict_value(100.5, 95.0, EFFICIENCY)[0] == "no"  # no loss at all: wrong sign
    assert C.SCATTER["F58-tr"][0] == 1.0 and C.SCATTER["F54-half"][0] is None


def test_the_ratio_claim_over_the_campaign_uses_every_point():
    """F56-ratio (published 1.2): a set whose bypass raises the ripple by 3-9 % is 'no' (it was 'yes'
    under the value rule, within 25 % of 1.2)."""
    with_b = Series(P8, np.array([1.07, 1.09, 1.11, 1.05, 1.03, 1.01, 1.01, 0.99]))
    without = Series(P8, np.ones(8))
    j = _judge(
        "F56-ratio",
        {"constant-load-campaign": _outcome({"bypass:rms_ripple": with_b, "no-bypass:rms_ripple": without})},
    )
    assert j.verdict == "no", j
    ok = Series(P8, np.full(8, 1.21))
    assert (
        _judge(
            "F56-ratio",
            {"constant-load-campaign": _outcome({"bypass:rms_ripple": ok, "no-bypass:rms_ripple": without})},
        ).verdict
        == "yes"
    )


# --------------------------------------------------------------------------- no difference
@pytest.mark.parametrize(
    "diff, verdict", [(0.0, "yes"), (-0.9, "yes"), (1.5, "partly"), (-2.0, "partly"), (2.5, "no"), (float("nan"), "no")]
)
def test_no_difference_is_the_absolute_difference_against_the_tolerance(diff, verdict):
    assert verdict_same(diff, 1.0)[0] == verdict


def test_same_rise_time_claim_uses_the_absolute_difference():
    base = 30.0 - P8
    same = {"bypass:rise_time_ms": Series(P8, base + 0.4), "no-bypass:rise_time_ms": Series(P8, base)}
    assert _judge("F55-same", {"constant-load-campaign": _outcome(same)}).verdict == "yes"
    # 5 % of a 30 ms rise time is 1.5 ms: the old max(1 ms, 5 %) rule called this "same"
    off = {"bypass:rise_time_ms": Series(P8, base + 2.5), "no-bypass:rise_time_ms": Series(P8, base)}
    assert _judge("F55-same", {"constant-load-campaign": _outcome(off)}).verdict == "no"


# --------------------------------------------------------------------------- points, missing values, limit cycles
def test_points_without_a_value_cap_the_verdict():
    assert verdict_points(["yes"] * 8) == ("yes", verdict_points(["yes"] * 8)[1])
    assert verdict_points(["yes"] * 3 + [None] * 5)[0] == "partly"  # 3 of 8 points: at most partly
    assert verdict_points(["yes", "no", "no"] + [None] * 5)[0] == "no"
    assert verdict_points([None] * 8)[0] == "no"


def test_three_of_eight_points_is_at_most_partly():
    y = np.full(8, np.nan)
    y[:3] = 16.0
    s = Series(np.array([7.0, 8.6, 10.35, 12.1, 13.0, 13.3, 13.5, 13.8]), y)
    j = _judge("F38-hiP", {"pump-step": _outcome({"run:rise_time_ms": s})})
    assert j.verdict in ("partly", "no"), j
    assert "without a value" in j.note or "never reached" in j.note
    # a missing point (a failed run) caps at partly, a rise time never reached counts as no
    failed = np.zeros(8, bool)
    failed[3:] = True
    s2 = Series(s.x, y, failed=failed)
    assert _judge("F38-hiP", {"pump-step": _outcome({"run:rise_time_ms": s2})}).verdict == "partly"
    assert _judge("F38-hiP", {"pump-step": _outcome({"run:rise_time_ms": s})}).verdict == "no"


def test_a_limit_cycling_point_counts_as_no_for_a_settled_response():
    inside = np.full(8, 30.0)
    lc = np.zeros(8, bool)
    lc[0] = True
    one = {"no-bypass:rise_time_ms": Series(P8, inside, lc=lc)}
    j = _judge("F55-range", {"constant-load-campaign": _outcome(one)})
    assert j.verdict == "partly" and "limit cycle at 0 MPa" in j.note, j  # 7 yes, 1 no
    lc5 = np.zeros(8, bool)
    lc5[:5] = True
    five = {"no-bypass:rise_time_ms": Series(P8, inside, lc=lc5)}
    assert _judge("F55-range", {"constant-load-campaign": _outcome(five)}).verdict == "no"  # 3 yes, 5 no
    every = {"no-bypass:rise_time_ms": Series(P8, inside, lc=np.ones(8, bool))}
    j = _judge("F55-range", {"constant-load-campaign": _outcome(every)})
    assert j.verdict == "no" and j.simulated == C.LIMIT_CYCLE
    # a trend of a settled response with one limit-cycling point is no
    tr = {"no-bypass:rise_time_ms": Series(P8, 40 - P8, lc=lc)}
    assert _judge("F55-trend", {"constant-load-campaign": _outcome(tr)}).verdict == "no"
    assert (
        _judge(
            "F55-trend", {"constant-load-campaign": _outcome({"no-bypass:rise_time_ms": Series(P8, 40 - P8)})}
        ).verdict
        == "yes"
    )


# --------------------------------------------------------------------------- trends by exact permutation p-value
def _brute_p(x, y, sign):
    from scipy.stats import rankdata

    rx, ry = rankdata(x), rankdata(y)
    r0 = np.corrcoef(rx, ry)[0, 1]
    perms = [np.corrcoef(rx, ry[list(p)])[0, 1] for p in itertools.permutations(range(len(x)))]
    return r0, float(np.mean([sign * r >= sign * r0 - 1e-9 for r in perms]))


@pytest.mark.parametrize("y", [[0, 1, 3, 2], [5, 4, 6, 3, 5, 4, 3], [1, 1, 2, 2, 3], [3, 1, 2, 5, 4, 6]])
def test_exact_p_value_is_the_share_of_all_orderings(y):
    x = np.arange(len(y), dtype=float)
    rho, p = spearman_exact(x, y, "increasing")
    r0, p0 = _brute_p(x, np.asarray(y, float), 1.0)
    assert rho == pytest.approx(r0) and p == pytest.approx(p0)
    _, pd = spearman_exact(x, y, "decreasing")
    assert pd == pytest.approx(_brute_p(x, np.asarray(y, float), -1.0)[1])


def test_four_points_with_rho_08_is_not_yes():
    x = [0.0, 3.45, 6.9, 10.35]
    v, why, rho = verdict_trend(x, [10.0, 20.0, 40.0, 30.0], "increasing")
    assert rho == pytest.approx(0.8) and v == "partly"  # p = 4/24
    assert "p = 0.167" in why
    assert verdict_trend(x, [10.0, 20.0, 30.0, 40.0], "increasing")[0] == "yes"  # p = 1/24
    assert verdict_trend(x[:3], [10.0, 20.0, 30.0], "increasing")[0] == "no"  # 3 points: no trend
    assert verdict_trend(x, [40.0, 30.0, 20.0, 10.0], "increasing")[0] == "no"


def test_trend_verdict_follows_the_p_value():
    x = np.arange(8.0)
    assert verdict_trend(x, 10 - x, "decreasing")[0] == "yes"
    y = np.array([3, 5, 2, 4, 6, 1, 8, 7.0])
    rho, p = spearman_exact(x, y, "increasing")
    assert 0.05 <= p < 0.2 and verdict_trend(x, y, "increasing")[0] == "partly"
    y2 = np.array([6, 4, 2, 5, 3, 1, 8, 7.0])
    assert spearman_exact(x, y2, "increasing")[1] >= 0.2 and verdict_trend(x, y2, "increasing")[0] == "no"
    # the p-value is shown in the simulated column of a trend claim
    s = Series(P8, 40 - P8)
    j = _judge("F55-trend", {"constant-load-campaign": _outcome({"no-bypass:rise_time_ms": s})})
    assert "p = " in j.simulated and "exact one-sided p" in j.note


# --------------------------------------------------------------------------- simulated values from the model
def test_schedule_claims_read_the_model_fit_not_the_published_table():
    mod = {
        "schedule_model.kp_a": 0.1,
        "schedule_model.kp_b": 0.2,
        "schedule_model.ki_a": 3.0,
        "schedule_model.ki_b": 0.33,
    }
    o = {"critical-gain-sweep": _outcome({"zn:kp": Series([0, 6.9, 13.8], [0.1, 0.4, 1.6])}, mod)}
    for cid, key in (("E32-a", "kp_a"), ("E32-b", "kp_b"), ("E33-a", "ki_a"), ("E33-b", "ki_b")):
        j = _judge(cid, o)
        assert j.value == pytest.approx(mod[f"schedule_model.{key}"]), cid
    assert _judge("E32-b", o).verdict == "partly" and _judge("E33-b", o).verdict == "partly"
    with pytest.raises(C.Missing):  # no model fit: not measured, never the published table
        _judge("E32-a", {"critical-gain-sweep": _outcome({}, {"schedule_table_3_3.kp_a": 0.0777})})


def test_the_published_table_refit_is_a_test_of_the_fitting_code():
    from hydrorig.params import thesis_table
    from hydrorig.tuning import fit_schedule

    t = thesis_table("3.3")
    s = fit_schedule(t["pressure_MPa"], t["kp_V_per_deg"], t["ki_V_per_deg_s"], t["kd_V_s_per_deg"])
    for cid, v in (("E32-a", s.kp_a), ("E32-b", s.kp_b), ("E33-a", s.ki_a), ("E33-b", s.ki_b)):
        assert v == pytest.approx(float(CLAIMS[cid]["published"]), rel=0.05), cid


def _schedule_claims(pset):
    from hydrorig.experiments import load_experiment, run_experiment

    e = load_experiment("critical-gain-sweep")
    vals = dict(e.values)
    vals["critical_gain.methods"] = ("linearize",)
    vals["te_identification.enabled"] = False
    o = run_experiment(replace(e, values=vals), pset, None, data="none", figures=False)
    rows = evaluate_claims({"critical-gain-sweep": o}, pset.name, pset=pset)
    return {r["claim_id"]: r for r in rows if r["claim_id"].startswith(("E32", "E33"))}


def test_schedule_coefficients_change_with_the_swashplate_model():
    base = hr.load_params("thesis")
    other = base.derive({"amplifier.gain": "2.0 A/V"}, name="other-amplifier")
    a, b = _schedule_claims(base), _schedule_claims(other)
    for cid in ("E32-a", "E33-a"):
        assert a[cid]["_value"] is not None and b[cid]["_value"] is not None
        assert abs(b[cid]["_value"] / a[cid]["_value"] - 1) > 0.1, (cid, a[cid]["_value"], b[cid]["_value"])
    assert a["E32-a"]["_value"] != pytest.approx(float(CLAIMS["E32-a"]["published"]), rel=1e-3)
    assert all(r["set_basis"] == "derived" for r in (*a.values(), *b.values()))


# --------------------------------------------------------------------------- the basis of each claim per set
def _targets(pset):
    from hydrorig.calibration import Problem, load_targets

    out = set()
    for f in C.targets_of(pset):
        if not f["used"]:
            continue
        prob = Problem(load_targets(f["path"]))
        out |= {c["claim_id"] for c in prob.claims() if prob.in_split(c, "fit")}
    return out


@pytest.mark.parametrize("name", ["thesis", "thesis-calibrated"])
def test_no_predicted_claim_is_a_calibration_target_of_its_set(name):
    ps = hr.load_params(name)
    bases = claim_bases(ps)
    predicted = {c for c, (b, _) in bases.items() if b == "predicted"}
    targets = _targets(ps)
    assert not predicted & targets, sorted(predicted & targets)
    assert all(bases[c][0] in ("fitted", "derived") for c in targets)
    for cid in (
        "E32-a",
        "E32-b",
        "E33-a",
        "E33-b",
        "F510-pump",
        "F512-motor",
        "F43-fail",
        "T31-k0",
        *[f"F59-f{k}" for k in range(1, 7)],
    ):
        assert bases[cid][0] == "derived", (name, cid, bases[cid])


def test_the_literal_set_has_nothing_fitted_and_the_calibrated_one_its_targets():
    lit = claim_bases(hr.load_params("thesis"))
    assert not [c for c, (b, _) in lit.items() if b == "fitted"]
    cal = claim_bases(hr.load_params("thesis-calibrated"))
    assert _targets(hr.load_params("thesis-calibrated")) and cal["F55-range"][0] == "fitted"
    # between fitted pressures: interpolation, fitted; beyond them: a prediction
    assert cal["T31-k1"][0] == "fitted" and "interpolation" in cal["T31-k1"][1]
    assert cal["F58-ss-hi"][0] == "predicted" and "extrapolation" in cal["F58-ss-hi"][1]
    # a set that changes a fitted parameter is no longer the calibration's output
    moved = hr.load_params("thesis-calibrated").derive({"fluid.bulk_modulus": "0.9 GPa"}, name="moved")
    assert not [c for c, (b, _) in claim_bases(moved).items() if b == "fitted"]


def test_a_parameter_chosen_to_give_a_claim_makes_it_derived_and_pinned():
    ps = hr.load_params("thesis").derive(
        {
            "pump.leakage": {
                "value": hr.load_params("thesis")["pump.leakage"],
                "source": "chosen so the rise time at 6.9 MPa is 17 ms (Figure 3.7)",
            }
        },
        name="chosen",
    )
    b = claim_bases(ps)
    assert b["F37-6.9"][0] == "derived" and "pump.leakage" in b["F37-6.9"][1]
    assert claim_bases(hr.load_params("thesis"))["F37-6.9"][0] == "predicted"
    rows = {r["claim_id"]: r for r in evaluate_claims({}, "chosen", pset=ps)}
    assert "modelled input: pump.leakage" in rows["F37-6.9"]["pinned"]
    assert "modelled input" in rows["F46-none-os"]["pinned"]


# --------------------------------------------------------------------------- a wrong model scores lower
SHORT = {"pump-step": {}, "constant-load-campaign": {"ripple_check.enabled": False}, "proof-of-concept": {}}


def _campaign(pset):
    from hydrorig.experiments import load_experiment, run_experiment

    outs = {}
    for name, over in SHORT.items():
        e = load_experiment(name).shortened()
        outs[name] = run_experiment(replace(e, values={**e.values, **over}), pset, None, data="none", figures=False)
    return evaluate_claims(outs, pset.name, pset=pset)


def test_a_deliberately_wrong_set_scores_lower_on_the_same_predicted_claims():
    cal = hr.load_params("thesis-calibrated")
    g = cal.get
    wrong = cal.derive(
        {
            "fluid.bulk_modulus": g("fluid.bulk_modulus") / 2,
            "swashplate.coulomb": 2 * g("swashplate.coulomb"),
            "swashplate.viscous": 2 * g("swashplate.viscous"),
            "hydraulic_motor.coulomb": 2 * g("hydraulic_motor.coulomb"),
            "hydraulic_motor.viscous": 2 * g("hydraulic_motor.viscous"),
            "hydraulic_motor.static_friction": 2 * g("hydraulic_motor.static_friction"),
        },
        name="deliberately-wrong",
    )
    rw = {r["claim_id"]: r for r in _campaign(wrong)}
    rc = {r["claim_id"]: r for r in _campaign(cal)}
    same = [c for c, r in rw.items() if r["set_basis"] == "predicted" and CLAIMS[c]["experiment"] in SHORT]
    assert len(same) >= 15
    score = {"yes": 1.0, "partly": 0.5, "no": 0.0}
    sw = sum(score[rw[c]["verdict"]] for c in same)
    sc = sum(score[rc[c]["verdict"]] for c in same)
    assert sw < sc, (sw, sc, [(c, rw[c]["verdict"], rc[c]["verdict"]) for c in same])
    assert sum(rw[c]["verdict"] == "yes" for c in same) < sum(rc[c]["verdict"] == "yes" for c in same)


# --------------------------------------------------------------------------- observations
def test_observations_have_a_test_and_a_value_for_a_set():
    rows = C.evaluate_observations({}, "thesis")
    assert [r["obs_id"] for r in rows] == [o[0] for o in C.OBSERVATIONS]
    assert all(r["holds"] == "no" and "not measured" in r["note"] for r in rows)
    under = {
        "bypass:percent_overshoot": Series(P8, np.full(8, 20.0)),
        "no-bypass:percent_overshoot": Series(P8, np.full(8, 40.0)),
        "bypass:undershoot_percent": Series(P8, np.full(8, 9.0)),
        "no-bypass:undershoot_percent": Series(P8, np.full(8, 10.0)),
    }
    r = C.evaluate_observations({"constant-load-campaign": _outcome(under)}, "x")[0]
    assert r["holds"] == "yes" and "50 % of the overshoot" in r["note"]
    under["bypass:undershoot_percent"] = Series(P8, np.full(8, 2.0))
    assert C.evaluate_observations({"constant-load-campaign": _outcome(under)}, "x")[0]["holds"] == "no"


def test_rule_and_basis_texts_state_every_part():
    for words in (
        "25 %",
        "50 %",
        "effect",
        "1.05",
        "no difference",
        "scatter",
        "p-value",
        "at least 4",
        "caps the verdict",
        'limit-cycles counts as "no"',
        "hard stop",
        "modelled input",
    ):
        assert words in C.RULE_TEXT, words
    for words in ("derived", "fitted", "predicted", "interpolation", "headline"):
        assert words in C.BASIS_TEXT, words
    assert math.isclose(C.SAME_RISE_MS, 1.0)
