"""The verdict rule on synthetic values (hydrorig.claims)."""

import numpy as np
import pytest

from hydrorig.claims.evaluate import (
    DEFAULT,
    EFFICIENCY,
    RULE_TEXT,
    Rule,
    spearman_exact,
    verdict_fraction,
    verdict_range,
    verdict_trend,
    verdict_value,
)


@pytest.mark.parametrize(
    "sim, verdict",
    [
        (100, "yes"),
        (124, "yes"),
        (76, "yes"),
        (126, "partly"),
        (60, "partly"),
        (150, "partly"),
        (151, "no"),
        (40, "no"),
        (float("nan"), "no"),
    ],
)
def test_value_within_25_and_50_percent(sim, verdict):
    assert verdict_value(sim, 100.0)[0] == verdict


def test_value_negative_published_and_reason():
    assert verdict_value(-0.9, -1.0)[0] == "yes"
    assert "+20 %" in verdict_value(1.2, 1.0)[1]


@pytest.mark.parametrize(
    "vals, verdict",
    [
        ([20], "yes"),
        ([15], "yes"),
        ([35], "yes"),
        ([12], "partly"),
        ([43], "partly"),
        ([44], "no"),
        ([10], "no"),
        ([16, 20, 30], "yes"),
        ([16, 40], "partly"),  # all at least partly
        ([16, 20, 5], "partly"),  # half or more inside
        ([5, 20, 60], "no"),
        ([], "no"),
    ],
)
def test_range_inside_and_25_percent_of_nearer_end(vals, verdict):
    assert verdict_range(vals, 15.0, 35.0)[0] == verdict


def test_open_range():
    assert verdict_range([31.0], 30.0, None)[0] == "yes"
    assert verdict_range([23.0], 30.0, None)[0] == "partly"
    assert verdict_range([10.0], 30.0, None)[0] == "no"


def test_efficiency_rule_is_the_effect_with_the_published_scatter():
    # Figure 5.8: a scatter of about +/- 1 % over three tests is the tolerance's floor (100 % has no effect to scale)
    assert verdict_value(99.5, 100.0, EFFICIENCY)[0] == "yes"
    assert verdict_value(98.5, 100.0, EFFICIENCY)[0] == "partly"
    assert verdict_value(97.5, 100.0, EFFICIENCY)[0] == "no"  # 2.5 pp: beyond twice the scatter
    assert verdict_value(90.0, 100.0, EFFICIENCY)[0] == "no"  # the default rule would say yes
    assert verdict_value(90.0, 100.0, DEFAULT)[0] == "yes"
    assert verdict_value(96.0, 95.0, EFFICIENCY)[0] == "yes"  # effect -4 against -5: 20 % of it
    assert verdict_value(100.2, 95.0, EFFICIENCY)[0] == "no"  # no loss: the effect's sign is wrong
    assert verdict_range([96.5], 95.0, 97.0, EFFICIENCY)[0] == "yes"
    assert verdict_range([94.0], 95.0, 97.0, EFFICIENCY)[0] == "partly"  # within 25 % of the end's effect (1.25 pp)
    assert verdict_range([93.5], 95.0, 97.0, EFFICIENCY)[0] == "no"
    assert verdict_range([90.0], 95.0, 97.0, EFFICIENCY)[0] == "no"


def test_trend_by_exact_permutation_p_value():
    x = np.arange(8.0)
    assert verdict_trend(x, 10 - x, "decreasing")[0] == "yes"
    assert verdict_trend(x, 10 - x, "increasing")[0] == "no"
    y = np.array([5, 4, 6, 3, 5, 4, 3, 2.0])  # weakly decreasing: rho -0.67, p 0.04
    v, why, rho = verdict_trend(x, y, "decreasing")
    assert -0.7 < rho < 0 and v == "yes" and "p = 0.0395" in why
    y = np.array([4, 5, 2, 6, 3, 1, 8, 7.0])[::-1]  # rho -0.36: p 0.19
    v, why, rho = verdict_trend(x, y, "decreasing")
    assert spearman_exact(x, y, "decreasing")[1] == pytest.approx(0.1947, abs=1e-4) and v == "partly"
    assert verdict_trend([0, 1], [1, 0], "decreasing")[0] == "no"  # too few points
    assert verdict_trend([0, 1, 2], [2, 1, 0], "decreasing")[0] == "no"  # 3 points: a trend needs 4
    assert verdict_trend(x, x**2, "increasing (sharply above 5.2 MPa)")[0] == "yes"


def test_fraction():
    assert verdict_fraction(3, 3) == "yes"
    assert verdict_fraction(1, 3) == "partly"
    assert verdict_fraction(0, 3) == "no"
    assert verdict_fraction(0, 0) == "no"


def test_rule_text_states_every_part():
    for words in (
        "25 %",
        "50 %",
        "range",
        "Spearman",
        "qualitative",
        "effect",
        "scatter",
        "p-value",
        "limit-cycle",
        "no difference",
        "pinned",
    ):
        assert words in RULE_TEXT
    assert Rule().yes == 0.25 and Rule().partly == 0.5
