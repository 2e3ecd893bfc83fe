"""One key schema: a value is read, and refused, the same way in a parameter file, a scenario, an
experiment, a sweep axis and a calibration bound; and each bad input gives one clear error
naming the file and the key (docs/keys.md)."""

from __future__ import annotations

import math
import warnings

import pytest
from typer.testing import CliRunner

import hydrorig as hr
from hydrorig.calibration import FreeParameter, Problem, load_targets
from hydrorig.cli.main import app
from hydrorig.experiments import load_experiment
from hydrorig.experiments.spec import check_scenario_keys
from hydrorig.params import ParameterError
from hydrorig.schema import BareNumberWarning, max_motor_speed, read_bool
from hydrorig.sweep import load_sweep, run_sweep
from hydrorig.sweep.keys import check_runs

runner = CliRunner()


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v + '"'
    return repr(v)


def _section_leaf(key: str) -> tuple[str, str]:
    sec, leaf = key.split(".", 1)
    return sec, leaf


# ----------------------------------------------------------------------------- the five file kinds
# each reader writes ``key = value`` into its kind of file and returns (SI value read, the error or None)


def read_parameter_file(tmp_path, key, value):
    sec, leaf = _section_leaf(key)
    p = tmp_path / "set.toml"
    p.write_text(f'[meta]\nname = "s"\nbase = "thesis"\n[{sec}]\n{leaf} = {_toml_value(value)}\n')
    return hr.load_params(str(p))[key]


def read_scenario_file(tmp_path, key, value):
    sec, leaf = _section_leaf(key)
    p = tmp_path / "scenario.toml"
    p.write_text(
        '[scenario]\nname = "s"\nduration = "1 s"\n[command]\ntimes = ["0 s", "0.5 s"]\n'
        'values = ["40 rad/s", "100 rad/s"]\n'
        f"[{sec}]\n{leaf} = {_toml_value(value)}\n"
    )
    sc = hr.load_scenario(str(p))
    return sc.params[key] if key in sc.params.values else {"bypass.enabled": sc.bypass}[key]


EXPERIMENT = """[experiment]
name = "one-schema"
title = "t"
thesis = "Section 5.1.3"
chapter = "5"
procedure = "step-response"
[rig]
scenario.duration = "1 s"
command.times = ["0 s", "0.5 s"]
command.values = ["40 rad/s", "100 rad/s"]
{line}
[measure]
signal = "motor_speed_rad_s"
step_at = "0.5 s"
[figures]
style = "proof-of-concept"
"""


def read_experiment_file(tmp_path, key, value):
    p = tmp_path / "experiment.toml"
    p.write_text(EXPERIMENT.format(line=f"{key} = {_toml_value(value)}"))
    e = load_experiment(p)
    sc = check_scenario_keys(str(p), "rig", e.rig)  # the scenario every run starts from
    return sc.params[key] if key in sc.params.values else {"bypass.enabled": sc.bypass}[key]


def read_sweep_axis(tmp_path, key, value):
    d = {
        "sweep": {"name": "one-schema", "scenario": "standard-step"},
        "base": {"scenario.duration": "0.6 s", "command.times": ["0 s", "0.2 s"]},
        "axes": {key: [value]},
        "metrics": {"peak": "peak"},
    }
    sp = load_sweep(d, where="sweep.toml")
    bad = check_runs(sp)  # the range, as --dry-run and the real run check it
    if bad:
        raise AssertionError(bad[0][1])
    return sp.axes[0].si[0]


def read_calibration_bound(tmp_path, key, value):
    p = tmp_path / "targets.toml"
    if isinstance(value, bool) or value in ("yes", "no", "Yes", "OFF", "maybe"):  # a held value
        p.write_text(f'[fixed."{key}"]\nvalue = {_toml_value(value)}\nwhy = "test"\n')
        spec = load_targets(p)
        pb = Problem(spec, [FreeParameter("swashplate.viscous", 0.1, 0.6, "test")])
        return pb.fixed_set[key]
    p.write_text(f'[free."{key}"]\nlo = {_toml_value(value)}\nhi = "20 MPa"\nwhy = "test"\n')
    return load_targets(p).free[0].lo


