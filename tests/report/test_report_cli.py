"""The CLI: experiment list/run, reproduce, and a bad experiment file's one clear error."""

from typer.testing import CliRunner

from hydrorig.cli.main import app

runner = CliRunner()


def test_experiment_list():
    res = runner.invoke(app, ["experiment", "list"])
    assert res.exit_code == 0, res.output
    for n in ("critical-gain-sweep", "constant-load-campaign", "inertial-load-campaign"):
        assert n in res.output


def test_experiment_run_quick(tmp_path):
    res = runner.invoke(app, ["experiment", "run", "pump-step", "--quick", "--data", "none", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "pump-step" / "metrics.csv").exists()
    assert (tmp_path / "pump-step" / "figure-3-8.png").exists()
    assert "rise_time_ms" in res.output


def test_bad_experiment_file_one_clear_error(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        '[experiment]\nname = "x"\ntitle = "x"\nthesis = "x"\nchapter = "3"\nprocedure = "model-constants"\n'
        '[pump]\nfull_stroke = "20 furlongs"\n'
    )
    res = runner.invoke(app, ["experiment", "run", str(bad), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert str(bad) in res.output and "pump.full_stroke" in res.output
    assert not (tmp_path / "o").exists()


def test_reproduce_quick_subset(tmp_path):
    res = runner.invoke(
        app,
        [
            "reproduce",
            "--params",
            "thesis",
            "--experiment",
            "model-constants",
            "--quick",
            "--data",
            "none",
            "--out",
            str(tmp_path),
        ],
    )
    assert res.exit_code == 0, res.output
    assert (tmp_path / "report.html").exists() and (tmp_path / "claims.csv").exists()
    assert "thesis" in res.output


def test_reproduce_bad_set_name(tmp_path):
    res = runner.invoke(app, ["reproduce", "--params", "no-such-set", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "no-such-set" in res.output
