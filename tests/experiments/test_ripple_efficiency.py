"""Section 5.2.2: with the ripple sources on, the steady relative efficiency of the bypass circuit
falls with pressure, because the bypass answers ripple as if it were overshoot.

The literal ("thesis") set limit-cycles after the Chapter 5 step and with Table 4.1's bypass
gains (docs/modelling.md), so the check isolates the mechanism: the pump is a prescribed steady flow of
100 rad/s of motor speed (``command.kind = source-speed``: no swashplate loop), and the bypass
is a resettable PID with Ziegler-Nichols gains on this set's own bypass critical gain at 4 MPa
(Section 4.3.1's procedure), a loop that settles at every pressure.  Runs with and without the
bypass are paired by seed.  With the ripple off the efficiency is 100 %: the loss is the
ripple's.
"""

import numpy as np
import pytest
from scipy.stats import spearmanr

import hydrorig as hr
from hydrorig.analysis import has_limit_cycle, relative_efficiency_pointwise
from hydrorig.tuning import bypass_critical_gain_linear, ziegler_nichols

PRESSURES = [0.0, 4e6, 8e6, 12e6]


def _run(pset, bp, bypass, ripple, gains, seed=5):
    return hr.simulate(
        hr.make_scenario(
            params=pset,
            **{
                "scenario.name": "ripple-efficiency",
                "scenario.circuit": "full",
                "command.kind": "source-speed",
                "command.times": [0.0],
                "command.values": ["100 rad/s"],
                "bypass.setpoint": "100 rad/s",
                "scenario.duration": "2 s",
                "load.backpressure": bp,
                "bypass.enabled": bypass,
                "ripple.enabled": ripple,
                "scenario.seed": seed,
                **gains,
            },
        )
    )


@pytest.fixture(scope="module")
def gains(thesis):
    cg = bypass_critical_gain_linear(thesis, 4e6, 100.0, source=True)
    d = ziegler_nichols(cg.kcr, cg.pcr, "pid")
    return {
        "bypass.controller": "resettable-pid",
        "bypass_controller.kp": f"{d.kp} V/(rad/s)",
        "bypass_controller.ki": f"{d.ki} V/rad",
        "bypass_controller.kd": f"{d.kd} V*s^2/rad",
    }


def test_steady_efficiency_falls_with_pressure_because_of_ripple(thesis, gains):
    eff, eff_off, opened = [], [], []
    for bp in PRESSURES:
        a, b = _run(thesis, bp, True, True, gains), _run(thesis, bp, False, True, gains)
        assert not has_limit_cycle(a.t, a["motor_speed_rad_s"], 0.5, 2.0).flag  # the loop settles
        eff.append(
            relative_efficiency_pointwise(a.t, a["motor_speed_meas_rad_s"], b["motor_speed_meas_rad_s"], 0.5, 2.0)
        )
        opened.append(float(np.mean(a["valve_cmd"][a.t >= 0.5] > 0)))
        a0, b0 = _run(thesis, bp, True, False, gains), _run(thesis, bp, False, False, gains)
        eff_off.append(relative_efficiency_pointwise(a0.t, a0["motor_speed_rad_s"], b0["motor_speed_rad_s"], 0.5, 2.0))
    eff = np.array(eff)
    assert np.all(np.diff(eff) < 0), eff  # falls with every pressure step
    assert spearmanr(PRESSURES, eff).statistic == pytest.approx(-1.0)
    assert eff[0] < 1.0 and eff[-1] < eff[0] - 0.005  # measurably: more than half a point over 12 MPa
    assert np.allclose(eff_off, 1.0, atol=1e-6)  # no ripple: the valve stays shut, no loss
    assert all(0.05 < f < 0.95 for f in opened)  # the valve opens on the ripple's crests only


def test_the_campaign_reports_the_same_check(thesis):
    from hydrorig.experiments import run_experiment

    o = run_experiment("constant-load-campaign", thesis, quick=True, data="none", figures=False)
    s = o.series["ripple_check:steady_efficiency"]
    assert np.all(np.diff(s.y) < 0) and not s.lc.any()
    assert np.allclose(o.series["ripple_check:steady_efficiency_no_ripple"].y, 100.0, atol=1e-4)