READERS = {
    "parameter file": read_parameter_file,
    "scenario": read_scenario_file,
    "experiment": read_experiment_file,
    "sweep axis": read_sweep_axis,
    "calibration bound": read_calibration_bound,
}


def _outcome(reader, tmp_path, key, value):
    try:
        return ("ok", reader(tmp_path, key, value))
    except ParameterError as exc:
        return ("refused", exc.problem, exc.allowed, str(exc))
    except AssertionError as exc:  # a sweep run refused when built (--dry-run)
        return ("refused-run", str(exc))


READ_CASES = [  # key, value as written, SI value read
    ("relief.rv1_setting", "13.8 MPa", 13.8e6),
    ("relief.rv1_setting", "2000 psi", 2000 * 6894.757293168361),
    ("relief.rv1_setting", 13.8e6, 13.8e6),
    ("amplifier.voltage_limited", "yes", "yes"),
    ("amplifier.voltage_limited", "Yes", "yes"),
    ("amplifier.voltage_limited", "OFF", "no"),
    ("amplifier.voltage_limited", True, "yes"),
    ("amplifier.voltage_limited", False, "no"),
]


@pytest.mark.parametrize("kind", list(READERS))
@pytest.mark.parametrize("key,value,si", READ_CASES)
def test_a_value_is_read_the_same_way_in_every_file_kind(tmp_path, kind, key, value, si):
    if kind == "calibration bound" and key == "relief.rv1_setting" and si > 20e6:
        pytest.skip("above the bound's hi")
    out = _outcome(READERS[kind], tmp_path, key, value)
    assert out[0] == "ok", out
    assert out[1] == (pytest.approx(si, rel=1e-12) if isinstance(si, float) else si)


REFUSE_CASES = [  # key, value, words of the problem, the allowed text
    (
        "relief.rv1_setting",
        "13.8 MPascal",
        "unknown unit 'MPascal'",
        "a quantity convertible to Pa: a value in (0, 70] MPa",
    ),
    (
        "relief.rv1_setting",
        "13.8 l/min",
        "cannot be converted to 'Pa'",
        "a quantity convertible to Pa: a value in (0, 70] MPa",
    ),
    ("relief.rv1_setting", "80 MPa", "out of range", "a value in (0, 70] MPa"),
    ("relief.rv1_setting", "inf MPa", "not finite", "a value in (0, 70] MPa"),
    ("relief.rv1_setting", "abc", "cannot read a number", "a quantity convertible to Pa: a value in (0, 70] MPa"),
    (
        "amplifier.voltage_limited",
        "maybe",
        "expected true or false, got 'maybe'",
        "true or false (or yes/no, on/off, any case)",
    ),
]


@pytest.mark.parametrize("key,value,words,allowed", REFUSE_CASES)
def test_a_value_is_refused_the_same_way_in_every_file_kind(tmp_path, key, value, words, allowed):
    outs = {}
    for kind, reader in READERS.items():
        if kind == "calibration bound" and value == "80 MPa":
            reader = _high_bound
        outs[kind] = _outcome(reader, tmp_path, key, value)
    for kind, out in outs.items():
        assert out[0] in ("refused", "refused-run"), (kind, out)
        if out[0] == "refused":
            assert words in out[1] and out[2] == allowed, (kind, out)
        else:  # the sweep's run error: the same text
            assert words in out[1] and f"(allowed: {allowed})" in out[1], (kind, out)
    problems = {out[1] for out in outs.values() if out[0] == "refused"}
    assert len(problems) == 1, problems  # word for word, wherever the value was written


def _high_bound(tmp_path, key, value):
    p = tmp_path / "targets.toml"
    p.write_text(f'[free."{key}"]\nlo = "13.8 MPa"\nhi = {_toml_value(value)}\nwhy = "test"\n')
    return load_targets(p).free[0].hi


