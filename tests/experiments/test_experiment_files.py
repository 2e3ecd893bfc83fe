"""Every shipped experiment file validates; a bad file gives one clear error (file, key)."""

import math

import pytest

from hydrorig.experiments import ExperimentError, load_experiment, shipped_experiments
from hydrorig.experiments.procedures import PROCEDURES

SPEC_ROWS = [
    "critical-gain-sweep",
    "pump-steady-ramp",
    "pump-step",
    "servo-valve-step",
    "bypass-controller-comparison",
    "proof-of-concept",
    "constant-load-campaign",
    "ripple-spectrum",
    "inertial-load-campaign",
]


def test_one_file_per_spec_experiment_row():
    names = shipped_experiments()
    for n in SPEC_ROWS:
        assert n in names
    assert names[0] == "model-constants"


@pytest.mark.parametrize("name", shipped_experiments())
def test_shipped_file_validates(name):
    e = load_experiment(name)
    assert e.name == name
    assert e.procedure in PROCEDURES
    assert e.thesis and e.title and e.description
    assert e.chapter in ("B", "3", "4", "5")
    assert len(e.seeds) == e.repeats >= 1
    assert all(math.isfinite(p) for p in e.points)
    q = e.shortened()
    assert q.quick and len(q.points) <= max(len(e.points), 1) and q.repeats <= e.repeats


def test_pump_step_reads_like_the_thesis():
    e = load_experiment("pump-step")
    assert e.points_key == "bench.relief_setting"
    assert e.points[0] == 0.0 and e.points[-1] == pytest.approx(13.8e6)
    assert e.repeats == 3 and e.seeds == (1, 2, 3)
    assert e["measure.step_at"] == pytest.approx(0.5)
    assert e.rig["command.values"] == ["2 deg", "14 deg"]


def _write(tmp_path, text, name="bad.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = """
[experiment]
name = "my-step"
title = "t"
thesis = "Section 3.3.3"
chapter = "3"
procedure = "step-response"
[rig]
scenario.circuit = "pump-relief"
scenario.duration = "1 s"
command.times = ["0 s", "0.5 s"]
command.values = ["2 deg", "14 deg"]
[operating_points]
key = "bench.relief_setting"
values = ["3.45 MPa"]
[measure]
signal = "swash_deg"
step_at = "0.5 s"
[figures]
style = "pump-step"
"""


def test_a_user_file_loads(tmp_path):
    e = load_experiment(_write(tmp_path, GOOD, "mine.toml"))
    assert e.name == "my-step" and e.points == (3.45e6,)


@pytest.mark.parametrize(
    "change, key, words",
    [
        (('step_at = "0.5 s"', 'step_at = "0.5 parsec"'), "measure.step_at", "unit"),
        (('step_at = "0.5 s"', 'step_at = "0.5 s"\nstep_time = "1 s"'), "measure.step_time", "did you mean"),
        (('signal = "swash_deg"\n', ""), "measure.signal", "missing"),
        (('values = ["3.45 MPa"]', 'values = ["3.45 MPa", "-1 MPa"]'), "operating_points.values", "range"),
        (('scenario.duration = "1 s"', 'scenario.duraton = "1 s"'), "rig.scenario.duraton", "unknown"),
        (
            ('key = "bench.relief_setting"', 'key = "bench.relief_settin"'),
            "operating_points.key",
            "bench.relief_setting",
        ),
        (('procedure = "step-response"', 'procedure = "step-respons"'), "experiment.procedure", "choice"),
        (
            ('style = "pump-step"', 'style = "pump-step"\nresponse_at = ["7 MPa"]'),
            "figures.response_at",
            "operating points",
        ),
        (("[measure]", '[efficiency]\nwith = "bypass"\n[measure]'), "efficiency.with", "variant"),
        (
            ('command.values = ["2 deg", "14 deg"]', 'command.values = ["2 deg", "24 deg"]'),
            "rig.command.values",
            "stops",
        ),
    ],
)
def test_bad_file_names_file_and_key(tmp_path, change, key, words):
    p = _write(tmp_path, GOOD.replace(*change))
    with pytest.raises(ExperimentError) as ei:
        load_experiment(p)
    msg = str(ei.value)
    assert str(p) in msg
    assert f"'{key}'" in msg
    assert words in msg


def test_bad_toml_and_missing_file(tmp_path):
    with pytest.raises(ExperimentError, match="not valid TOML"):
        load_experiment(_write(tmp_path, "[experiment\nname = 1"))
    with pytest.raises(ExperimentError, match="file not found"):
        load_experiment(tmp_path / "nope.toml")
    with pytest.raises(ExperimentError, match="pump-step"):
        load_experiment("pump-stp")
