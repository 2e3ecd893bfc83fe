"""Every shipped experiment runs (its [quick] version); one runs end to end with its files."""

import csv

import numpy as np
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
    assert len(rows) == 3 and {"rise_time_ms", "percent_overshoot", "undershoot_percent", "point", "seed"} <= set(
        rows[0]
    )
    names = {p.name for p in o.figures}
    assert {"figure-3-8.png", "figure-3-9.png", "figure-3-7_6.9MPa.png"} <= names
    for p in o.figures:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(o.data_files) == 3 and all(p.suffix == ".parquet" and p.exists() for p in o.data_files)
    rise = o.series["run:rise_time_ms"]
    assert rise.y[0] > rise.y[-1] > 0  # faster at high pressure (Figure 3.8's trend)
    assert not rise.lc.any()


def test_constant_load_marks_limit_cycles_of_the_literal_set(thesis):
    """The literal set falls into a limit cycle after the Chapter 5 step (docs/modelling.md); the campaign must say so."""
    o = run_experiment("constant-load-campaign", thesis, quick=True, data="none", figures=False)
    lc = o.series["no-bypass:limit_cycle"]
    assert lc.lc.any()
    eff = o.series["efficiency:pointwise:steady"]
    assert eff.lc.any()  # efficiencies of cycling runs are flagged, not trusted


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


def test_step_measure_ripple_band_and_despike():
    """The constant-load campaign's settling time: the band widened to 3 RMS of the steady
    ripple, and isolated single-sample spurts removed by a 5-sample running median first."""
    from hydrorig.experiments.procedures._common import step_measure

    t = np.arange(0.0, 4.0, 1e-3)
    tau = np.clip(t - 2.0, 0.0, None)
    x = 40.0 + 60.0 * (1.0 - np.exp(-tau / 0.02)) + np.where(t >= 2.0, 1.0 * np.sin(2 * np.pi * 30 * t), 0.0)
    x[3500] += 12.0  # one spurt at 3.5 s

    class R:
        def __init__(self):
            self.t = t

        def __getitem__(self, k):
            return x

    cfg = {
        "signal": "motor_speed_meas_rad_s",
        "step_at": 2.0,
        "initial_window": (1.5, 2.0),
        "final_window": (2.5, 4.0),
        "band": 0.01,
        "steady_window": (2.5, 4.0),
    }
    plain = step_measure(R(), None, cfg)
    assert plain["settling_time_ms"] > 1900.0  # the ripple leaves a 1 % band
    wide = step_measure(R(), None, {**cfg, "band_ripple_factor": 3.0})
    assert wide["settling_band"] == pytest.approx(3 * plain["rms_ripple"] / (wide["final"] - wide["initial"]), rel=1e-9)
    assert wide["settling_time_ms"] == pytest.approx(1500.0, abs=2.0)  # the spurt still leaves the band
    clean = step_measure(R(), None, {**cfg, "band_ripple_factor": 3.0, "despike_s": 0.005})
    # the exponential alone enters a band of b*60 rad/s at -tau ln(b*60/60), the ripple shortens it
    b = wide["settling_band"]
    assert clean["settling_time_ms"] < 1e3 * -0.02 * np.log(b - 1.0 / 60.0) + 1.0
    assert clean["settling_time_ms"] > 1e3 * -0.02 * np.log(b + 1.0 / 60.0) - 1.0