@pytest.mark.parametrize("kind", ["scenario", "experiment", "sweep axis"])
@pytest.mark.parametrize(
    "value,expected",
    [("yes", True), ("No", False), ("on", True), ("OFF", False), (True, True), ("true", True), ("FALSE", False)],
)
def test_scenario_booleans_follow_the_one_rule(tmp_path, kind, value, expected):
    out = _outcome(READERS[kind], tmp_path, "bypass.enabled", value)
    assert out == ("ok", expected)
    assert read_bool(value) is expected


@pytest.mark.parametrize("value", ["maybe", "1", "0", 1, "y"])
def test_a_non_boolean_is_refused_everywhere(tmp_path, value):
    for kind in ("scenario", "experiment", "sweep axis"):
        out = _outcome(READERS[kind], tmp_path, "bypass.enabled", value)
        assert out[0] == "refused" and "expected true or false" in out[1], (kind, out)
    assert read_bool(value) is None


def test_an_experiment_boolean_field_follows_the_one_rule(tmp_path):
    text = EXPERIMENT.format(line="").replace(
        "[figures]", '[ripple_check]\nenabled = "Yes"\nwindow = ["1 s", "2 s"]\n[figures]'
    )
    p = tmp_path / "e.toml"
    p.write_text(text)
    assert load_experiment(p)["ripple_check.enabled"] is True
    p.write_text(text.replace('"Yes"', '"sometimes"'))
    with pytest.raises(ParameterError) as ei:
        load_experiment(p)
    assert ei.value.key == "ripple_check.enabled" and "true or false" in str(ei.value)


# ----------------------------------------------------------------------------- bad parameter files
def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def _refused(path_or_name, overrides=None) -> ParameterError:
    with pytest.raises(ParameterError) as ei:
        hr.load_params(str(path_or_name), overrides)
    assert "key '-'" not in str(ei.value)
    return ei.value


def test_a_cycle_of_bases_is_one_error(tmp_path):
    _write(tmp_path, "a.toml", '[meta]\nname = "a"\nbase = "b.toml"\n')
    _write(tmp_path, "b.toml", '[meta]\nname = "b"\nbase = "a.toml"\n')
    e = _refused(tmp_path / "a.toml")
    assert e.key == "meta.base" and "cycle" in e.problem
    assert "a.toml -> " in e.problem and "b.toml -> " in e.problem and "b.toml" in e.source
    _write(tmp_path, "self.toml", '[meta]\nname = "s"\nbase = "self.toml"\n')
    assert "its own base" in _refused(tmp_path / "self.toml").problem


def test_a_binary_file_or_a_folder_is_not_a_set(tmp_path):
    b = tmp_path / "set.bin"
    b.write_bytes(bytes(range(256)) * 4)
    e = _refused(b)
    assert str(b) in str(e) and "not a text file" in e.problem
    (tmp_path / "folder").mkdir()
    e = _refused(tmp_path / "folder")
    assert "folder" in str(e) and "is a folder" in e.problem and "shipped set" in e.allowed


def test_a_missing_base_names_the_file_and_meta_base(tmp_path):
    p = _write(tmp_path, "derived.toml", '[meta]\nname = "d"\nbase = "missing"\n')
    e = _refused(p)
    assert e.source == str(p) and e.key == "meta.base" and "'missing' not found" in e.problem
    assert "thesis" in e.allowed
    assert str(e).startswith(f"{p}: key 'meta.base': base 'missing' not found")


def test_a_value_table_without_value_is_missing_value(tmp_path):
    p = _write(tmp_path, "set.toml", '[meta]\nbase = "thesis"\n[pump]\nspeed = { source = "my tacho" }\n')
    e = _refused(p)
    assert e.key == "pump.speed" and "missing 'value'" in e.problem and "source" not in e.key


