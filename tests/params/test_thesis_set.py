"""The shipped `thesis` set is Appendix C literally (SI after conversion), and round-trips."""

import math

import pytest

import hydrorig as hr
from hydrorig.params import SPECS

APPENDIX_C = {  # key: (value, unit as printed in Appendix C, factor to SI)
    "servo_valve.amp_gain": 9.82e-3,
    "servo_valve.flow_gain": 0.028,
    "servo_valve.damping": 1.2,
    "servo_valve.natural_freq": 220,
    "hydraulic_motor.displacement": 2.38e-6,
    "hydraulic_motor.inertia": 0.0016,
    "hydraulic_motor.leakage": 2.0e-13,
    "hydraulic_motor.viscous": 0.044,
    "hydraulic_motor.coulomb": 2.14,
    "hydraulic_motor.volume": 2.4e-4,
    "dc_motor.resistance": 4.83,
    "dc_motor.inductance": 0.0332,
    "dc_motor.torque_constant": 2.27,
    "dc_motor.back_emf": 2.27,
    "dc_motor.inertia": 1.4e-3,
    "dc_motor.viscous": 1.43e-3,
    "pump.speed": 183.3,
    "pump.n_pistons": 9,
    "pump.piston_area": 83.5e-6,
    "swashplate.viscous": 0.28,
    "pump.pitch_radius": 0.0224,
    "fluid.bulk_modulus": 1.45e9,
    "pump.leakage": 4.3e-13,
    "pump.volume": 3e-5,
    "swashplate.inertia": 1.06e-3,
    "swashplate.s1": 0.096,
    "swashplate.s2": 2.36,
    "swashplate.kp1": 7.46e-7,
    "swashplate.kp2": 8.3e-7,
    "swashplate.coulomb": 0.36,
}


def test_thesis_set_is_appendix_c(thesis):
    for key, v in APPENDIX_C.items():
        assert thesis[key] == pytest.approx(v, rel=1e-12), key
    assert thesis["swashplate.max_angle"] == pytest.approx(math.radians(20))
    assert thesis["swash_controller.kp_a"] == pytest.approx(0.0777 * 180 / math.pi)  # V/deg -> V/rad
    assert thesis["swash_controller.kp_b"] == pytest.approx(0.142e-6)  # 1/MPa -> 1/Pa


def test_every_value_cites_a_source(thesis):
    assert set(thesis.values) == set(SPECS)
    for key in SPECS:
        assert thesis.sources.get(key, "").strip(), key


def test_round_trip_through_toml(tmp_path, thesis):
    path = tmp_path / "copy.toml"
    path.write_text(thesis.to_toml())
    again = hr.load_params(str(path))
    for key, v in thesis.values.items():
        if isinstance(v, str):
            assert again[key] == v
        else:
            assert again[key] == pytest.approx(v, rel=1e-9), key


def test_derived_set_overrides_a_few_values(tmp_path, thesis):
    path = tmp_path / "mine.toml"
    path.write_text(
        '[meta]\nname = "mine"\nbase = "thesis"\n[fluid]\nbulk_modulus = { value = "1.0 GPa", source = "my hoses" }\n'
        '[relief]\nrated_flow = "19 l/min"\n'
    )
    p = hr.load_params(str(path))
    assert p["fluid.bulk_modulus"] == pytest.approx(1.0e9)
    assert p["relief.rated_flow"] == pytest.approx(19e-3 / 60)
    assert p.sources["fluid.bulk_modulus"] == "my hoses"
    assert p["pump.speed"] == thesis["pump.speed"]
    q = thesis.derive({"swashplate.coulomb": "0.4 N*m"})
    assert q["swashplate.coulomb"] == pytest.approx(0.4) and thesis["swashplate.coulomb"] == pytest.approx(0.36)
