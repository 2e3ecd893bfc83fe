"""The calibration tool on a small synthetic problem, its targets file, and its output set."""

import pytest

import hydrorig as hr
from hydrorig.calibration import (
    CalibrationError,
    FreeParameter,
    MetricTarget,
    Problem,
    TargetSpec,
    calibrate,
    load_targets,
    metric_of,
    parse_free,
)

TRUE = {"amplifier.gain": 2.5, "swashplate.viscous": 0.30}


def _targets():
    ps = hr.load_params("thesis").derive(TRUE)
    out = []
    for rel in ("1 MPa", "6.9 MPa"):
        keys = {"command.values": ["2 deg", "10 deg"], "bench.relief_setting": rel}
        r = hr.simulate(hr.load_scenario("pump-step", keys, params=ps))
        for m in ("rise_time", "percent_overshoot"):
            proto = MetricTarget(f"{m} at {rel}", "pump-step", keys, m, "swash_deg", 0.0, 0.02)
            out.append(MetricTarget(proto.name, proto.scenario, keys, m, "swash_deg", metric_of(r, proto), 0.02))
    return out


def _truth_problem(spec, free):
    """The problem, and the unit vector of the truth (where the targets were made)."""
    pb = Problem(spec, free)
    return pb, pb.unit_of(hr.load_params("thesis").derive(TRUE))


def test_synthetic_two_parameter_problem_is_recovered():
    spec = TargetSpec(metrics=_targets(), maxiter=6, popsize=6, seed=3)
    free = [
        parse_free("amplifier.gain[1.5 A/V:4 A/V]", why="test"),
        parse_free("swashplate.viscous[0.1:0.6]", why="test"),
    ]
    res = calibrate(spec, free, workers=2)
    v = res.values()
    assert v["amplifier.gain"] == pytest.approx(TRUE["amplifier.gain"], rel=0.05)
    assert v["swashplate.viscous"] == pytest.approx(TRUE["swashplate.viscous"], rel=0.05)
    assert res.after.misfit < 0.05 * res.before.misfit
    # the known optimum: zero misfit at the truth (the targets were made there), and the fit
    # closer to it than a 5 % miss of either parameter
    pb, u_true = _truth_problem(spec, free)
    assert pb.evaluate(u_true).misfit == pytest.approx(0.0, abs=1e-12)
    for f in free:
        for k in (0.95, 1.05):
            miss = pb.unit_of(hr.load_params("thesis").derive({**TRUE, f.key: TRUE[f.key] * k}))
            assert res.after.misfit < pb.evaluate(miss).misfit, (f.key, k)
    assert [s.key for s in res.sensitivities] == ["amplifier.gain", "swashplate.viscous"]
    text = res.to_toml("synthetic")
    assert 'base = "thesis"' in text and "bound [1.5 A/V, 4 A/V]" in text and "Why: test" in text
    assert res.evaluations > 20 and {s["stage"] for s in res.stages} == {"global", "local"}


def test_one_parameter_known_optimum_in_process():
    """The amplifier gain held at the truth ([fixed]), the viscous friction alone free and
    started far from the truth (0.55 against 0.30): the fit lands on the truth."""
    spec = TargetSpec(
        metrics=[t for t in _targets() if "6.9" in t.name],
        maxiter=4,
        popsize=5,
        seed=1,
        fixed={"amplifier.gain": {"value": TRUE["amplifier.gain"], "why": "test"}},
    )
    free = [FreeParameter("swashplate.viscous", 0.1, 0.6, "test")]
    res = calibrate(spec, free, workers=1, start=hr.load_params("thesis").derive({"swashplate.viscous": 0.55}))
    assert res.values()["swashplate.viscous"] == pytest.approx(TRUE["swashplate.viscous"], rel=0.01)
    assert res.pset["amplifier.gain"] == pytest.approx(TRUE["amplifier.gain"])  # held, not fitted
    pb, u_true = _truth_problem(spec, free)
    assert pb.evaluate(u_true).misfit == pytest.approx(0.0, abs=1e-12)
    # the targets pin the parameter: 10 % off the truth costs a misfit of order one or more
    for k in (0.9, 1.1):
        off = pb.unit_of(hr.load_params("thesis").derive({"swashplate.viscous": TRUE["swashplate.viscous"] * k}))
        assert pb.evaluate(off).misfit > 1.0
    assert res.before.misfit > 1.0 and res.after.misfit < 1e-2


