"""Scenarios are data: shipped files load, overrides keep the chosen parameter set."""

import pytest

import hydrorig as hr


@pytest.mark.parametrize("name", hr.shipped_scenarios())
def test_shipped_scenarios_load_and_run(name):
    # a short run needs its command inside it (a step after the end is refused at load)
    n = len(hr.load_scenario(name).command_times)
    times = [f"{0.1 * i / max(n - 1, 1):g} s" for i in range(n)]
    sc = hr.load_scenario(name, {"scenario.duration": "0.2 s", "command.times": times})
    r = hr.simulate(sc)
    assert len(r.t) == 201


def test_overrides_keep_the_given_parameter_set(thesis):
    mine = thesis.derive({"fluid.bulk_modulus": "1.0 GPa"}, name="mine")
    sc = hr.load_scenario("standard-step", params=mine)
    sc2 = sc.set({"load.backpressure": "6.9 MPa"})
    assert sc2.params["fluid.bulk_modulus"] == pytest.approx(1.0e9)
    assert sc2.backpressure == pytest.approx(6.9e6)
    r = hr.simulate(
        sc,
        overrides={
            "hydraulic_motor.coulomb": "2.0 N*m",
            "scenario.duration": "0.1 s",
            "command.times": ["0 s", "0.05 s"],
        },
    )
    assert r.scenario.params["fluid.bulk_modulus"] == pytest.approx(1.0e9)
    assert r.scenario.params["hydraulic_motor.coulomb"] == pytest.approx(2.0)


def test_units_on_the_command_line_and_in_python(thesis):
    a = hr.load_scenario("standard-step", {"load.backpressure": "1000 psi"})
    assert a.backpressure == pytest.approx(6.894757e6, rel=1e-6)
    b = hr.load_scenario("pump-step", {"command.values": ["2 deg", "0.2443 rad"]})
    assert b.command_values[1] == pytest.approx(0.2443)
