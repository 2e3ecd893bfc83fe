"""MATLAB .mat export: Result.write_mat equals write_csv column by column, with the units struct;
`simulate --format`, experiment data and kept sweep series as .mat."""

import numpy as np
import pyarrow.parquet as pq
import pytest

import hydrorig as hr

#: the unit of each result column, as the column's name says (SI; the two angle columns in degrees)
UNITS = {
    "t_s": "s",
    "swash_deg": "deg",
    "swash_cmd_deg": "deg",
    "dc_current_A": "A",
    "pump_pressure_Pa": "Pa",
    "motor_speed_rad_s": "rad/s",
    "speed_cmd_rad_s": "rad/s",
    "pump_flow_m3_s": "m^3/s",
    "motor_flow_m3_s": "m^3/s",
    "bypass_flow_m3_s": "m^3/s",
    "leak_flow_m3_s": "m^3/s",
    "relief_flow_m3_s": "m^3/s",
    "cavitation_flow_m3_s": "m^3/s",
    "valve_cmd": "V",
    "dc_cmd_V": "V",
    "valve_spool_m3_s": "m^3/s",
    "swash_rate_rad_s": "rad/s",
    "motor_angle_rad": "rad",
    "bypass_integrator_V": "V",
    "motor_speed_meas_rad_s": "rad/s",
}


def _read_csv(path):
    header = path.read_text().splitlines()[0].split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


@pytest.mark.parametrize("extra", [False, True])
def test_mat_equals_csv_column_by_column(tmp_path, extra):
    from scipy.io import loadmat

    r = hr.simulate("standard-step", overrides={"scenario.duration": "0.5 s", "command.times": ["0 s", "0.1 s"]})
    r.write_csv(tmp_path / "a.csv", extra=extra)
    r.write_mat(tmp_path / "a.mat", extra=extra)
    header, data = _read_csv(tmp_path / "a.csv")
    m = loadmat(tmp_path / "a.mat", simplify_cells=True)
    assert list(m["columns"]) == header  # the cell array, in file order
    assert set(m) - {"__header__", "__version__", "__globals__"} == set(header) | {"units", "columns", "meta"}
    for j, name in enumerate(header):
        v = np.asarray(m[name], float).ravel()
        assert v.shape == (data.shape[0],), name
        np.testing.assert_allclose(v, data[:, j], rtol=1e-8, atol=1e-300, err_msg=name)  # CSV keeps 9 digits
    assert m["units"] == {c: UNITS[c] for c in header}
    assert m["meta"] == {"scenario": "standard-step", "params": "thesis-calibrated"}
    assert not list(tmp_path.glob(".*tmp"))
    raw = loadmat(tmp_path / "a.mat")  # MATLAB's shapes: column vectors
    assert raw["t_s"].shape == (data.shape[0], 1)


def test_mat_failed_write_leaves_the_old_file(tmp_path):
    from hydrorig.io import write_mat

    target = tmp_path / "keep.mat"
    target.write_bytes(b"old")
    with pytest.raises(ValueError, match="MATLAB variable"):
        write_mat(target, {"t_s": np.zeros(3), "2bad": np.zeros(3)})
    with pytest.raises(ValueError, match="different lengths"):
        write_mat(target, {"t_s": np.zeros(3), "x": np.zeros(4)})
    assert target.read_bytes() == b"old" and not list(tmp_path.glob(".*tmp"))


def test_simulate_writes_mat_with_format(tmp_path):
    from scipy.io import loadmat
    from typer.testing import CliRunner

    from hydrorig.cli.main import app

    res = CliRunner().invoke(app, ["simulate", "pump-step", "--out", str(tmp_path), "--format", "csv,mat", "--no-plot"])
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pump-step.csv", "pump-step.mat"]
    header, data = _read_csv(tmp_path / "pump-step.csv")
    m = loadmat(tmp_path / "pump-step.mat", simplify_cells=True)
    np.testing.assert_allclose(m["swash_deg"], data[:, header.index("swash_deg")], rtol=1e-8)
    bad = CliRunner().invoke(app, ["simulate", "pump-step", "--out", str(tmp_path / "b"), "--format", "csv,xlsx"])
    assert bad.exit_code == 2 and "xlsx" in bad.output and not (tmp_path / "b").exists()


def test_experiment_and_sweep_series_as_mat(tmp_path):
    from scipy.io import loadmat

    from hydrorig.experiments import run_experiment
    from hydrorig.sweep import run_sweep

    o = run_experiment("pump-step", "thesis-calibrated", tmp_path / "e", quick=True, data="parquet,mat", figures=False)
    mats = sorted(p for p in o.data_files if p.suffix == ".mat")
    assert mats and len(mats) == sum(1 for p in o.data_files if p.suffix == ".parquet")
    m = loadmat(mats[0], simplify_cells=True)
    t = pq.read_table(mats[0].with_suffix(".parquet"))
    assert list(m["columns"]) == t.column_names
    np.testing.assert_array_equal(m["swash_deg"], t["swash_deg"].to_numpy())
    sweep = {
        "sweep": {
            "name": "mat-series",
            "scenario": "pump-step",
            "keep_series": True,
            "series_columns": ["swash_deg", "pump_pressure_Pa"],
            "series_format": ["parquet", "mat"],
        },
        "base": {"scenario.duration": "0.6 s"},
        "axes": {"bench.relief_setting": ["3.45 MPa", "6.9 MPa"]},
        "metrics": {"peak": {"recipe": "max", "column": "pump_pressure_Pa"}},
    }
    tab = run_sweep(sweep, tmp_path / "s", workers=0)
    for rid in tab.column("run_id").to_pylist():
        m = loadmat(tmp_path / "s" / "series" / f"{rid}.mat", simplify_cells=True)
        p = pq.read_table(tmp_path / "s" / "series" / f"{rid}.parquet")
        assert list(m["columns"]) == ["t_s", "swash_deg", "pump_pressure_Pa"] == p.column_names
        np.testing.assert_array_equal(m["pump_pressure_Pa"], p["pump_pressure_Pa"].to_numpy())
        assert m["units"] == {"t_s": "s", "swash_deg": "deg", "pump_pressure_Pa": "Pa"}
        assert m["meta"]["params"] == "thesis-calibrated"