def test_a_typo_in_a_value_table_names_value_and_source(tmp_path):
    p = _write(tmp_path, "set.toml", '[meta]\nbase = "thesis"\n[pump]\nspeed = { value = "180 rad/s", sourc = "x" }\n')
    e = _refused(p)
    assert e.key == "pump.speed" and "unknown field 'sourc'" in e.problem and "did you mean 'source'" in e.problem
    assert "value, source" in e.allowed and str(p) in str(e)


def test_integers_must_be_integers(tmp_path):
    p = _write(tmp_path, "set.toml", '[meta]\nbase = "thesis"\n[pump]\nn_pistons = 9.5\n')
    e = _refused(p)
    assert e.key == "pump.n_pistons" and "whole number" in e.problem and e.allowed == "a whole number in [1, 99]"
    assert hr.load_params("thesis", {"pump.n_pistons": "9"})["pump.n_pistons"] == 9


def test_angle_limits_are_shown_in_degrees(tmp_path):
    p = _write(tmp_path, "set.toml", '[meta]\nbase = "thesis"\n[swashplate]\nmax_angle = "30 deg"\n')
    e = _refused(p)
    assert e.key == "swashplate.max_angle" and e.allowed == "a value in [5, 25] deg"
    e = _refused("thesis", {"swashplate.max_angle": "0.6 rad"})
    assert "34.3775 deg" in e.problem and "rad" not in e.allowed


def test_infinity_is_refused_with_a_readable_range(tmp_path):
    p = _write(tmp_path, "set.toml", '[meta]\nbase = "thesis"\n[fluid]\nbulk_modulus = "inf Pa"\n')
    e = _refused(p)
    assert e.key == "fluid.bulk_modulus" and "not finite" in e.problem
    assert e.allowed == "a value in (0, 10] GPa" and "inf" not in e.allowed
    e = _refused("thesis", {"relief.rated_flow": "-inf l/min"})
    assert "inf" not in e.allowed


def test_file_errors_never_say_key_dash(tmp_path):
    for bad in (tmp_path / "nope.toml", _write(tmp_path, "bad.toml", "[pump\nspeed = 1")):
        e = _refused(bad)
        assert str(e).startswith(f"{bad}: ") and "key '" not in str(e)
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", params=str(tmp_path / "nope.toml"))
    assert "key '-'" not in str(ei.value)


# ----------------------------------------------------------------------------- bad scenarios
def test_a_step_after_the_end_of_the_run_fails_at_load(tmp_path):
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"scenario.duration": "1 s"})
    e = ei.value
    assert "standard-step.toml" in e.source and e.key == "scenario.duration"
    assert "command.times" in str(e) and "2 s" in e.problem and "1 s" in e.problem
    res = runner.invoke(
        app, ["simulate", "standard-step", "--out", str(tmp_path / "out"), "--set", "scenario.duration=1 s"]
    )
    assert res.exit_code == 2 and "scenario.duration" in res.output and "command" in res.output


def test_a_toml_list_on_the_command_line_is_read():
    for text in ('["40 rad/s","100 rad/s"]', "[40 rad/s,100 rad/s]", "40 rad/s,100 rad/s"):
        sc = hr.load_scenario("standard-step", {"command.values": text})
        assert sc.command_values == (40.0, 100.0), text
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"command.values": '["40 rad/s",'})
    assert ei.value.key == "command.values" and 'command.values="40 rad/s,100 rad/s"' in ei.value.allowed
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"command.values": "40 rad/s,100 bar"})
    assert 'command.values="40 rad/s,100 rad/s"' in ei.value.allowed
    res = runner.invoke(app, ["simulate", "--help"])
    assert "command.values=" in " ".join(res.output.split()) and "40 rad/s,100 rad/s" in " ".join(res.output.split())


def test_backpressure_above_the_rv1_setting_names_both_keys():
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"relief.rv1_setting": "3 MPa"})
    e = ei.value
    assert (
        e.key == "relief.rv1_setting"
        and "load.backpressure = 5.18 MPa" in e.problem
        and "relief.rv1_setting = 3 MPa" in e.problem
    )
    assert e.allowed == "load.backpressure < relief.rv1_setting"
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"load.backpressure": "20.7 MPa"})
    assert ei.value.key == "load.backpressure" and "relief.rv1_setting" in str(ei.value)


