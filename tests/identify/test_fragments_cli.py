"""Identification output: a TOML fragment that loads as a set and as overrides on any set, with
provenance; the ``hydrorig identify`` command."""

import pytest
from typer.testing import CliRunner

import hydrorig as hr
import hydrorig.identify as idf
from hydrorig.cli.main import app


def test_fragment_loads_as_set_and_as_overrides(tmp_path):
    logs = idf.friction_test("thesis", overrides={"swashplate.coulomb": "0.4 N*m"}, measurement=idf.Measurement(seed=1))
    r = idf.identify_swashplate_friction(logs)
    path = r.write(tmp_path / "friction.toml")
    text = path.read_text()
    assert "ci95" in text and "identified: swashplate-friction" in text and "Eq B.20" in text
    s = hr.load_params(str(path))  # a set derived from thesis
    assert s["swashplate.coulomb"] == pytest.approx(0.4, rel=0.05)
    assert "95 % CI" in s.sources["swashplate.coulomb"]
    assert s["pump.speed"] == hr.load_params("thesis")["pump.speed"]
    other = hr.load_params("thesis").derive({"fluid.bulk_modulus": "1.0 GPa"})
    q = other.derive(idf.fragment_overrides(path))  # on any set
    assert q["fluid.bulk_modulus"] == pytest.approx(1.0e9) and q["swashplate.coulomb"] == pytest.approx(
        s["swashplate.coulomb"]
    )


def test_fragment_unknown_key(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[swashplate]\ncoulom = { value = "0.3 N*m" }\n')
    with pytest.raises(hr.ParameterError, match="coulom"):
        idf.fragment_overrides(p)


def test_cli_identify_simulated_and_files(tmp_path):
    runner = CliRunner()
    out = tmp_path / "motor.toml"
    res = runner.invoke(
        app, ["identify", "motor-friction", "--simulate", "--data-out", str(tmp_path), "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert out.exists() and (tmp_path / "motor.png").exists()
    assert hr.load_params(str(out))["hydraulic_motor.coulomb"] == pytest.approx(2.14, rel=0.05)
    # the same from the written log, through a mapping
    res = runner.invoke(
        app, ["identify", "motor-friction", str(tmp_path / "motor-friction.csv"), "--map", "speed=speed[rad/s]"]
    )
    assert res.exit_code == 0, res.output
    # a missing column: one clear error, exit code 2
    res = runner.invoke(
        app, ["identify", "motor-friction", str(tmp_path / "motor-friction.csv"), "--map", "speed=tacho"]
    )
    assert res.exit_code == 2 and "'tacho'" in res.output and "motor-friction.csv" in res.output
    res = runner.invoke(app, ["identify", "sensor", "pressure", "--simulate", "--out", str(tmp_path / "p.toml")])
    assert res.exit_code == 0, res.output
    assert "[sensors.pressure]" in (tmp_path / "p.toml").read_text()
