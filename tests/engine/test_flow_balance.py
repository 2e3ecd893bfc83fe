"""Flow balance over a transient run (docs/conventions.md, columns):
pump = motor + bypass + leakage + relief - cavitation + (V/beta) dP, within 0.1 %."""

import pytest

import hydrorig as hr


@pytest.mark.parametrize("bypass", [False, True])
def test_flow_balance_standard_step(thesis, bypass):
    # the literal set: rigid lines, so the balance's compressibility term is V/beta dP alone
    r = hr.simulate("standard-step", params="thesis", overrides={"bypass.enabled": bypass})
    v = r.volumes
    vol = thesis["pump.volume"] + thesis["hydraulic_motor.volume"]
    dp = r["pump_pressure_Pa"][-1] - r["pump_pressure_Pa"][0]
    rhs = v["motor"] + v["bypass"] + v["leak"] + v["relief"] - v["cavitation"] + vol / thesis["fluid.bulk_modulus"] * dp
    assert v["pump"] > 1e-4
    assert rhs == pytest.approx(v["pump"], rel=1e-3)


def test_sampled_flows_integrate_to_the_same_balance():
    """The recorded 1 kHz flow columns tell the same story (trapezoid, looser tolerance)."""
    import numpy as np

    r = hr.simulate("standard-step", overrides={"bypass.enabled": False, "command.values": ["95 rad/s", "100 rad/s"]})
    t = r.t
    qp = np.trapezoid(r["pump_flow_m3_s"], t)
    out = sum(
        np.trapezoid(r[c], t) for c in ("motor_flow_m3_s", "bypass_flow_m3_s", "leak_flow_m3_s", "relief_flow_m3_s")
    )
    assert out == pytest.approx(qp, rel=0.005)


def test_flow_balance_from_the_recorded_columns_alone(thesis):
    """Pointwise, from the recorded columns and two parameters only (nothing the engine
    integrated): pump - motor - bypass - leakage - relief + cavitation (the cavitation floor's
    make-up flow, docs/conventions.md) = V/beta dP/dt, with V = pump.volume +
    hydraulic_motor.volume (the literal set: rigid lines) and dP/dt by finite differences of
    the recorded pressure, the flows averaged over each sample interval (trapezoid).  Within
    1 % (RMS over the run, relative to V/beta dP/dt) on the literal set's limit cycle, recorded
    at 10 kHz: 1 ms samples cannot follow the cycle's pressure rate."""
    import numpy as np

    r = hr.simulate(
        "standard-step",
        params="thesis",
        overrides={"bypass.enabled": True, "solver.control_rate": "10 kHz", "solver.substeps": 1},
    )
    t, p = r.t, r["pump_pressure_Pa"]
    c = (thesis["pump.volume"] + thesis["hydraulic_motor.volume"]) / thesis["fluid.bulk_modulus"]
    net = (
        r["pump_flow_m3_s"]
        - r["motor_flow_m3_s"]
        - r["bypass_flow_m3_s"]
        - r["leak_flow_m3_s"]
        - r["relief_flow_m3_s"]
        + r["cavitation_flow_m3_s"]
    )
    storage = c * np.diff(p) / np.diff(t)
    inflow = 0.5 * (net[1:] + net[:-1])
    assert np.sqrt(np.mean(storage**2)) > 0.05 * np.sqrt(np.mean(r["pump_flow_m3_s"] ** 2))  # a real transient
    err = np.linalg.norm(inflow - storage) / np.linalg.norm(storage)
    assert err < 0.01, f"flow balance off by {100 * err:.2f} % (RMS)"


def test_flow_balance_with_the_hose_wall():
    """The calibrated set's hose wall takes its flow from the node: the balance closes with it."""
    p = hr.load_params("thesis-calibrated")
    assert p["line.wall_compliance"] > 0
    r = hr.simulate("standard-step", params=p)
    v = r.volumes
    vol = p["pump.volume"] + p["hydraulic_motor.volume"]
    dp = r["pump_pressure_Pa"][-1] - r["pump_pressure_Pa"][0]
    rhs = (
        v["motor"]
        + v["bypass"]
        + v["leak"]
        + v["relief"]
        + v["wall"]
        - v["cavitation"]
        + vol / p["fluid.bulk_modulus"] * dp
    )
    assert v["wall"] != 0.0
    assert rhs == pytest.approx(v["pump"], rel=1e-6)
