"""Every bad-input case of a parameter or scenario file gives ONE clear error naming the
file, the key and what is allowed."""

import pytest

import hydrorig as hr
from hydrorig.params import ParameterError


def _derived(tmp_path, body: str, name="bad.toml"):
    path = tmp_path / name
    path.write_text('[meta]\nname = "bad"\nbase = "thesis"\n' + body)
    return str(path)


CASES = [
    ('[fluid]\nbulk_modulous = "1.4 GPa"\n', "fluid.bulk_modulous", "unknown key"),
    ('[fluid]\nbulk_modulus = "1.4 GPascal"\n', "fluid.bulk_modulus", "unknown unit"),
    ('[fluid]\nbulk_modulus = "1.4 m/s"\n', "fluid.bulk_modulus", "cannot be converted"),
    ('[fluid]\nbulk_modulus = "abc"\n', "fluid.bulk_modulus", "cannot read"),
    ("[fluid]\nbulk_modulus = 0\n", "fluid.bulk_modulus", "out of range"),
    ('[hydraulic_motor]\nvolume = "-2.4e-4 m^3"\n', "hydraulic_motor.volume", "out of range"),
    ('[swashplate]\ninertia = "-1e-3 kg*m^2"\n', "swashplate.inertia", "out of range"),
    ('[swashplate]\nmax_angle = "30 deg"\n', "swashplate.max_angle", "out of range"),
    ("[pump]\nspeed = nan\n", "pump.speed", "not finite"),
    ("[pump]\nspeed = inf\n", "pump.speed", "not finite"),
    ("[swash_controller]\nkp_a = 0.0777\n", "swash_controller.kp_a", "bare number"),
    ('[amplifier]\nmode = "torque"\n', "amplifier.mode", "not a valid choice"),
]


@pytest.mark.parametrize("body,key,problem", CASES)
def test_bad_parameter_file(tmp_path, body, key, problem):
    path = _derived(tmp_path, body)
    with pytest.raises(ParameterError) as e:
        hr.load_params(path)
    msg = str(e.value)
    assert "bad.toml" in msg and key in msg and problem in msg
    assert "allowed" in msg or "did you mean" in msg or "keys of" in msg


def test_missing_key_in_a_complete_set(tmp_path, thesis):
    text = thesis.to_toml().replace('\nvolume = { value = "3e-05 m^3"', "\n#")
    path = tmp_path / "incomplete.toml"
    path.write_text(text)
    with pytest.raises(ParameterError) as e:
        hr.load_params(str(path))
    assert "pump.volume" in str(e.value) and "missing" in str(e.value) and "incomplete.toml" in str(e.value)


def test_unknown_key_suggests_the_right_one(tmp_path):
    with pytest.raises(ParameterError) as e:
        hr.load_params(_derived(tmp_path, "[fluid]\nbulk_modulous = 1e9\n"))
    assert "fluid.bulk_modulus" in str(e.value)


SCENARIO_CASES = [
    ({"load.backpressure": "6.9 bananas"}, "load.backpressure", "unknown unit"),
    ({"load.backpressure": "6.9 l/min"}, "load.backpressure", "cannot be converted"),
    ({"load.backpressure": "-1 MPa"}, "load.backpressure", "out of range"),
    ({"load.backpresure": "6.9 MPa"}, "load.backpresure", "unknown key"),
    ({"fluid.bulk_modulus": "0 Pa"}, "fluid.bulk_modulus", "out of range"),
    ({"command.values": ["40 rad/s"]}, "command.values", "values for"),
    ({"scenario.circuit": "pump-relief", "command.values": ["2 deg", "25 deg"]}, "command.values", "outside the stops"),
    ({"bypass.enabled": "maybe"}, "bypass.enabled", "true or false"),
]


@pytest.mark.parametrize("over,key,problem", SCENARIO_CASES)
def test_bad_scenario_override(over, key, problem):
    with pytest.raises(ParameterError) as e:
        hr.load_scenario("standard-step", over)
    msg = str(e.value)
    assert "standard-step.toml" in msg and key in msg and problem in msg


def test_bad_scenario_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text(
        '[scenario]\nname = "s"\n[command]\ntimes = ["0 s"]\nvalues = ["40 rad/s"]\n[load]\nflywheel = "heavy"\n'
    )
    with pytest.raises(ParameterError) as e:
        hr.load_scenario(str(path))
    assert "s.toml" in str(e.value) and "load.flywheel" in str(e.value)
