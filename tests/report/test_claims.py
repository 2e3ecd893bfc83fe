"""The claims file and its evaluators."""

from hydrorig.claims.evaluate import CLAIM_COLUMNS, EVALUATORS, VERDICTS, evaluate_claims, load_claims


def test_package_copy_has_every_published_claim():
    claims = load_claims()
    assert len(claims) == 98
    ids = [c["claim_id"] for c in claims]
    assert len(set(ids)) == 98
    assert sum(c["basis"] == "derived" for c in claims) == 27
    assert set(ids) <= set(EVALUATORS)


def test_no_outcomes_gives_no_with_the_reason():
    rows = evaluate_claims({}, "thesis")
    assert len(rows) == 98
    assert all(set(CLAIM_COLUMNS) <= set(r) for r in rows)
    assert all(r["verdict"] == "no" and "not measured" in r["note"] for r in rows)
    assert all(r["verdict"] in VERDICTS for r in rows)
