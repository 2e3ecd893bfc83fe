"""``hydrorig tune ...``: tables printed, CSVs with the documented column names (docs/tuning.md)."""

import csv

import pytest
from typer.testing import CliRunner

from hydrorig.cli.main import app

runner = CliRunner()


def read(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_critical_gain_csv(tmp_path):
    out = tmp_path / "cg.csv"
    res = runner.invoke(app, ["tune", "critical-gain", "--pressures", "0,6.9", "--method", "both", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rows = read(out)
    assert list(rows[0])[:6] == ["pressure_MPa", "method", "kcr", "freq_Hz", "kcr_thesis", "freq_Hz_thesis"]
    assert [r["method"] for r in rows] == ["linearize", "simulate", "linearize", "simulate"]
    assert float(rows[0]["kcr_thesis"]) == 0.14 and float(rows[2]["freq_Hz_thesis"]) == 29.5
    assert float(rows[0]["kcr"]) == pytest.approx(0.14, rel=0.04)


def test_critical_gain_bad_pressures(tmp_path):
    res = runner.invoke(app, ["tune", "critical-gain", "--pressures", "0:30:1", "-o", str(tmp_path / "x.csv")])
    assert res.exit_code == 2
    assert not (tmp_path / "x.csv").exists()


def test_zn_default_reproduces_tables(tmp_path):
    out = tmp_path / "zn.csv"
    res = runner.invoke(app, ["tune", "zn", "-o", str(out)])
    assert res.exit_code == 0, res.output
    rows = read(out)
    assert list(rows[0])[:4] == ["pressure_MPa", "kp", "ki", "kd"]
    pid3 = next(r for r in rows if r["controller"] == "PID 3")
    assert float(pid3["ki"]) == pytest.approx(10.56, rel=0.02)
    assert float(pid3["ki_thesis"]) == 10.56
    assert any(r["controller"] == "bypass PID" and float(r["ki"]) == pytest.approx(0.72) for r in rows)


def test_schedule_writes_designs_and_toml(tmp_path, pset):
    out, toml = tmp_path / "s.csv", tmp_path / "s.toml"
    res = runner.invoke(app, ["tune", "schedule", "-o", str(out), "--toml", str(toml)])
    assert res.exit_code == 0, res.output
    assert "swash_controller.kp_a=" in res.output
    assert list(read(out)[0])[:4] == ["pressure_MPa", "kp", "ki", "kd"]
    assert 'kp_a = { value = "0.0806' in toml.read_text()


def test_te_and_bypass(tmp_path):
    res = runner.invoke(app, ["tune", "te", "-o", str(tmp_path / "te.csv")])
    assert res.exit_code == 0, res.output
    rows = read(tmp_path / "te.csv")
    assert len(rows) == 9 and float(rows[-1]["te_thesis_s"]) == 0.00094
    res = runner.invoke(app, ["tune", "bypass", "--method", "linearize", "-o", str(tmp_path / "b.csv"),
                              "--designs-out", str(tmp_path / "bd.csv")])
    assert res.exit_code == 0, res.output
    b = read(tmp_path / "b.csv")
    assert float(b[0]["kcr_thesis"]) == 0.021 and 0.005 < float(b[0]["kcr"]) < 0.015
    assert [r["controller"] for r in read(tmp_path / "bd.csv")] == ["P", "PI", "PID"]
