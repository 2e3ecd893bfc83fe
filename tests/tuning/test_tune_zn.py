"""Ziegler-Nichols arithmetic (Eqs 2.7-2.9, Table 4.1's P/PI) against hand values and the
thesis's tables with their errata."""

import math

import pytest

from hydrorig.params import thesis_table
from hydrorig.tuning import pcr_from_table_3_3, table_3_3_designs, table_4_1_designs, ziegler_nichols, zn_all


def test_rules_by_hand():
    d = ziegler_nichols(2.0, 0.5, "pid")
    assert (d.kp, d.ki, d.kd) == pytest.approx((1.2, 4.8, 0.075))
    d = ziegler_nichols(2.0, 0.5, "pi")
    assert (d.kp, d.ki, d.kd) == pytest.approx((0.9, 2.16, 0.0))
    d = ziegler_nichols(2.0, 0.5, "p")
    assert (d.kp, d.ki, d.kd) == pytest.approx((1.0, 0.0, 0.0))
    assert [x.kind for x in zn_all(1.0, 1.0)] == ["p", "pi", "pid"]


def test_table_3_3_pid3_with_2pi_reading():
    # docs/conventions.md, errata: the "Period Time" column is 1/omega_cr, so Pcr = 2 pi x 0.0059 s
    pcr = pcr_from_table_3_3(0.0059)
    assert pcr == pytest.approx(0.03707, rel=1e-3)
    d = ziegler_nichols(0.33, pcr, "pid")
    assert d.kp == pytest.approx(0.20, rel=0.02)  # listed 0.20
    assert d.ki == pytest.approx(10.56, rel=0.02)  # listed 10.56 (1.2 x 0.33 / 0.03707 = 10.68)
    assert d.ki == pytest.approx(10.7, abs=0.05)
    assert d.kd == pytest.approx(0.00092, rel=0.02)  # listed 0.00092
    # the literal reading (Pcr = 0.0059 s) is off by 2 pi: Ki 67, Kd 0.00015
    lit = ziegler_nichols(0.33, 0.0059, "pid")
    assert lit.ki / 10.56 == pytest.approx(2 * math.pi, rel=0.03)


def test_every_table_3_3_row_within_rounding():
    # the table prints two significant figures (0.13 for 0.126, 0.0015 for 0.00143)
    for row, d in table_3_3_designs():
        assert d.kp == pytest.approx(row["kp_V_per_deg"], rel=0.04), row["controller"]
        assert d.ki == pytest.approx(row["ki_V_per_deg_s"], rel=0.03), row["controller"]
        assert d.kd == pytest.approx(row["kd_V_s_per_deg"], rel=0.05), row["controller"]


def test_table_4_1_corrected():
    # Kcr = 0.021 (printed 0.0021), Pcr = 0.035 s (printed 0.035 ms)
    got = {r["controller"]: d for r, d in table_4_1_designs()}
    assert got["P"].kp == pytest.approx(0.0105)
    assert got["PI"].kp == pytest.approx(0.0095, rel=0.01)
    assert got["PI"].ki == pytest.approx(0.33, rel=0.02)
    assert got["PID"].kp == pytest.approx(0.013, rel=0.04)
    assert got["PID"].ki == pytest.approx(0.72, rel=1e-9)
    assert got["PID"].kd == pytest.approx(0.000055, rel=0.01)
    t = thesis_table("4.1")
    assert list(t["controller"]) == ["P", "PI", "PID"]


@pytest.mark.parametrize(
    "kcr,pcr,kind", [(0.0, 1.0, "pid"), (1.0, 0.0, "pid"), (1.0, float("nan"), "pi"), (1.0, 1.0, "pd")]
)
def test_bad_inputs(kcr, pcr, kind):
    with pytest.raises(ValueError):
        ziegler_nichols(kcr, pcr, kind)
