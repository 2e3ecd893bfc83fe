"""The verdict rule on synthetic values (hydrorig.report.claims)."""

import numpy as np
import pytest

from hydrorig.report.claims import (DEFAULT, EFFICIENCY, RULE_TEXT, Rule, verdict_fraction, verdict_range,
                                    verdict_trend, verdict_value)


@pytest.mark.parametrize("sim, verdict", [(100, "yes"), (124, "yes"), (76, "yes"), (126, "partly"), (60, "partly"),
                                          (150, "partly"), (151, "no"), (40, "no"), (float("nan"), "no")])
def test_value_within_25_and_50_percent(sim, verdict):
    assert verdict_value(sim, 100.0)[0] == verdict


def test_value_negative_published_and_reason():
    assert verdict_value(-0.9, -1.0)[0] == "yes"
    assert "+20 %" in verdict_value(1.2, 1.0)[1]


@pytest.mark.parametrize("vals, verdict", [([20], "yes"), ([15], "yes"), ([35], "yes"), ([12], "partly"),
                                           ([43], "partly"), ([44], "no"), ([10], "no"),
                                           ([16, 20, 30], "yes"), ([16, 40], "partly"),   # all at least partly
                                           ([16, 20, 5], "partly"),                       # half or more inside
                                           ([5, 20, 60], "no"), ([], "no")])
def test_range_inside_and_25_percent_of_nearer_end(vals, verdict):
    assert verdict_range(vals, 15.0, 35.0)[0] == verdict


def test_open_range():
    assert verdict_range([31.0], 30.0, None)[0] == "yes"
    assert verdict_range([23.0], 30.0, None)[0] == "partly"
    assert verdict_range([10.0], 30.0, None)[0] == "no"


def test_efficiency_rule_is_in_percentage_points():
    assert verdict_value(99.5, 100.0, EFFICIENCY)[0] == "yes"
    assert verdict_value(97.5, 100.0, EFFICIENCY)[0] == "partly"
    assert verdict_value(90.0, 100.0, EFFICIENCY)[0] == "no"        # the default rule would say yes
    assert verdict_value(90.0, 100.0, DEFAULT)[0] == "yes"
    assert verdict_range([96.5], 95.0, 97.0, EFFICIENCY)[0] == "yes"
    assert verdict_range([93.5], 95.0, 97.0, EFFICIENCY)[0] == "partly"
    assert verdict_range([90.0], 95.0, 97.0, EFFICIENCY)[0] == "no"


def test_trend_by_rank_correlation():
    x = np.arange(8.0)
    assert verdict_trend(x, 10 - x, "decreasing")[0] == "yes"
    assert verdict_trend(x, 10 - x, "increasing")[0] == "no"
    y = np.array([5, 4, 6, 3, 5, 4, 3, 2.0])                         # weakly decreasing
    v, why, rho = verdict_trend(x, y, "decreasing")
    assert -0.7 < rho < 0 and v == "partly"
    assert verdict_trend([0, 1], [1, 0], "decreasing")[0] == "no"   # too few points
    assert verdict_trend(x, x ** 2, "increasing (sharply above 5.2 MPa)")[0] == "yes"


def test_fraction():
    assert verdict_fraction(3, 3) == "yes"
    assert verdict_fraction(1, 3) == "partly"
    assert verdict_fraction(0, 3) == "no"
    assert verdict_fraction(0, 0) == "no"


def test_rule_text_states_every_part():
    for words in ("25 %", "50 %", "range", "Spearman", "qualitative", "percentage points", "limit-cycle"):
        assert words in RULE_TEXT
    assert Rule().yes == 0.25 and Rule().partly == 0.5