def test_a_speed_command_above_what_the_pump_delivers_is_refused():
    sc = hr.load_scenario("standard-step")
    v = {**sc.params.values, "load.backpressure": sc.backpressure}
    p = sc.params
    kp = p["pump.speed"] * p["pump.n_pistons"] * p["pump.piston_area"] * p["pump.pitch_radius"] / math.pi  # Eq B.13
    lim = (
        kp * math.tan(p["swashplate.max_angle"]) - (p["pump.leakage"] + p["hydraulic_motor.leakage"]) * sc.backpressure
    ) / p["hydraulic_motor.displacement"]
    assert max_motor_speed(v) == pytest.approx(lim, rel=1e-12) and 140 < lim < 150
    hr.load_scenario("standard-step", {"command.values": f"40 rad/s,{lim * 0.999} rad/s"})
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"command.values": f"40 rad/s,{lim * 1.01} rad/s"})
    e = ei.value
    assert e.key == "command.values" and "pump can deliver" in e.problem and f"{lim:.4g} rad/s" in e.problem
    assert (
        "hydraulic_motor.displacement" in e.problem
        and "pump.speed" in e.problem
        and "swashplate.max_angle" in e.problem
    )
    with pytest.raises(ParameterError) as ei:  # the set changed: the key given is reported
        hr.load_scenario("standard-step", {"pump.speed": "100 rad/s"})
    assert ei.value.key == "pump.speed" and "command.values" in ei.value.allowed


def test_a_pump_speed_out_of_its_range_is_refused():
    with pytest.raises(ParameterError) as ei:
        hr.load_scenario("standard-step", {"pump.speed": "1e6 rad/s"})
    e = ei.value
    assert e.key == "pump.speed" and "out of range" in e.problem and e.allowed == "a value in (0, 500] rad/s"
    assert "standard-step.toml" in e.source


def test_a_bare_number_on_the_command_line_warns_its_si_unit():
    with pytest.warns(BareNumberWarning, match=r"load.backpressure = '5.18' has no unit: read as 5.18 Pa \(SI\)"):
        sc = hr.load_scenario("standard-step", {"load.backpressure": "5.18"})
    assert sc.backpressure == 5.18
    with warnings.catch_warnings():
        warnings.simplefilter("error", BareNumberWarning)
        hr.load_scenario("standard-step", {"load.backpressure": 5.18e6})  # a number (TOML, Python): SI, silent
        hr.load_scenario("standard-step", {"load.backpressure": "5.18 MPa"})
    res = runner.invoke(app, ["params", "show", "thesis", "--set", "relief.rv1_setting=20000000"])
    assert res.exit_code == 0
    lines = [ln for ln in res.output.splitlines() if "warning:" in ln]
    assert len(lines) == 1 and "relief.rv1_setting" in lines[0] and "Pa (SI)" in lines[0]


# ----------------------------------------------------------------------------- sweeps
def test_sweep_dry_run_checks_each_run_as_the_real_run_does(tmp_path):
    p = _write(
        tmp_path,
        "grid.toml",
        '[sweep]\nname = "g"\nscenario = "standard-step"\n[base]\n'
        '"scenario.duration" = "0.6 s"\n"command.times" = ["0 s", "0.2 s"]\n'
        '[axes]\n"load.backpressure" = ["25 MPa"]\n[metrics]\npeak = "peak"\n',
    )
    res = runner.invoke(app, ["sweep", str(p), "--dry-run"])
    assert res.exit_code == 2
    text = " ".join(res.output.split())
    assert "load.backpressure" in text and "out of range" in text and "a value in [0, 20.7] MPa" in text
    tab = run_sweep(p, tmp_path / "out", workers=0)  # the real run: the same error, recorded
    real = tab.column("error").to_pylist()[0]
    assert check_runs(load_sweep(p))[0][1] == real
    assert " ".join(real.split()) in text
