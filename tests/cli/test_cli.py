from typer.testing import CliRunner

from hydrorig.cli.main import app

runner = CliRunner()


def test_simulate_writes_data_and_plot(tmp_path):
    res = runner.invoke(
        app, ["simulate", "pump-step", "--out", str(tmp_path), "--set", "bench.relief_setting=3.45 MPa"]
    )
    assert res.exit_code == 0, res.output
    for ext in ("csv", "parquet", "png"):
        assert (tmp_path / f"pump-step.{ext}").exists()


def test_bad_set_names_the_key(tmp_path):
    res = runner.invoke(
        app, ["simulate", "standard-step", "--out", str(tmp_path), "--set", "load.backpressure=6.9 MPascal"]
    )
    assert res.exit_code == 2
    assert "load.backpressure" in res.output
    assert not any(tmp_path.iterdir())


def test_params_show():
    res = runner.invoke(app, ["params", "show", "thesis"])
    assert res.exit_code == 0
    assert "Appendix C" in res.output and "pump.speed" in res.output
