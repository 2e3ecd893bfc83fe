"""Every shipped experiment runs (its [quick] version); one runs end to end with its files."""

import csv

import pytest

from hydrorig.experiments import run_experiment, shipped_experiments
from hydrorig.experiments.runner import plan_steps


@pytest.mark.parametrize("name", shipped_experiments())
def test_quick_version_runs(name, thesis):
    steps = []
    o = run_experiment(name, thesis, quick=True, data="none", figures=False, advance=steps.append)
    assert o.rows, "no metrics recorded"
    assert o.series or o.scalars
    assert sum(steps) == plan_steps(name, quick=True)
    for s in o.series.values():
        assert s.x.shape == s.y.shape == s.lc.shape


def test_pump_step_end_to_end(tmp_path, thesis):
    o = run_experiment("pump-step", thesis, tmp_path, quick=True, data="parquet")
    rows = list(csv.DictReader(open(tmp_path / "metrics.csv")))
    assert len(rows) == 3 and {"rise_time_ms", "percent_overshoot", "undershoot_percent", "point", "seed"} <= set(rows[0])
    names = {p.name for p in o.figures}
    assert {"figure-3-8.png", "figure-3-9.png", "figure-3-7_6.9MPa.png"} <= names
    for p in o.figures:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(o.data_files) == 3 and all(p.suffix == ".parquet" and p.exists() for p in o.data_files)
    rise = o.series["run:rise_time_ms"]
    assert rise.y[0] > rise.y[-1] > 0            # faster at high pressure (Figure 3.8's trend)
    assert not rise.lc.any()


def test_constant_load_marks_limit_cycles_of_the_literal_set(thesis):
    """SPEC: the literal set falls into a limit cycle after the Chapter 5 step; the campaign must say so."""
    o = run_experiment("constant-load-campaign", thesis, quick=True, data="none", figures=False)
    lc = o.series["no-bypass:limit_cycle"]
    assert lc.lc.any()
    eff = o.series["efficiency:pointwise:steady"]
    assert eff.lc.any()                          # efficiencies of cycling runs are flagged, not trusted


def test_bypass_comparison_reproduces_the_disturbance(thesis):
    o = run_experiment("bypass-controller-comparison", thesis, data="none", figures=False)
    s = o.scalars
    # Section 4.3.2's input: without bypass +12 % / -8 % about 100 rad/s, first above 100 at ~0.094 s
    assert s["none:overshoot_percent"] == pytest.approx(12, abs=2)
    assert s["none:undershoot_percent"] == pytest.approx(8, abs=2)
    assert s["none:t_first_above_s"] == pytest.approx(0.094, abs=0.005)
    # the plain PI opens late (integrator wound up in the undershoot), the resettable ones at once
    assert s["pi:opening_delay_s"] > 0.02
    assert s["resettable-pi:opening_delay_s"] < 0.005
