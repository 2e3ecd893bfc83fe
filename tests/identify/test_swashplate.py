"""Swashplate friction (Eq B.20) and pressure/rotation torques (Eqs B.21-B.23): round trips on the
virtual rig with Appendix A sensor noise, the thesis's Table B.1, and bad data."""

import math

import numpy as np
import pytest

import hydrorig.identify as idf
from hydrorig.io import DataLog

TRUE_FRICTION = {"swashplate.coulomb": "0.45 N*m", "swashplate.viscous": "0.20 N*m*s/rad"}
TRUE_TORQUES = {
    "swashplate.s1": "0.15 N*m",
    "swashplate.s2": "2.0 N*m/rad",
    "swashplate.kp1": "6.0e-7 N*m/Pa",
    "swashplate.kp2": "9.5e-7 N*m/(Pa*rad)",
}


@pytest.fixture(scope="module")
def friction_other():
    logs = idf.friction_test("thesis", overrides=TRUE_FRICTION, measurement=idf.Measurement(seed=3))
    return idf.identify_swashplate_friction(logs)


def test_friction_round_trip_other_parameters(friction_other):
    r = friction_other
    assert r["coulomb"].value == pytest.approx(0.45, rel=0.05)
    assert r["viscous"].value == pytest.approx(0.20, rel=0.05)
    assert r["coulomb"].lo < r["coulomb"].value < r["coulomb"].hi
    assert r["coulomb"].key == "swashplate.coulomb" and r["viscous"].key == "swashplate.viscous"


def test_friction_thesis_values(tmp_path):
    logs = idf.friction_test("thesis", out_dir=tmp_path)  # written as CSV, read back by path
    r = idf.identify_swashplate_friction(sorted(str(p) for p in tmp_path.glob("*.csv")), figure=tmp_path / "b6.png")
    assert r["coulomb"].value == pytest.approx(0.36, rel=0.05)  # Appendix C / Figure B.6
    assert r["viscous"].value == pytest.approx(0.28, rel=0.05)
    assert r.figure.exists() and r.figure.stat().st_size > 1000
    assert len(logs) == 5 and len(r.files) == 5


def test_pressure_torque_round_trip_other_parameters(friction_other):
    logs = idf.pressure_torque_test(
        "thesis", overrides={**TRUE_TORQUES, **TRUE_FRICTION}, measurement=idf.Measurement(seed=4)
    )
    r = idf.identify_pressure_torque(logs, friction=friction_other)
    assert r["s1"].value == pytest.approx(0.15, abs=0.03)
    assert r["s2"].value == pytest.approx(2.0, rel=0.10)
    assert r["kp1"].value == pytest.approx(6.0e-7, rel=0.10)
    assert r["kp2"].value == pytest.approx(9.5e-7, rel=0.10)
    # the re-gridded torque-pressure curves (Figure B.9): one line per grid angle
    assert len(r.details["lines"]) == 17


def test_pressure_torque_thesis_gives_table_b1(tmp_path):
    logs = idf.pressure_torque_test("thesis", measurement=idf.Measurement(seed=5))
    r = idf.identify_pressure_torque(logs, figure=tmp_path / "b9.png")
    assert r["s1"].value == pytest.approx(0.096, abs=0.03)
    assert r["s2"].value == pytest.approx(2.36, rel=0.10)
    assert r["kp1"].value == pytest.approx(7.46e-7, rel=0.10)
    assert r["kp2"].value == pytest.approx(8.3e-7, rel=0.10)
    assert (tmp_path / "b9.png").exists()


def _ramp_log(speed_profile, path="accel.csv"):
    t = np.arange(0, 4.0, 1e-3)
    th = np.cumsum(speed_profile(t)) * 1e-3 + math.radians(1)
    n = t.size
    return DataLog(
        path,
        {"t": t, "angle": th, "torque": np.full(n, 0.4), "pressure": np.full(n, 3e5)},
        {"t": "t", "angle": "angle", "torque": "torque", "pressure": "pressure"},
    )


def test_ramp_without_constant_speed_is_rejected():
    # accelerating through the window, then back: never a constant speed (Eq B.20 needs zero acceleration)
    def w(t):
        return np.where(t < 2.0, 0.05 + 0.2 * t, -(0.05 + 0.2 * (t - 2.0)))

    with pytest.raises(idf.IdentificationError, match="never reaches a constant speed"):
        idf.identify_swashplate_friction([_ramp_log(w)] * 2)


def test_too_few_speeds_is_rejected():
    logs = idf.friction_test("thesis", speeds=[10.0], measurement=idf.Measurement(noise=False))
    with pytest.raises(idf.IdentificationError, match="too few points: 1 ramp speed"):
        idf.identify_swashplate_friction(logs)


def test_missing_column_is_one_clear_error(tmp_path):
    idf.friction_test("thesis", speeds=[5.0], out_dir=tmp_path)
    f = next(tmp_path.glob("*.csv"))
    from hydrorig.io import DataError

    with pytest.raises(DataError) as e:
        idf.identify_swashplate_friction([f], mapping=["torque=I_brush[A]*0.28[N*m/A]"])
    assert str(f) in str(e.value) and "'I_brush'" in str(e.value)
