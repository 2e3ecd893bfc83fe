"""Raw-voltage rig logs read through the sensor calibrations of Appendix A: the
``[sensors.KIND]`` fragments of ``identify_sensor`` loaded by ``load_sensor_calibrations``,
``FIELD=COLUMN[V]@KIND`` in a column mapping, ``sensors=`` / ``--sensors`` on the procedures."""

import math

import numpy as np
import pytest
from typer.testing import CliRunner

import hydrorig as hr
import hydrorig.identify as idf
from hydrorig.cli.main import app
from hydrorig.identify import IdentificationError, SensorCalibration, load_sensor_calibrations
from hydrorig.io import DataError, SensorConversion, read_columns, read_log, write_log_csv

# the rig's RVIT and pressure transducer: off their nominal 0.125 V/deg and 5 V / 20.7 MPa (Appendix A.2, A.3)
SLOPE, OFFSET = 0.13, 0.03  # V/deg, V
P_SLOPE, P_OFFSET = 0.25, -0.01  # V/MPa, V
NOMINAL = 0.125  # V/deg
VOLT_MAP = ["t=time", "angle=RVIT[V]@angle", "pressure=P1[V]@pressure"]


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """The friction test (Appendix B.4.1) logged in degrees, and the same logs as raw volts,
    with the two transducers' fragments from simulated calibrations of the same lines."""
    d = tmp_path_factory.mktemp("rig")
    idf.friction_test("thesis", out_dir=d / "deg")
    deg_files = sorted(str(p) for p in (d / "deg").glob("*.csv"))
    (d / "volts").mkdir()
    volt_files = []
    for f in deg_files:
        cols, units, _ = read_columns(f)
        assert units["angle"] == "deg" and units["pressure"] == "MPa"
        out = d / "volts" / f.rsplit("/", 1)[-1]
        write_log_csv(
            out,
            {
                "time": cols["t"],
                "RVIT": SLOPE * cols["angle"] + OFFSET,
                "torque": cols["torque"],
                "P1": P_SLOPE * cols["pressure"] + P_OFFSET,
            },
            {"time": "s", "RVIT": "V", "torque": "N*m", "P1": "V"},
            "raw transducer volts",
        )
        volt_files.append(str(out))
    frags = {}
    for kind, s, o, seed in (("angle", SLOPE, OFFSET, 7), ("pressure", P_SLOPE, P_OFFSET, 8)):
        cal = idf.identify_sensor(idf.sensor_calibration_test(kind, slope=s, offset=o, seed=seed), kind)
        frags[kind] = d / f"{kind}.toml"
        frags[kind].write_text(idf.sensor_fragment(cal))
    ref = idf.identify_swashplate_friction(deg_files)
    return {"dir": d, "deg": deg_files, "volts": volt_files, "frags": frags, "ref": ref}


def _err(a, b):
    return abs(a / b - 1.0)


def test_friction_from_volts_through_the_calibration(rig):
    ref = rig["ref"]
    cal = load_sensor_calibrations(list(rig["frags"].values()))
    assert set(cal) == {"angle", "pressure"}
    assert cal["angle"].slope == pytest.approx(SLOPE, rel=0.01) and cal["angle"].intercept == pytest.approx(
        OFFSET, abs=0.01
    )
    assert isinstance(cal["angle"], SensorConversion)
    r = idf.identify_swashplate_friction(rig["volts"], VOLT_MAP, sensors=cal)
    # uncalibrated: the volts read as degrees at the nominal 0.125 V/deg (speeds 4 % high)
    raw = idf.identify_swashplate_friction(rig["volts"], ["t=time", "angle=RVIT*8[deg/V]", "pressure=P1*4.14[MPa/V]"])
    e_cal = {k: _err(r[k].value, ref[k].value) for k in ("coulomb", "viscous")}
    e_raw = {k: _err(raw[k].value, ref[k].value) for k in ("coulomb", "viscous")}
    print(
        f"\nT_fc deg {ref['coulomb'].value:.5f}  volts+cal {r['coulomb'].value:.5f}  volts nominal {raw['coulomb'].value:.5f} N m"
    )
    print(
        f"B_p  deg {ref['viscous'].value:.5f}  volts+cal {r['viscous'].value:.5f}  volts nominal {raw['viscous'].value:.5f} N m s/rad"
    )
    assert e_cal["coulomb"] < 0.02 and e_cal["viscous"] < 0.02
    # without the calibration B_p is off by about the slope error (0.13 / 0.125 - 1 = 4 %)
    assert 0.025 < e_raw["viscous"] < 0.06
    assert e_raw["viscous"] > 3 * e_cal["viscous"]
    # the pressure went through its own calibration, back to Pa
    deg = read_log(rig["deg"][0], idf.FRICTION_FIELDS)
    volts = read_log(rig["volts"][0], idf.FRICTION_FIELDS, VOLT_MAP, sensors=cal)
    pc = cal["pressure"]
    expect = (P_SLOPE * deg["pressure"] / 1e6 + P_OFFSET - pc.intercept) / pc.slope * 1e6  # V -> MPa -> Pa
    np.testing.assert_allclose(volts["pressure"], expect, rtol=1e-6, atol=1.0)
    assert volts["angle"] == pytest.approx(deg["angle"], abs=math.radians(0.1))
    assert volts.sources["angle"] == "RVIT[V]@angle"