def test_parse_free_and_bad_targets(tmp_path):
    f = parse_free("fluid.bulk_modulus[0.5 GPa:1.45 GPa]")
    assert (f.lo, f.hi) == (pytest.approx(0.5e9), pytest.approx(1.45e9))
    assert parse_free("line.wall_lag[log:2 ms:40 ms]").log
    with pytest.raises(CalibrationError, match="fluid.bulk_modulu"):
        parse_free("fluid.bulk_modulu[0.5 GPa:1 GPa]")
    with pytest.raises(CalibrationError, match="lo < hi"):
        parse_free("fluid.bulk_modulus[1 GPa:0.5 GPa]")
    with pytest.raises(CalibrationError, match="allowed"):
        parse_free("relief.override[0:0.9]")
    p = tmp_path / "t.toml"
    p.write_text('[calibration]\nbase = "thesis"\nmaxiterr = 3\n')
    with pytest.raises(CalibrationError, match="calibration.maxiterr"):
        load_targets(p)
    p.write_text('[fixed]\n"amplifier.voltage_limited" = { value = "yes" }\n')
    with pytest.raises(CalibrationError, match="justification"):
        load_targets(p)
    p.write_text('[[target]]\nname = "x"\nmetric = "rise"\nvalue = 1\n')
    with pytest.raises(CalibrationError, match="unknown metric"):
        load_targets(p)


def test_shipped_targets_file_parses():
    from importlib import resources

    path = resources.files("hydrorig.calibration") / "data" / "thesis-calibration.toml"
    spec = load_targets(str(path))
    assert spec.uses_claims and spec.basis == ("prediction",) and len(spec.free) >= 3
    assert all(f.why for f in spec.free) and all(v["why"] for v in spec.fixed.values())
    # the held-out points are not fitted: no pressure is in both splits
    for name, opts in spec.holdout_experiments.items():
        assert not set(opts["points"]) & set(spec.experiments[name]["points"])


def test_split_judges_a_trend_only_on_three_points():
    """A trend over a pressure range is judged in a split only when three of the split's points
    lie in the range: F38-trend (0-6.9 MPa) is fitted (0, 3.45, 6.9 MPa) and not held out
    (1.725, 5.175 MPa only); F39-trend (0-13.8 MPa) is both."""
    from importlib import resources

    from hydrorig.calibration import Problem

    spec = load_targets(str(resources.files("hydrorig.calibration") / "data" / "thesis-calibration.toml"))
    pb = Problem(spec)
    claims = {c["claim_id"]: c for c in pb.claims()}
    assert pb.in_split(claims["F38-trend"], "fit") and not pb.in_split(claims["F38-trend"], "holdout")
    assert pb.in_split(claims["F39-trend"], "fit") and pb.in_split(claims["F39-trend"], "holdout")
    assert pb.in_split(claims["F52-rise"], "holdout") != pb.in_split(claims["F52-rise"], "fit")  # 5.18 MPa


def test_cli_calibrate_writes_a_loadable_set(tmp_path):
    from typer.testing import CliRunner

    from hydrorig.cli.main import app

    t = tmp_path / "targets.toml"
    t.write_text("""[calibration]
base = "thesis"
maxiter = 1
popsize = 5

[[target]]
name = "pump step rise at 6.9 MPa"
scenario = "pump-step"
set = { "command.values" = ["2 deg", "10 deg"], "bench.relief_setting" = "6.9 MPa" }
metric = "rise_time"
column = "swash_deg"
value = "12 ms"
tolerance = 0.05
""")
    out = tmp_path / "mine.toml"
    res = CliRunner().invoke(
        app,
        [
            "calibrate",
            "--targets",
            str(t),
            "--free",
            "swashplate.viscous[0.1:0.6]",
            "--out",
            str(out),
            "--no-local",
            "-j",
            "1",
            "--report",
            str(tmp_path / "s.json"),
        ],
    )
    assert res.exit_code == 0, res.output
    s = hr.load_params(str(out))
    assert (
        0.1 <= s["swashplate.viscous"] <= 0.6
        and "bound [0.1 N*m*s/rad, 0.6 N*m*s/rad]" in s.sources["swashplate.viscous"]
    )
    bad = CliRunner().invoke(
        app, ["calibrate", "--targets", str(t), "--free", "swashplate.viscos[0.1:0.6]", "--out", str(out)]
    )
    assert bad.exit_code == 2 and "swashplate.viscos" in bad.output
