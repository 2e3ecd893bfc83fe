"""The dashboard's rig without the page: fields to scenario, the errors beside the fields, the
exported TOML files re-running to the same numbers, the decimation, the schematic."""

from __future__ import annotations

import subprocess
import sys
import xml.dom.minidom

import numpy as np
import pytest

import hydrorig as hr
from hydrorig.dashboard import export as X
from hydrorig.dashboard import model as M
from hydrorig.dashboard.schematic import schematic_svg


@pytest.fixture(scope="module")
def sets():
    return M.Sets()


def form_for(template: str, sets: M.Sets, **changes):
    f = M.template_form(template)
    f.update(M.param_form(sets.load("thesis-calibrated")))
    f["params"] = "thesis-calibrated"
    f.update(changes)
    return f


def test_the_page_runs_the_shipped_scenario_unchanged(sets):
    run = M.run(form_for("standard-step", sets), sets)
    r = hr.simulate("standard-step")
    assert np.array_equal(run.result.data, r.data)
    assert run.paired  # bypass on: the no-bypass twin ran too
    assert 0.5 < run.metrics["eta_flow_whole"] < 1.0 and 0.5 < run.metrics["eta_rel_whole"] <= 1.0
    r = hr.simulate("pump-step")
    run = M.run(form_for("pump-step", sets), sets)
    assert np.array_equal(run.result.data, r.data)


@pytest.mark.parametrize("template", list(M.TEMPLATES))
def test_every_scenario_runs_and_draws(template, sets):
    run = M.run(form_for(template, sets), sets)
    assert run.result.t.size > 100
    drawn = M.draw(run, None)
    xml.dom.minidom.parseString(drawn["svg"])
    assert len(drawn["plot"]["t"]) == len(drawn["plot"]["motor_speed_rad_s"]) <= 2 * M.BUCKETS + 4
    if template == "sine-disturbance":
        sc = run.built.scenario
        assert sc.command_kind == "source-speed" and sc.sine[0] != 0 and sc.sine[1] == 5.0


@pytest.mark.parametrize("circuit", ["valve-bench", "motor-needle", "full-accumulator"])
def test_each_circuit_gets_commands_that_fit(circuit, sets):
    f = form_for("standard-step", sets, circuit=circuit, **M.circuit_defaults(circuit))
    run = M.run(f, sets)
    assert run.built.scenario.circuit == circuit
    col, *_ = run.primary
    x = run.result[col]
    assert np.ptp(x) > 0  # the command moved the bench
    xml.dom.minidom.parseString(M.draw(run, None)["svg"])


def cli_message(overrides: dict) -> str:
    """What ``hydrorig simulate standard-step --set ...`` says about ``overrides``."""
    with pytest.raises(hr.ParameterError) as exc:
        hr.load_scenario("standard-step", overrides)
    return str(exc.value)


@pytest.mark.parametrize(
    "changes, field, key, value",
    [
        ({"kp_a": "0.08"}, "kp_a", "swash_controller.kp_a", "0.08"),
        ({"bypass_kp": "1 V"}, "bypass_kp", "bypass_controller.kp", "1 V"),
        ({"cmd_at": "two seconds"}, "cmd_at", "command.times", None),
        ({"duration": "0 s"}, "duration", "scenario.duration", "0 s"),
        ({"sine_frequency": "900 Hz"}, None, "command.sine_frequency", "900 Hz"),
        ({"overrides": "load.backpressure=30 MPa"}, "overrides", "load.backpressure", "30 MPa"),
        ({"overrides": "fluid.bulk_modulu=1 GPa"}, "overrides", "fluid.bulk_modulu", "1 GPa"),
    ],
)
def test_a_bad_field_gets_the_set_error_text(changes, field, key, value, sets):
    f = form_for("standard-step", sets, **changes)
    if key == "command.sine_frequency":
        f = form_for("sine-disturbance", sets, **changes)
        field = "sine_frequency"
    with pytest.raises(M.FieldError) as exc:
        M.build(f, sets)
    assert exc.value.field == field
    assert f"key '{key}'" in exc.value.message
    if value is not None:
        assert exc.value.message == cli_message({key: value})


def test_bad_lines_and_files(sets, tmp_path):
    from hydrorig.cli.common import parse_sets

    with pytest.raises(M.FieldError) as exc:
        M.build(form_for("standard-step", sets, overrides="fluid.bulk_modulus"), sets)
    with pytest.raises(Exception) as cli:
        parse_sets(["fluid.bulk_modulus"])
    assert exc.value.field == "overrides" and exc.value.message == cli.value.message
    with pytest.raises(M.FieldError) as exc:
        M.build(form_for("standard-step", sets, params="file", params_file=str(tmp_path / "nope.toml")), sets)
    assert exc.value.field == "params_file" and "file not found" in exc.value.message
    with pytest.raises(M.FieldError) as exc:
        M.build(form_for("profile", sets, points="0 s, 40 rad/s\n1 s"), sets)
    assert exc.value.field == "points" and "line 2" in exc.value.message