def test_flowmeter_eq_a1_exact(tmp_path):
    frag = tmp_path / "flow.toml"
    frag.write_text('[sensors.flowmeter]\nq_fs = { value = "18 l/min" }\nv_fs = { value = "5 V" }\n')
    old = tmp_path / "flow-old.toml"  # a fragment of before v_fs: V_fs in the note of q_fs
    old.write_text('[sensors.flowmeter]\nq_fs = { value = "18 l/min", note = "Eq A.1 with V_fs = 5 V" }\n')
    bare = tmp_path / "flow-bare.toml"  # no V_fs at all: 10 V
    bare.write_text('[sensors.flowmeter]\nq_fs = { value = "0.3 l/s" }\n')
    v = np.array([0.0, 0.2, 1.25, 2.5, 5.0, -0.01, 4.0])
    log = tmp_path / "flow.csv"
    write_log_csv(log, {"t": np.arange(v.size) * 0.1, "F": v * 1000.0}, {"t": "s", "F": "mV"})
    fields = {"t": "s", "flow": "m^3/s"}
    q5 = np.sqrt(np.maximum(v, 0.0) / 5.0) * 18.0 / 60000.0  # Eq A.1, l/min -> m^3/s
    for path, q in ((frag, q5), (old, q5), (bare, np.sqrt(np.maximum(v, 0.0) / 10.0) * 18.0 / 60000.0)):
        cal = load_sensor_calibrations(path)
        d = read_log(log, fields, ["flow=F@flowmeter"], sensors=cal)  # the header's mV -> the calibration's V
        np.testing.assert_allclose(d["flow"], q, rtol=1e-12, atol=0)
    c = load_sensor_calibrations(frag)["flowmeter"]
    assert (c.q_fs, c.v_fs, c.input_unit, c.output_unit) == (18.0, 5.0, "l/min", "V")
    assert c.convert(c.output(np.array([3.0, 9.0]))) == pytest.approx([3.0, 9.0])
    # the fragment of identify_sensor round-trips, with its V_fs
    ident = idf.identify_sensor(idf.sensor_calibration_test("flowmeter", slope=18.0, seed=1), "flowmeter", v_fs=8.0)
    (tmp_path / "id.toml").write_text(idf.sensor_fragment(ident))
    c = load_sensor_calibrations(tmp_path / "id.toml")["flowmeter"]
    assert c.v_fs == 8.0 and c.q_fs == pytest.approx(ident["q_fs"].value, rel=1e-7)


def test_linear_kinds_and_legacy_units(tmp_path):
    # units are converted (V/rad -> V/deg, mV -> V); fragments written before the ratio units
    # were bracketed ("V/rad/s", "A/N*m") still load
    p = tmp_path / "s.toml"
    p.write_text(
        '[sensors.angle]\nslope = { value = "7.16197 V/rad" }\nintercept = "20 mV"\n'
        '[sensors.tachometer]\nslope = { value = "0.0321 V/rad/s" }\nintercept = { value = "0 V" }\n'
        '[sensors.torque-constant]\nslope = { value = "3.5 A/N*m" }\nintercept = { value = "0.1 A" }\n'
    )
    c = load_sensor_calibrations(p)
    assert c["angle"].slope == pytest.approx(0.125, rel=1e-5) and c["angle"].intercept == pytest.approx(0.02)
    assert c["angle"].convert(np.array([2.52])) == pytest.approx([20.0], rel=1e-5)
    assert c["tachometer"].slope == pytest.approx(0.0321)
    assert c["torque-constant"].convert(np.array([0.8])) == pytest.approx([0.2])  # (0.8 A - 0.1 A) / 3.5 A/(N m)
    r = idf.identify_sensor(idf.sensor_calibration_test("tachometer", seed=3), "tachometer")
    (tmp_path / "t.toml").write_text(idf.sensor_fragment(r))
    assert load_sensor_calibrations(tmp_path / "t.toml")["tachometer"].slope == pytest.approx(
        r["slope"].value, rel=1e-7
    )


