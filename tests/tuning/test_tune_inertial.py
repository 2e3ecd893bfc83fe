"""Section 5.3 procedure (inertial load): mode probe, ZN on each mode, checks on the step."""

import math

import pytest

from hydrorig.tuning.inertial import probe_modes, redesign


def test_redesign_procedure_without_pressure_torque(pset):
    # with the pressure torque K_p1 P off the full circuit settles (docs/modelling.md), so the probe has a
    # gain range to work in; the model's swashplate mode at 3.45 MPa lands near the thesis's 30 Hz
    ps = pset.derive({"swashplate.pressure_torque_scale": 0.0})
    probe, checks = redesign(ps, 3.45e6)
    assert math.isfinite(probe.kcr) and not probe.cycles_at_every_gain
    assert 20.0 < probe.swash_peaks_hz[0] < 40.0
    assert checks[0].label.startswith("original") and not checks[0].limit_cycle
    designs = [c for c in checks if c.design is not None]
    assert designs, "at least one mode design"
    for c in designs:
        assert c.design.kp == pytest.approx(0.6 * probe.kcr)
        assert not c.limit_cycle


def test_probe_reports_cycling_at_every_gain(pset):
    # if the smallest gain tried already limit-cycles (the literal set with the flywheel does,
    # docs/modelling.md: the pressure torque closes a positive loop), the probe says so instead of calling
    # it a critical gain
    ps = pset.derive({"swashplate.pressure_torque_scale": 0.0})
    k = probe_modes(ps, 3.45e6).kcr
    probe = probe_modes(ps, 3.45e6, k_start=1.2 * k)
    assert probe.cycles_at_every_gain and probe.gains_tried == (1.2 * k,)


def test_probe_starts_at_the_sets_controller_gain(pset):
    # "the proportional gain of the DC motor controller was increased": the probe's first gain
    # is Eq 3.2 at the circuit's steady pump pressure (above the backpressure by the motor's
    # friction), in V/deg; a fixed-gain controller gives its K_p
    from hydrorig.tuning.inertial import controller_p_gain
    from hydrorig.tuning.linear import full_operating_point

    ps = pset.derive({"swashplate.pressure_torque_scale": 0.0})
    p = full_operating_point(ps, 3.45e6, 100.0, flywheel=True).pressure
    assert 3.45e6 < p < 8e6
    k = controller_p_gain(ps, 3.45e6)
    assert k == pytest.approx(0.0777 * math.exp(0.142 * p / 1e6), rel=1e-3)
    assert probe_modes(ps, 3.45e6).gains_tried[0] == pytest.approx(k)
    fixed = ps.derive({"swash_controller.kind": "pid", "swash_controller.kp": "0.13 V/deg"})
    assert controller_p_gain(fixed, 3.45e6) == pytest.approx(0.13)
