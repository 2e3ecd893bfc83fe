"""The energy account of a run: every term from its own equation, integrated in the kernel.
energy in = out + losses + change of stored energy, within 0.5 % (in practice far closer), on
every circuit and protocol; and the loss terms equal their hand calculation at a steady state."""

import pytest

import hydrorig as hr

CASES = [
    ("standard-step", {}, "thesis-calibrated"),
    ("standard-step", {}, "thesis"),  # limit cycle: stops, events
    ("standard-step", {"scenario.circuit": "full-accumulator"}, "thesis-calibrated"),
    ("standard-step", {"ripple.enabled": True}, "thesis-calibrated"),
    ("standard-step", {"load.flywheel": True}, "thesis-calibrated"),
    (
        "standard-step",
        {"command.kind": "source-speed", "command.values": ["40 rad/s", "100 rad/s"]},
        "thesis-calibrated",
    ),
    ("pump-step", {}, "thesis-calibrated"),
]


@pytest.mark.parametrize("name, over, pset", CASES)
def test_account_closes(name, over, pset):
    e = hr.simulate(name, params=pset, overrides=over).energy
    assert e["in"] > 0.0
    assert abs(e["residual"]) < 0.005 * e["in"]
    assert e["lost"] > 0.0


def test_motor_needle_and_valve_bench_close():
    from hydrorig.scenarios import make_scenario

    p = hr.load_params("thesis-calibrated")
    for fields in (
        {
            "scenario.name": "n",
            "scenario.circuit": "motor-needle",
            "scenario.duration": 2.0,
            "command.times": [0.0, 0.5],
            "command.values": [0.2, 0.6],
        },
        {
            "scenario.name": "v",
            "scenario.circuit": "valve-bench",
            "bench.relief_setting": "6.9 MPa",
            "scenario.duration": 1.0,
            "command.times": [0.0, 0.2],
            "command.values": ["0 l/min", "10 l/min"],
            "bench.flow_kp": "1000 V/(m^3/s)",
            "bench.flow_ki": "2e5 V/m^3",
        },
    ):
        e = hr.simulate(make_scenario(params=p, **fields)).energy
        assert e["in"] > 0.0 and abs(e["residual"]) < 0.005 * e["in"], fields["scenario.circuit"]


def test_steady_losses_match_their_hand_calculation():
    """At a steady state (the pump against its relief valve, the angle held; the motor at a
    steady speed) the relief loss is P k (P - P_set) and the motor's friction B w^2 + T_fm w."""
    sc = hr.load_scenario(
        "pump-step",
        params="thesis-calibrated",
        overrides={"command.values": ["8 deg", "8 deg"], "scenario.duration": "1 s"},
    )
    r = hr.simulate(sc)
    c = r.circuit
    pr = r["pump_pressure_Pa"][-1]
    hand = pr * c.value("relief.k") * (pr - c.value("relief.setting"))
    assert r.energy["terms"]["relief.loss_relief"] / 1.0 == pytest.approx(hand, rel=0.01)

    sc = hr.load_scenario(
        "standard-step",
        params="thesis-calibrated",
        overrides={"command.values": ["100 rad/s", "100 rad/s"], "scenario.duration": "1 s", "bypass.enabled": False},
    )
    r = hr.simulate(sc)
    c = r.circuit
    w = r["motor_speed_rad_s"][-1]
    t = r.energy["terms"]
    assert t["motor.loss_viscous"] == pytest.approx(c.value("motor.bm") * w * w, rel=0.01)
    assert t["motor.loss_coulomb"] == pytest.approx(c.value("motor.t_fm") * w, rel=0.01)
    q = c.value("motor.dm") * w
    p_out = c.value("load.setting") + q / c.value("load.k")
    assert t["load.out_load"] == pytest.approx(p_out * q, rel=0.01)