def _frag(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_fragment_errors_name_file_and_key(tmp_path):
    good = _frag(
        tmp_path, "angle.toml", '[sensors.angle]\nslope = { value = "0.125 V/deg" }\nintercept = { value = "0 V" }\n'
    )
    cases = [
        (
            "nosensors.toml",
            '[meta]\nname = "x"\n[swashplate]\ncoulomb = { value = "0.3 N*m" }\n',
            "sensors",
            "no [sensors.KIND] table",
        ),
        (
            "zero.toml",
            '[sensors.angle]\nslope = { value = "0 V/deg" }\nintercept = { value = "0 V" }\n',
            "sensors.angle.slope",
            "zero",
        ),
        (
            "unit.toml",
            '[sensors.angle]\nslope = { value = "0.125 furlong" }\nintercept = { value = "0 V" }\n',
            "sensors.angle.slope",
            "furlong",
        ),
        (
            "dim.toml",
            '[sensors.angle]\nslope = { value = "0.125 V/MPa" }\nintercept = { value = "0 V" }\n',
            "sensors.angle.slope",
            "V/deg",
        ),
        (
            "bare.toml",
            '[sensors.angle]\nslope = 0.125\nintercept = { value = "0 V" }\n',
            "sensors.angle.slope",
            "no unit",
        ),
        ("noicpt.toml", '[sensors.angle]\nslope = { value = "0.125 V/deg" }\n', "sensors.angle.intercept", "missing"),
        ("kind.toml", '[sensors.rvit]\nslope = { value = "0.125 V/deg" }\n', "sensors.rvit", "unknown sensor kind"),
        ("flow.toml", '[sensors.flowmeter]\nq_fs = { value = "0 l/min" }\n', "sensors.flowmeter.q_fs", "> 0"),
        ("bad.toml", "[sensors.angle\n", "file", "not valid TOML"),
    ]
    for name, text, key, what in cases:
        p = _frag(tmp_path, name, text)
        with pytest.raises(IdentificationError) as e:
            load_sensor_calibrations([p])
        msg = str(e.value)
        assert msg.startswith(f"{p}: {key}:") and what in msg and "\n" not in msg, msg
    with pytest.raises(IdentificationError, match="file not found"):
        load_sensor_calibrations([tmp_path / "none.toml"])
    dup = _frag(tmp_path, "angle2.toml", good.read_text())
    with pytest.raises(IdentificationError) as e:
        load_sensor_calibrations([good, dup])
    assert str(e.value).startswith(f"{dup}: sensors.angle:") and f"calibrated already in {good}" in str(e.value)


def test_mapping_errors_name_file_and_item(tmp_path):
    log = tmp_path / "raw.csv"
    n = 30
    write_log_csv(
        log,
        {"t": np.arange(n) * 1e-3, "RVIT": np.linspace(0.2, 2.4, n), "P": np.full(n, 20.0)},
        {"t": "s", "RVIT": "V", "P": "bar"},
    )
    cal = {"angle": SensorCalibration("angle", "deg", "V", slope=0.125, intercept=0.0, source="angle.toml")}
    fields = {"t": "s", "angle": "rad", "pressure": "Pa"}
    # @KIND without a calibration for KIND: names the file, the --map item and the kinds given
    with pytest.raises(DataError) as e:
        read_log(log, fields, ["angle=RVIT[V]@angle", "pressure=P[V]@pressure"], sensors=cal)
    msg = str(e.value)
    assert str(log) in msg and "--map pressure=P[V]@pressure" in msg and "no calibration for sensor 'pressure'" in msg
    assert "calibrations given: angle" in msg and "--sensors" in msg
    with pytest.raises(DataError, match="no sensor calibrations given"):
        read_log(log, fields, ["angle=RVIT@angle"])
    # a column in bar through the RVIT calibration (output in V)
    with pytest.raises(DataError) as e:
        read_log(log, {"t": "s", "angle": "rad"}, ["angle=P@angle"], sensors=cal)
    msg = str(e.value)
    assert str(log) in msg and "column 'P'" in msg and "'bar'" in msg and "angle.toml" in msg and "in V" in msg
    # the calibration gives degrees; the field wants pascals
    with pytest.raises(DataError, match="gives deg, which field 'pressure' cannot take"):
        read_log(log, fields, ["angle=RVIT[V]@angle", "pressure=RVIT[V]@angle"], sensors=cal)
    # @KIND goes before a factor
    with pytest.raises(DataError, match="before a factor"):
        read_log(log, fields, ["angle=RVIT[V]*2@angle"], sensors=cal)
    d = read_log(log, fields, ["angle=RVIT[V]@angle", "pressure=P[bar]"], sensors=cal)
    assert d["angle"] == pytest.approx(np.radians(np.linspace(0.2, 2.4, n) / 0.125))


def test_cli_friction_from_volts_with_sensors(rig, tmp_path):
    runner = CliRunner()
    out = tmp_path / "friction.toml"
    frags = [str(rig["frags"]["angle"]), str(rig["frags"]["pressure"])]
    args = ["identify", "swashplate-friction", *rig["volts"], *sum((["--map", m] for m in VOLT_MAP), [])]
    res = runner.invoke(
        app,
        args + ["--sensors", frags[0], "--sensors", frags[1], "--out", str(out), "--figure", str(tmp_path / "f.png")],
    )
    assert res.exit_code == 0, res.output
    s = hr.load_params(str(out))
    assert s["swashplate.coulomb"] == pytest.approx(rig["ref"]["coulomb"].value, rel=0.02)
    assert s["swashplate.viscous"] == pytest.approx(rig["ref"]["viscous"].value, rel=0.02)
    # without --sensors: one clear error, exit code 2
    res = runner.invoke(app, args + ["--out", str(tmp_path / "x.toml")])
    assert res.exit_code == 2 and "no calibration for sensor" in res.output and "--sensors" in res.output
    assert not (tmp_path / "x.toml").exists()
    # a fragment that is not a sensor fragment
    res = runner.invoke(app, args + ["--sensors", str(out)])
    assert res.exit_code == 2 and "friction.toml" in res.output and "sensors" in res.output


def _to_volts(src, dst, lines):
    """Rewrite a virtual-rig CSV: each column in ``lines`` (name -> (new name, V per unit, V offset)) as raw volts."""
    cols, units, _ = read_columns(src)
    sig, un = {"time": cols["t"]}, {"time": "s"}
    for name in [k for k in cols if "[" not in k and k != "t"]:
        new, s, o = lines.get(name, (name, None, None))
        sig[new] = cols[name] if s is None else s * cols[name] + o
        un[new] = units.get(name, "") if s is None else "V"
    write_log_csv(dst, sig, un)
    return str(dst)


def test_pressure_torque_and_motor_friction_read_volts(tmp_path):
    exact = {
        "angle": SensorCalibration("angle", "deg", "V", slope=SLOPE, intercept=OFFSET),
        "pressure": SensorCalibration("pressure", "MPa", "V", slope=P_SLOPE, intercept=P_OFFSET),
        "tachometer": SensorCalibration("tachometer", "rad/s", "V", slope=0.0321, intercept=0.004),
    }
    idf.pressure_torque_test(
        "thesis", pressures=(0.0, 3.45, 6.9), angles=(1.0, 8.0), speed=2.0, out_dir=tmp_path / "pt"
    )
    deg = sorted(str(p) for p in (tmp_path / "pt").glob("*.csv"))
    volts = [
        _to_volts(
            f, tmp_path / f"pt-{i}.csv", {"angle": ("RVIT", SLOPE, OFFSET), "pressure": ("P1", P_SLOPE, P_OFFSET)}
        )
        for i, f in enumerate(deg)
    ]
    grid = (3.0, 4.0, 5.0, 6.0)
    ref = idf.identify_pressure_torque(deg, grid=grid)
    r = idf.identify_pressure_torque(volts, VOLT_MAP, grid=grid, sensors=exact)
    for k in ("s1", "s2", "kp1", "kp2"):
        assert r[k].value == pytest.approx(ref[k].value, rel=1e-4), k
    idf.motor_friction_test("thesis", cycles=2, out_dir=tmp_path / "m")
    mv = _to_volts(
        tmp_path / "m" / "motor-friction.csv",
        tmp_path / "m-volts.csv",
        {"pressure": ("P2", P_SLOPE, P_OFFSET), "speed": ("Tach", 0.0321, 0.004)},
    )
    ref = idf.identify_motor_friction(str(tmp_path / "m" / "motor-friction.csv"))
    r = idf.identify_motor_friction(
        mv, ["t=time", "pressure=P2[V]@pressure", "speed=Tach[V]@tachometer"], sensors=exact
    )
    for k in ("static_friction", "coulomb", "viscous"):
        assert r[k].value == pytest.approx(ref[k].value, rel=1e-4), k
