"""Sweep files: validation (one clear error), axes, sampling, run ids."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import small_grid

from hydrorig.params import ParameterError
from hydrorig.sweep import SweepError, load_sweep, run_sweep, shipped_sweeps


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "bad.toml"
    p.write_text(text)
    return p


GOOD = """
[sweep]
scenario = "standard-step"
[axes]
"load.backpressure" = ["1 MPa", "2 MPa"]
"""


def test_shipped_sweeps_load():
    names = shipped_sweeps()
    assert {"constant-load-campaign", "bypass-gain-grid", "bulk-modulus-friction-lhs"} <= set(names)
    c5 = load_sweep("constant-load-campaign")
    assert c5.n_runs == 48 == len(c5.runs())
    bp = c5.axes[0]
    assert bp.key == "load.backpressure"
    assert np.allclose(bp.si, np.arange(8) * 1.73e6)
    assert bp.written[-1] == "12.11 MPa"
    assert [a.key for a in c5.axes] == ["load.backpressure", "scenario.seed", "bypass.enabled"]
    assert load_sweep("bypass-gain-grid").n_runs == 9
    assert load_sweep("bulk-modulus-friction-lhs").n_runs == 64


@pytest.mark.parametrize(
    "text, key, words",
    [
        (
            GOOD.replace("load.backpressure", "load.backpresure"),
            "axes.load.backpresure",
            "did you mean 'load.backpressure'",
        ),
        (GOOD + '"fluid.bulk_modulus" = ["1.2 GPa", "3 m"]\n', "axes.fluid.bulk_modulus", "cannot be converted"),
        (GOOD + '"bypass.enabled" = []\n', "axes.bypass.enabled", "empty axis"),
        (GOOD + '"scenario.seed" = { start = 0, stop = 5, num = 0 }\n', "axes.scenario.seed", "empty axis"),
        (GOOD + '"load.flywheel" = [true, "maybe"]\n', "axes.load.flywheel", "true or false"),
        (GOOD + '"bypass.controller" = ["pid", "pd"]\n', "axes.bypass.controller", "not a valid choice"),
        (GOOD + '"bypass_controller.kp" = [0.013]\n', "axes.bypass_controller.kp", "bare number"),
        (GOOD + '[metrics]\nrt = "rise_tim"\n', "metrics.rt", "unknown metric recipe"),
        (GOOD + '[metrics]\nrt = { recipe = "rise_time", column = "speed" }\n', "metrics.rt.column", "unknown column"),
        (GOOD + '[metrics]\nm = { recipe = "mean", window = ["1 s", "2 m/s"] }\n', "metrics.m.window", "time"),
        (GOOD.replace("[sweep]", "[sweep]\nsampels = 4"), "sweep.sampels", "did you mean 'samples'"),
        (GOOD + '[base]\n"load.backpressure" = "3 MPa"\n', "axes.load.backpressure", "also set in [base]"),
        (GOOD + '[base]\n"solver.substep" = 3\n', "base.solver.substep", "unknown key"),
        (
            GOOD + '[sample]\n"fluid.bulk_modulus" = { dist = "uniform", low = "1 GPa", high = "2 GPa" }\n',
            "sweep.samples",
            "positive whole number",
        ),
        (
            GOOD.replace("[sweep]", '[sweep]\nsampling = "lhs"\nsamples = 4')
            + '[sample]\n"fluid.bulk_modulus" = { dist = "gauss", mean = "1 GPa" }\n',
            "sample.fluid.bulk_modulus.dist",
            "unknown distribution",
        ),
        (
            GOOD.replace("[sweep]", '[sweep]\nsampling = "lhs"\nsamples = 4')
            + '[sample]\n"fluid.bulk_modulus" = { dist = "uniform", low = "2 GPa", high = "1 GPa" }\n',
            "sample.fluid.bulk_modulus",
            "low must be below high",
        ),
        ('[sweep]\nscenario = "no-such-scenario"\n', "sweep.scenario", "file not found"),
        ("[sweep\nscenario = 1", "-", "not valid TOML"),
        (GOOD + "[extra]\nx = 1\n", "extra", "unknown table"),
    ],
)
def test_bad_sweep_file_gives_one_clear_error(tmp_path, text, key, words):
    p = _write(tmp_path, text)
    with pytest.raises(SweepError) as ei:
        load_sweep(p)
    e = ei.value
    assert isinstance(e, ValueError) and isinstance(e, ParameterError)
    assert e.source == str(p), str(e)
    assert e.key == key, str(e)
    assert words in str(e), str(e)
    assert "\n" not in str(e)


def test_bad_file_writes_nothing(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("precious")
    p = _write(tmp_path, GOOD + '"fluid.bulk_modulus" = ["1 GPa", "2 kg"]\n')
    with pytest.raises(SweepError):
        run_sweep(p, out, workers=0)
    assert sorted(os.listdir(out)) == ["keep.txt"]
    assert (out / "keep.txt").read_text() == "precious"


def test_file_not_found_names_it(tmp_path):
    with pytest.raises(SweepError, match="file not found") as ei:
        load_sweep(tmp_path / "missing.toml")
    assert "missing.toml" in str(ei.value)


def test_ranges_and_written_values():
    d = small_grid()
    d["axes"] = {
        "load.backpressure": {"start": "0 MPa", "stop": "6 MPa", "step": "2 MPa"},
        "fluid.bulk_modulus": {"start": "0.5 GPa", "stop": "2 GPa", "num": 3, "spacing": "log"},
        "scenario.seed": {"start": 1, "step": 2, "num": 3},
    }
    sp = load_sweep(d)
    bp, beta, seed = sp.axes
    assert np.allclose(bp.si, [0, 2e6, 4e6, 6e6]) and bp.written == ("0 MPa", "2 MPa", "4 MPa", "6 MPa")
    assert np.allclose(beta.si, [0.5e9, 1e9, 2e9]) and beta.written[1] == "1 GPa"
    assert seed.si == (1, 3, 5)
    assert sp.n_runs == 4 * 3 * 3
    runs = sp.runs()
    # grid order: the last axis varies fastest
    assert [r.inputs["scenario.seed"] for r in runs[:3]] == [1, 3, 5]
    assert runs[0].inputs["load.backpressure"] == 0.0 and runs[-1].inputs["load.backpressure"] == 6e6


def test_run_ids_deterministic_and_unit_invariant():
    a = small_grid()
    b = small_grid()
    b["axes"]["load.backpressure"] = ["2000 kPa", "5180 kPa", "8e6 Pa"]
    ra, rb = load_sweep(a).runs(), load_sweep(b).runs()
    assert [r.run_id for r in ra] == [r.run_id for r in rb]
    assert len({r.run_id for r in ra}) == len(ra)
    # a different metric set or base changes every id
    c = small_grid()
    c["metrics"]["extra"] = "peak"
    assert not {r.run_id for r in ra} & {r.run_id for r in load_sweep(c).runs()}
    d = small_grid()
    d["base"]["scenario.duration"] = "0.7 s"
    assert not {r.run_id for r in ra} & {r.run_id for r in load_sweep(d).runs()}


def test_lhs_is_seeded_and_stratified():
    d = {
        "sweep": {"scenario": "standard-step", "sampling": "lhs", "samples": 20, "seed": 7},
        "base": dict(small_grid()["base"]),
        "axes": {"bypass.enabled": [True, False]},
        "sample": {
            "fluid.bulk_modulus": {"dist": "uniform", "low": "1 GPa", "high": "2 GPa"},
            "swashplate.coulomb": {"dist": "normal", "mean": "0.36 N*m", "std": "0.05 N*m"},
        },
    }
    s1, s2 = load_sweep(d), load_sweep(d)
    r1, r2 = s1.runs(), s2.runs()
    assert len(r1) == 40
    assert [r.run_id for r in r1] == [r.run_id for r in r2]
    beta = np.array([r.inputs["fluid.bulk_modulus"] for r in r1[::2]])
    # Latin hypercube: one sample in each of the 20 equal strata
    assert sorted(np.floor((beta - 1e9) / 1e9 * 20).astype(int)) == list(range(20))
    assert r1[0].written["fluid.bulk_modulus"].endswith(" GPa")
    # bypass pairs share the sample (samples outer, grid inner)
    assert r1[0].inputs["fluid.bulk_modulus"] == r1[1].inputs["fluid.bulk_modulus"]
    d["sweep"]["seed"] = 8
    assert load_sweep(d).runs()[0].run_id != r1[0].run_id
    d["sweep"]["sampling"] = "random"
    assert len(load_sweep(d).runs()) == 40


def test_params_replaces_the_sets_of_the_file(tmp_path):
    p = tmp_path / "stiff.toml"
    p.write_text('[meta]\nname = "stiff"\nbase = "thesis"\n[fluid]\nbulk_modulus = "1.8 GPa"\n')
    sp = load_sweep("bypass-gain-grid", params=str(p))
    assert sp.base.params.name == "stiff" and sp.base.params["fluid.bulk_modulus"] == 1.8e9
    assert not {r.run_id for r in sp.runs()} & {r.run_id for r in load_sweep("bypass-gain-grid").runs()}
    with pytest.raises(SweepError) as ei:
        load_sweep("bypass-gain-grid", params=str(tmp_path / "nope.toml"))
    assert ei.value.key == "sweep.params"