def rerun(tmp_path, run: M.Run) -> tuple[str, str]:
    """The run's CSV as the page exports it and as ``hydrorig simulate`` writes it from the exported files."""
    scen = tmp_path / f"{run.built.scenario.name}.toml"
    pars = tmp_path / X.PARAMS_FILE
    scen.write_text(X.scenario_toml(run.built))
    pars.write_text(X.params_toml(run.built))
    page = X.run_bytes(run, "csv").decode()
    out = tmp_path / "out"
    p = subprocess.run(
        [
            sys.executable,
            "-m",
            "hydrorig.cli.main",
            "simulate",
            str(scen),
            "--params",
            str(pars),
            "--out",
            str(out),
            "--format",
            "csv",
            "--no-plot",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    return page, (out / f"{scen.stem}.csv").read_text()


def test_exported_files_rerun_exactly(sets, tmp_path):
    f = form_for(
        "profile",
        sets,
        kp_b="0.15 1/MPa",
        bypass_ki="0.5 V/(rad/s)/s",
        pressure=7.25,
        flywheel=True,
        overrides="hydraulic_motor.coulomb=0.5 N*m\nsolver.delay_samples=1",
    )
    run = M.run(f, sets)
    page, again = rerun(tmp_path, run)
    assert page == again
    text = X.params_toml(run.built)
    assert 'base = "thesis-calibrated"' in text and "kp_b" in text and "coulomb" in text
    assert "kp_a" not in text  # a field left as the set has it changes nothing


def test_a_set_from_a_file_exports_with_its_path_as_base(sets, tmp_path):
    own = tmp_path / "mine.toml"
    own.write_text('[meta]\nname = "mine"\nbase = "thesis"\n[fluid]\nbulk_modulus = "1.1 GPa"\n')
    f = form_for("standard-step", sets, params="file", params_file=str(own), bypass=False)
    f.update(M.param_form(sets.load(str(own))))
    run = M.run(f, sets)
    assert run.built.scenario.params["fluid.bulk_modulus"] == pytest.approx(1.1e9)
    assert f'base = "{own.resolve()}"' in X.params_toml(run.built)
    (tmp_path / "x").mkdir()
    page, again = rerun(tmp_path / "x", run)
    assert page == again


def test_decimation_keeps_every_extreme_and_a_zoom_is_full_resolution():
    t = np.arange(40001) * 1e-3
    y = np.sin(2 * np.pi * 3 * t) + (t > 20) * 5.0
    y[12345] = 9.0  # a one-sample spike
    d = M.decimate(t, {"y": y})
    assert len(d["t"]) == len(d["y"]) <= 2 * M.BUCKETS + 4
    assert d["y"].max() == 9.0 and d["y"].min() == y.min()
    assert d["t"][0] == t[0] and d["t"][-1] == t[-1] and np.all(np.diff(d["t"]) >= 0)
    z = M.decimate(t, {"y": y}, window=(12.3, 12.4))
    inside = (z["t"] >= 12.3) & (z["t"] <= 12.4)
    assert np.array_equal(z["t"][inside], t[(t >= 12.3) & (t <= 12.4)])  # every sample in the zoom
    assert len(z["t"]) < t.size // 10


def test_the_schematic_draws_the_bypass_open_closed_and_off():
    end = {"pump_pressure_Pa": 8.19e6, "motor_speed_rad_s": 100.0, "valve_cmd": 0.0, "bypass_flow_m3_s": 0.0}
    closed = schematic_svg("full", end, bypass=True)
    opened = schematic_svg("full", {**end, "valve_cmd": 1.5, "bypass_flow_m3_s": 1e-4}, bypass=True)
    off = schematic_svg("full", end, bypass=False)
    for s in (closed, opened, off):
        xml.dom.minidom.parseString(s)
    assert "hr-valve-closed" in closed and ">closed<" in closed
    assert "hr-valve-open" in opened and ">open<" in opened and "6 l/min" in opened
    assert "bypass off" in off
    assert "P = 8.19 MPa" in closed and "ω = 100 rad/s" in closed
    bench = schematic_svg("pump-relief", end, pressure_value=6.9)
    assert "relief 6.9 MPa" in bench and "motor" not in bench


def test_cli_refuses_a_bad_set_before_serving():
    p = subprocess.run(
        [sys.executable, "-m", "hydrorig.cli.main", "dashboard", "--params", "no-such-set", "--no-browser"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 2
    assert "no-such-set" in p.stderr and "thesis-calibrated" in p.stderr
