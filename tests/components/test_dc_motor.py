"""B.6 from the Appendix C values of the voltage-mode DC motor alone (docs/conventions.md, parameter sets: derived from the parameters)."""

import pytest

from hydrorig.components.dc_motor import te_eq31, transfer_function_b6
from hydrorig.params import thesis_table


def test_b6_coefficients_from_appendix_c(thesis):
    num, a1, a0 = transfer_function_b6(
        thesis["dc_motor.resistance"],
        thesis["dc_motor.inductance"],
        thesis["dc_motor.torque_constant"],
        thesis["dc_motor.back_emf"],
        thesis["dc_motor.inertia"],
        thesis["dc_motor.viscous"],
    )
    assert num == pytest.approx(48800, rel=0.01)
    assert a1 == pytest.approx(146, rel=0.01)
    assert a0 == pytest.approx(111000, rel=0.01)
    wn = a0**0.5
    assert wn == pytest.approx(333, rel=0.01)  # Section B.1
    assert a1 / (2 * wn) == pytest.approx(0.22, rel=0.01)


def test_eq31_matches_table_32_at_low_pressure_only():
    """docs/conventions.md, errata: the printed Eq 3.1 reproduces Table 3.2 at low pressure, not at 13.8 MPa."""
    t = thesis_table("3.2")
    assert te_eq31(0.0) == pytest.approx(0.026)
    assert te_eq31(1.73e6) == pytest.approx(t["te_s"][1], rel=0.1)
    assert te_eq31(13.8e6) < 0.5 * t["te_s"][-1]  # 0.24 ms printed vs 0.94 ms in the table
