"""Rig logs in: CSV and NI TDMS through a column mapping; one clear error per bad file."""

import math

import numpy as np
import pytest

from hydrorig.io import DataError, parse_mapping, read_log, write_log_csv

FIELDS = {"t": "s", "angle": "rad", "pressure": "Pa", "torque": "N*m"}


def _csv(path, n=50):
    t = np.arange(n) * 1e-3
    write_log_csv(
        path,
        {"Time": t, "RVIT": np.linspace(1, 19, n), "P1": np.full(n, 6.9), "I_brush": np.full(n, 2.0)},
        {"Time": "s", "RVIT": "deg", "P1": "MPa", "I_brush": "A"},
    )
    return t


def test_csv_mapping_units_and_factor(tmp_path):
    path = tmp_path / "ramp.csv"
    t = _csv(path)
    d = read_log(path, FIELDS, ["t=Time", "angle=RVIT", "pressure=P1", "torque=I_brush[A]*0.28[N*m/A]"])
    assert d["t"] == pytest.approx(t)
    assert d["angle"][0] == pytest.approx(math.radians(1.0))  # header unit [deg] used
    assert d["pressure"][0] == pytest.approx(6.9e6)  # [MPa] -> Pa
    assert d["torque"][0] == pytest.approx(0.56)  # 2 A x 0.28 N m/A
    assert d.sources["torque"] == "I_brush[A]*0.28[N*m/A]"
    # an explicit unit in the mapping overrides the header's; comma-separated items work too
    d2 = read_log(path, {"t": "s", "angle": "rad"}, ["t=Time,angle=RVIT[rad]"])
    assert d2["angle"][0] == pytest.approx(1.0)


def test_parse_mapping_rejects_garbage():
    with pytest.raises(DataError, match="FIELD=COLUMN"):
        parse_mapping(["angle"])
    m = parse_mapping({"angle": "RVIT[deg]"})
    assert m["angle"].column == "RVIT" and m["angle"].unit == "deg"


def test_missing_column_names_file_and_column(tmp_path):
    path = tmp_path / "ramp.csv"
    _csv(path)
    with pytest.raises(DataError) as e:
        read_log(path, FIELDS, ["t=Time", "angle=RVIT", "pressure=P1"])  # torque not mapped, not present
    msg = str(e.value)
    assert str(path) in msg and "'torque'" in msg and "columns in the file" in msg
    assert msg.count("\n") == 0
    with pytest.raises(DataError) as e:
        read_log(path, FIELDS, ["t=Time", "angle=RVT", "pressure=P1", "torque=I_brush"])
    assert "'RVT'" in str(e.value) and "did you mean 'RVIT" in str(e.value)


def test_bad_rows(tmp_path):
    p = tmp_path / "nan.csv"
    p.write_text("t,x\n0,1\n0.001,\n0.002,3\n")
    with pytest.raises(DataError, match="'x': NaN or empty value at data row 2"):
        read_log(p, {"t": "s", "x": ""}, ["x=x"])
    p.write_text("t,x\n0,1\n0.001,abc\n0.002,3\n")
    with pytest.raises(DataError, match="not a number at line 3"):
        read_log(p, {"t": "s", "x": ""}, ["x=x"])
    p.write_text("t,x\n0,1\n0.002,2\n0.001,3\n")
    with pytest.raises(DataError, match="'t': time does not increase"):
        read_log(p, {"t": "s", "x": ""}, ["x=x"])
    p.write_text("t,x\n0,1\n0.001,2\n")
    with pytest.raises(DataError, match="too few points"):
        read_log(p, {"t": "s", "x": ""}, ["x=x"])
    with pytest.raises(DataError, match="file not found"):
        read_log(tmp_path / "none.csv", {"t": "s"})


def test_unknown_unit_and_field(tmp_path):
    path = tmp_path / "ramp.csv"
    _csv(path)
    with pytest.raises(DataError, match="'RVIT': unit 'furlong'"):
        read_log(path, {"t": "s", "angle": "rad"}, ["t=Time", "angle=RVIT[furlong]"])
    with pytest.raises(DataError, match="does not use"):
        read_log(path, {"t": "s", "angle": "rad"}, ["t=Time", "speed=RVIT"])


def test_tdms_channels_and_waveform_time(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    path = tmp_path / "log.tdms"
    n = 40
    props = {"wf_increment": 1e-3, "wf_start_offset": 0.0, "unit_string": "deg"}
    with TdmsWriter(str(path)) as w:
        w.write_segment(
            [
                ChannelObject("Pump", "RVIT", np.linspace(2, 14, n), properties=props),
                ChannelObject("Pump", "P1", np.full(n, 3.45), properties={"wf_increment": 1e-3, "unit_string": "MPa"}),
                ChannelObject("Motor", "P1", np.zeros(n), properties={"wf_increment": 1e-3}),
            ]
        )
    d = read_log(path, {"t": "s", "angle": "rad", "pressure": "Pa"}, ["angle=Pump/RVIT", "pressure=Pump/P1"])
    assert d["t"][1] == pytest.approx(1e-3) and d["t"].size == n  # waveform time track
    assert d["angle"][0] == pytest.approx(math.radians(2.0))  # unit_string property
    assert d["pressure"][0] == pytest.approx(3.45e6)
    # an ambiguous bare channel name is not offered; the group/channel name is
    with pytest.raises(DataError, match="'P1': missing"):
        read_log(path, {"t": "s", "pressure": "Pa"}, ["pressure=P1"])


class _Line:
    """Any object with convert/input_unit/output_unit is a calibration for @KIND (no hydrorig.identify needed)."""

    input_unit, output_unit, source = "A", "V", "current.toml"

    def convert(self, v):
        return (v - 0.1) / 0.5  # 0.5 V/A, 0.1 V offset


def test_sensor_suffix_through_a_calibration_then_a_factor(tmp_path):
    from hydrorig.io import SensorConversion

    path = tmp_path / "raw.csv"
    n = 20
    write_log_csv(path, {"Time": np.arange(n) * 1e-3, "I1": np.full(n, 1100.0)}, {"Time": "s", "I1": "mV"})
    assert isinstance(_Line(), SensorConversion)
    m = parse_mapping(["torque=I1[V]@current*0.28[N*m/A]", "t=@time"])
    assert m["torque"].sensor == "current" and m["torque"].scale == 0.28 and m["torque"].unit == "V"
    assert m["t"].column == "@time" and m["t"].sensor == ""
    d = read_log(
        path, {"t": "s", "torque": "N*m"}, ["t=Time", "torque=I1@current*0.28[N*m/A]"], sensors={"current": _Line()}
    )
    assert d["torque"][0] == pytest.approx((1.1 - 0.1) / 0.5 * 0.28)  # header mV -> V -> 2 A -> 0.56 N m
    assert d.sources["torque"] == "I1@current*0.28[N*m/A]"
    with pytest.raises(DataError, match="calibrations given: current"):
        read_log(
            path, {"t": "s", "torque": "N*m"}, ["t=Time", "torque=I1@torque-constant"], sensors={"current": _Line()}
        )
    with pytest.raises(DataError, match="cannot take"):  # A into N*m without the factor
        read_log(path, {"t": "s", "torque": "N*m"}, ["t=Time", "torque=I1@current"], sensors={"current": _Line()})
