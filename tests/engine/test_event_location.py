"""Events inside plant steps (slides ending, stops, break-away, the cavitation floor) are located
where they fall, so the Section 2.5 metrics do not depend on the plant step: 3 steps per
control period give the metrics of 40 within 0.5 %."""

import pytest

import hydrorig as hr
from hydrorig.analysis.metrics import step_metrics

KEYS = ("rise_time", "percent_overshoot", "undershoot_percent", "settling_time", "final")


def _metrics(r, t_step, signal):
    m = step_metrics(r.t, r[signal], t_step)
    return {k: getattr(m, k) for k in KEYS}


@pytest.mark.parametrize("backpressure", ["0 MPa", "5.18 MPa", "12.11 MPa"])
def test_standard_step_metrics_at_3_and_40_plant_steps(backpressure):
    sc = hr.load_scenario("standard-step", params="thesis-calibrated", overrides={"load.backpressure": backpressure})
    fine, coarse = (_metrics(hr.simulate(sc, substeps=n), 2.0, "motor_speed_rad_s") for n in (40, 3))
    for k in KEYS:
        assert coarse[k] == pytest.approx(fine[k], rel=0.005), k


def test_pump_step_metrics_at_3_and_40_plant_steps():
    sc = hr.load_scenario("pump-step", params="thesis-calibrated")
    t_step = sc.command_times[1]
    fine, coarse = (_metrics(hr.simulate(sc, substeps=n), t_step, "swash_deg") for n in (40, 3))
    for k in ("rise_time", "percent_overshoot", "final"):
        assert coarse[k] == pytest.approx(fine[k], rel=0.005), k


def test_without_event_location_the_plant_step_shows():
    """The same comparison with events at the step ends is worse: the location is what helps."""
    sc = hr.load_scenario("standard-step", params="thesis-calibrated", overrides={"load.backpressure": "5.18 MPa"})
    fine = _metrics(hr.simulate(sc, substeps=40), 2.0, "motor_speed_rad_s")
    located = _metrics(hr.simulate(sc, substeps=4), 2.0, "motor_speed_rad_s")
    plain = _metrics(hr.simulate(sc, substeps=4, locate_events=False), 2.0, "motor_speed_rad_s")

    def err(m):
        return max(abs(m[k] - fine[k]) / abs(fine[k]) for k in KEYS)

    assert err(located) < 0.005 < err(plain)
