import math

import pytest

from hydrorig.components.pump import displacement, flow_coefficient, ideal_flow


def test_maximum_displacement_from_n_ap_rp(thesis):
    d = displacement(
        thesis["swashplate.max_angle"],
        thesis["pump.n_pistons"],
        thesis["pump.piston_area"],
        thesis["pump.pitch_radius"],
    )
    assert d == pytest.approx(1.95e-6, rel=0.01)  # Appendix C, D_p


def test_full_stroke_flow_is_21_4_lpm(thesis):
    """Appendix C's values give 21.4 l/min at 20 deg (docs/conventions.md, errata; the thesis quotes 19 l/min)."""
    kq = flow_coefficient(
        thesis["pump.speed"], thesis["pump.n_pistons"], thesis["pump.piston_area"], thesis["pump.pitch_radius"]
    )
    q = ideal_flow(math.radians(20.0), kq)
    assert q * 60e3 == pytest.approx(21.4, abs=0.05)
