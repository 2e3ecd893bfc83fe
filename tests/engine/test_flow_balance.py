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
    out = sum(np.trapezoid(r[c], t) for c in ("motor_flow_m3_s", "bypass_flow_m3_s", "leak_flow_m3_s", "relief_flow_m3_s"))
    assert out == pytest.approx(qp, rel=0.005)
