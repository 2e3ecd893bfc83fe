"""``hydrorig sweep``: runs a file, resumes, reports a bad file in one line (exit 2)."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from hydrorig.cli.main import app

SPEC = """
[sweep]
name = "cli-grid"
scenario = "standard-step"
[base]
"scenario.duration" = "0.6 s"
"command.times" = ["0 s", "0.2 s"]
[axes]
"load.backpressure" = ["2 MPa", "4 MPa", "25 MPa"]
[metrics]
overshoot = "percent_overshoot"
"""

runner = CliRunner()


def test_cli_runs_and_resumes(tmp_path):
    spec = tmp_path / "grid.toml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "0", "--quiet"])
    assert res.exit_code == 1, res.output  # a run failed: the sweep says so in its status
    assert "3 runs: 3 run now, 0 already done; 2 ok, 1 failed" in " ".join(res.output.split())
    assert "1 run failed" in res.output
    assert "out of range" in res.output
    assert (out / "results.parquet").exists() and (out / "sweep.toml").read_text() == SPEC
    summary = json.loads((out / "summary.json").read_text())
    assert summary["total"] == 3 and summary["failed"] == 1
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(out), "--workers", "0", "--quiet"])
    assert res.exit_code == 1, res.output
    assert "0 run now, 3 already done" in " ".join(res.output.split())


def test_cli_bad_file_one_line_exit_2(tmp_path):
    spec = tmp_path / "bad.toml"
    spec.write_text(SPEC.replace('"load.backpressure" = ["2 MPa"', '"load.backpressure" = ["2 kg"'))
    res = runner.invoke(app, ["sweep", str(spec), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    lines = [l for l in res.output.splitlines() if l.strip()]
    text = " ".join(res.output.split())
    assert "bad.toml" in text and "axes.load.backpressure" in text and "Pa" in text
    assert len(" ".join(lines)) < 400
    assert not (tmp_path / "out").exists()


def test_cli_list_and_dry_run(tmp_path):
    res = runner.invoke(app, ["sweep", "--list"])
    assert res.exit_code == 0 and "constant-load-campaign" in res.output
    res = runner.invoke(app, ["sweep", "constant-load-campaign", "--dry-run"])
    assert res.exit_code == 0 and "48 runs" in res.output
