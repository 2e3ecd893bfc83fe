"""The shipped `thesis-calibrated` set: every deviation from `thesis` named, bounded, justified;
the measured constants untouched; the Chapter 5 step settles; the hose wall keeps the flow balance."""

import math

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.analysis import has_limit_cycle, step_metrics

# what the calibration may change (docs/calibration.md); everything else stays Appendix C / thesis
ALLOWED = {
    "fluid.bulk_modulus",
    "line.wall_compliance",
    "line.wall_lag",
    "amplifier.voltage_limit",
    "amplifier.voltage_limited",
    "amplifier.gain",
    "servo_valve.amp_gain",
    "servo_valve.natural_freq",
    "servo_valve.damping",
    "servo_valve.pilot_full_pressure",
    "amplifier.te_scale",
    "ripple.piston_per_10MPa",
}
MEASURED = (
    "swashplate.coulomb",
    "swashplate.viscous",
    "swashplate.s1",
    "swashplate.s2",
    "swashplate.kp1",
    "swashplate.kp2",
    "swashplate.pressure_torque_scale",
    "hydraulic_motor.coulomb",
    "hydraulic_motor.viscous",
    "hydraulic_motor.static_friction",
    "amplifier.te_model",
    "pump.leakage",
    "hydraulic_motor.leakage",
    "swash_controller.kp_a",
    "bypass_controller.kp",
)


@pytest.fixture(scope="module")
def cal():
    return hr.load_params("thesis-calibrated")


def _deviations(cal, thesis):
    return [
        k
        for k, v in cal.values.items()
        if (v != thesis[k] if isinstance(v, str) else not math.isclose(v, thesis[k], rel_tol=1e-12, abs_tol=0.0))
    ]


def test_every_deviation_has_a_source_bound_and_justification(cal, thesis):
    dev = _deviations(cal, thesis)
    assert dev, "the calibrated set must differ from thesis"
    assert set(dev) <= ALLOWED, set(dev) - ALLOWED
    for k in dev:
        src = cal.sources.get(k, "")
        assert src.strip() and src != thesis.sources.get(k), k
        assert "Why:" in src or "Recalibrated" in src, k
        if "calibrated by hydrorig calibrate" in src:
            assert "bound [" in src, k
    for k in MEASURED:  # measured directly by the thesis: not tuned
        assert cal[k] == thesis[k], k


def test_shipped_file_is_a_derived_set_with_a_comment_block():
    from importlib import resources

    text = (resources.files("hydrorig.params") / "data" / "thesis-calibrated.toml").read_text()
    assert 'base = "thesis"' in text
    head = text.split("[meta]")[0]
    assert head.count("\n#") >= 5 and "held out" in head


@pytest.mark.parametrize("bp", ["0 MPa", "5.18 MPa", "12.11 MPa"])
def test_standard_step_settles_without_limit_cycle(cal, bp):
    for by in (False, True):
        sc = hr.load_scenario("standard-step", {"load.backpressure": bp, "bypass.enabled": by}, params=cal)
        r = hr.simulate(sc)
        w = r["motor_speed_rad_s"]
        assert not has_limit_cycle(r.t, w, 3.0, 4.0).flag, (bp, by)
        m = step_metrics(r.t, w, 2.0, final_window=(3.0, 4.0), initial=40.0)
        assert m.final == pytest.approx(100.0, abs=3.0), (bp, by)


def test_flow_balance_with_the_hose_wall(cal):
    sc = hr.load_scenario("standard-step", {"load.backpressure": "5.18 MPa", "bypass.enabled": True}, params=cal)
    r = hr.simulate(sc)
    v = r.volumes
    p = r["pump_pressure_Pa"]
    vol = cal["pump.volume"] + cal["hydraulic_motor.volume"]
    compress = (vol / cal["fluid.bulk_modulus"] + cal["line.wall_compliance"]) * (p[-1] - p[0])  # both ends settled
    out = v["motor"] + v["bypass"] + v["leak"] + v["relief"] - v["cavitation"] + compress
    assert v["pump"] == pytest.approx(out, rel=2e-3)


def test_shipped_calibration_under_the_report_rules(tmp_path):
    """What `thesis-calibrated` achieves under the report's rules (docs/report.md): >= 70 % of all claims and >= 60 %
    of the prediction claims "yes", the rise time falling with pressure (F38-trend, F55-trend, exact p < 0.05),
    steady efficiency falling with pressure, no limit cycle in the constant-load campaign.  The bypass's halving of
    the overshoot (F54-half), judged on its effect at every backpressure, is "partly": the set removes 35-46 % of the
    overshoot (published: about 50 %), within 25 % of the effect at 4 of the 8 backpressures and within 50 % at all;
    so the targets' "published trends" is not met by this set (docs/report.md, targets)."""
    from hydrorig.report.reproduce import reproduce

    res = reproduce(tmp_path, ["thesis-calibrated"], data="none")
    rows = {r["claim_id"]: r for r in res.rows}
    yes = [r for r in rows.values() if r["verdict"] == "yes"]
    pred = [r for r in rows.values() if r["basis"] == "prediction"]
    assert len(yes) >= 0.70 * len(rows)
    assert sum(r["verdict"] == "yes" for r in pred) >= 0.60 * len(pred)
    for cid in ("F38-trend", "F55-trend"):
        assert rows[cid]["verdict"] == "yes", rows[cid]
    assert rows["F54-half"]["verdict"] == "partly", rows["F54-half"]
    assert "4 of 8 points yes, 4 partly" in rows["F54-half"]["note"]
    eff = [float(rows[c]["simulated"]) for c in ("F58-ss-lo", "F58-ss-mid", "F58-ss-hi")]
    assert eff[0] > eff[1] > eff[2]
    cl = res.outcomes["thesis-calibrated"]["constant-load-campaign"]
    for name in ("no-bypass:limit_cycle", "bypass:limit_cycle"):
        assert not np.any(np.asarray(cl.series[name].y, float) > 0.5), name
