"""Stick-slip of the motor (Figure D.3): below 3.28 Nm of pressure torque it stays at rest."""

import numpy as np

import hydrorig as hr


def _needle(thesis, opening, supply_mpa):
    return hr.make_scenario(
        **{
            "scenario.name": "needle",
            "scenario.circuit": "motor-needle",
            "scenario.duration": "1 s",
            "bench.supply_pressure": f"{supply_mpa} MPa",
            "command.times": ["0 s", "0.1 s"],
            "command.values": [0.0, opening],
        },
        params=thesis,
    )


def test_motor_stays_at_rest_below_static_friction(thesis):
    # with the needle barely open, leakage lets the inlet pressure settle where C_m P = inflow;
    # choose the opening so the pressure torque P D_m stays below T_s = 3.28 Nm
    dm, ts = thesis["hydraulic_motor.displacement"], thesis["hydraulic_motor.static_friction"]
    r = hr.simulate(_needle(thesis, 0.0002, 13.8).with_(duration=4.0))
    torque = r["pump_pressure_Pa"] * dm
    assert torque.max() < ts
    assert torque.max() > 0.5 * ts  # the test is meaningful: close to break-away
    assert np.all(r["motor_speed_rad_s"] == 0.0)


def test_motor_breaks_away_above_static_friction(thesis):
    r = hr.simulate(_needle(thesis, 0.05, 13.8))
    dm, ts = thesis["hydraulic_motor.displacement"], thesis["hydraulic_motor.static_friction"]
    w = r["motor_speed_rad_s"]
    assert w[-1] > 5.0
    first = np.argmax(w > 0)
    # it broke away only once the pressure torque had exceeded the static friction
    assert r["pump_pressure_Pa"][first] * dm >= ts * 0.99
