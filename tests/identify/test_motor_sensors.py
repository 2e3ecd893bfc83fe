"""Motor friction from the needle-valve test (Section D.2, Figure D.3) and the sensor
calibrations of Appendix A: round trips with Appendix A noise, and bad data."""

import numpy as np
import pytest

import hydrorig.identify as idf
from hydrorig.io import DataLog

DM = 2.38e-6


def test_motor_friction_round_trip_other_parameters():
    over = {
        "hydraulic_motor.static_friction": "3.8 N*m",
        "hydraulic_motor.coulomb": "2.5 N*m",
        "hydraulic_motor.viscous": "0.06 N*m*s/rad",
    }
    r = idf.identify_motor_friction(
        idf.motor_friction_test("thesis", overrides=over, measurement=idf.Measurement(seed=2))
    )
    assert r["static_friction"].value == pytest.approx(3.8, rel=0.05)
    assert r["coulomb"].value == pytest.approx(2.5, rel=0.05)
    assert r["viscous"].value == pytest.approx(0.06, rel=0.05)
    assert len(r.details["peaks_Pa"]) == 3  # one break-away per cycle (step 6)
    assert set(r.details["branches"]) == {"opening", "closing"}  # the hysteresis branches of Figure D.3


def test_motor_friction_thesis_values(tmp_path):
    logs = idf.motor_friction_test("thesis", out_dir=tmp_path)
    r = idf.identify_motor_friction([str(tmp_path / "motor-friction.csv")], figure=tmp_path / "d3.png")
    assert r["static_friction"].value == pytest.approx(3.28, rel=0.05)  # Section D.2
    assert r["coulomb"].value == pytest.approx(2.14, rel=0.05)
    assert r["viscous"].value == pytest.approx(0.044, rel=0.05)
    assert r["coulomb_pressure"].value == pytest.approx(0.9e6, rel=0.05)  # Figure D.3: about 0.9 MPa
    assert r["pressure_viscous"].value == pytest.approx(18700, rel=0.05)  # 18700 Pa s/rad
    assert (tmp_path / "d3.png").exists() and len(logs) == 1


def test_motor_never_fast_or_never_starting_is_rejected():
    t = np.arange(0, 5, 1e-3)
    log = DataLog(
        "slow.csv",
        {"t": t, "pressure": np.full(t.size, 1e6), "speed": np.full(t.size, 3.0)},
        {"t": "t", "pressure": "P", "speed": "w"},
    )
    with pytest.raises(idf.IdentificationError, match="never turns fast enough"):
        idf.identify_motor_friction(log)


@pytest.mark.parametrize("kind", ["daq-input", "angle", "pressure", "tachometer", "current"])
def test_linear_calibrations(kind):
    k = idf.SENSOR_KINDS[kind]
    slope = 1.03 * k.slope
    r = idf.identify_sensor(idf.sensor_calibration_test(kind, slope=slope, offset=0.02, seed=4), kind)
    assert r["slope"].lo <= slope <= r["slope"].hi or r["slope"].value == pytest.approx(slope, rel=0.01)
    assert r["slope"].value == pytest.approx(slope, rel=0.02)
    assert r["scatter"].value <= 1.5 * k.scatter  # the residual scatter of Appendix A


def test_flowmeter_eq_a1_and_torque_constant(tmp_path):
    r = idf.identify_sensor(
        idf.sensor_calibration_test("flowmeter", slope=18.0, seed=1), "flowmeter", figure=tmp_path / "a7.png"
    )
    assert r["q_fs"].value == pytest.approx(18.0, rel=0.02)  # Eq A.1: Q = sqrt(V/V_fs) Q_fs
    r = idf.identify_sensor(idf.sensor_calibration_test("torque-constant", seed=2), "torque-constant")
    assert r["kt"].value == pytest.approx(0.28, rel=0.03)  # Appendix A.7
    text = idf.sensor_fragment(r)
    assert "[sensors.torque-constant]" in text and "ci95" in text


def test_sensor_too_few_points(tmp_path):
    p = tmp_path / "cal.csv"
    p.write_text("reference,output\n1,0.5\n2,1.0\n")
    from hydrorig.io import DataError

    with pytest.raises(DataError, match="too few points"):
        idf.identify_sensor([p], "current")
