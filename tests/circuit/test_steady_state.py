"""At a fixed swashplate angle and backpressure the simulated steady state equals the balance of
Eqs D.6, D.7 and B.16 computed by hand here (not by the library)."""

import math

import numpy as np
import pytest

import hydrorig as hr


@pytest.mark.parametrize("angle_deg,bp_mpa", [(12.0, 5.18), (8.0, 0.0), (16.0, 10.35)])
def test_fixed_angle_steady_state(thesis, angle_deg, bp_mpa):
    sc = hr.make_scenario(
        **{
            "scenario.name": "fixed",
            "command.kind": "fixed-angle",
            "scenario.duration": "3 s",
            "command.times": ["0 s"],
            "command.values": [f"{angle_deg} deg"],
            "load.backpressure": f"{bp_mpa} MPa",
        },
        params=thesis,
    )
    # start away from the answer so the run has to find it
    from hydrorig.circuit.steady_state import SteadyState

    r = hr.simulate(sc, initial=SteadyState(math.radians(angle_deg), 0.5 * bp_mpa * 1e6, 20.0, 0.0, 0.0))
    w_sim = np.mean(r["motor_speed_rad_s"][-500:])
    p_sim = np.mean(r["pump_pressure_Pa"][-500:])
    # hand balance: pump flow (B.13) = D_m w + (C_tp + C_m) P   (B.16 + D.6, dP/dt = 0)
    #               (P - P_m) D_m = B_m w + T_fm                (D.7, w' = 0)
    #               P_m = P_b + dP_ov D_m w / Q_r                (RV2 override, dP_ov = max(3 % P_b, 0.35 MPa))
    kq = thesis["pump.speed"] * 9 * thesis["pump.piston_area"] * thesis["pump.pitch_radius"] / math.pi
    q = kq * math.tan(math.radians(angle_deg))
    dm, ct = thesis["hydraulic_motor.displacement"], thesis["pump.leakage"] + thesis["hydraulic_motor.leakage"]
    dp_ov = max(0.03 * bp_mpa * 1e6, 0.35e6)
    r_ov = dp_ov / thesis["relief.rated_flow"]
    a = bp_mpa * 1e6 + thesis["hydraulic_motor.coulomb"] / dm
    b = r_ov * dm + thesis["hydraulic_motor.viscous"] / dm
    w = (q - ct * a) / (dm + ct * b)
    p = a + b * w
    assert w_sim == pytest.approx(w, rel=0.005)
    assert p_sim == pytest.approx(p, rel=0.005)
