"""``hydrorig reproduce``: claims.csv (98 rows per set, exact columns, a verdict each) and a
self-contained report.html with every claim and every chapter."""

import base64
import csv
import io
import re
import shutil

import pytest

from hydrorig.claims.evaluate import CLAIM_COLUMNS, load_claims
from hydrorig.report.html import CHAPTERS
from hydrorig.report.reproduce import reproduce

IDS = [c["claim_id"] for c in load_claims()]


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return reproduce(out, ["thesis"], data="none")


def _rows(path):
    with open(path, newline="") as fh:
        r = csv.DictReader(fh)
        return r.fieldnames, list(r)


def test_claims_csv(full):
    cols, rows = _rows(full.out / "claims.csv")
    assert cols == CLAIM_COLUMNS
    assert len(rows) == 98 and [r["claim_id"] for r in rows] == IDS
    assert all(r["params"] == "thesis" for r in rows)
    assert all(r["verdict"] in ("yes", "partly", "no") for r in rows)
    assert all(r["simulated"] != "" and r["note"] != "" for r in rows)
    c = full.counts("thesis")
    assert sum(c.values()) == 98 and c["yes"] > 0 and c["no"] > 0


def test_literal_set_verdicts_are_honest(full):
    rows = {r["claim_id"]: r for r in full.rows}
    # derived from the parameters alone: must come back
    for cid in ("B6-num", "B6-wn", "B6-zeta", "C-Dp", "T31-k0", "E32-a", "E32-b"):
        assert rows[cid]["verdict"] == "yes", rows[cid]
    # the literal model limit-cycles after the Chapter 5 step: those claims are "no", and say why
    assert rows["F54-half"]["verdict"] == "no" and "limit-cycle" in rows["F54-half"]["note"]
    # the schedule coefficients are this model's own fit, not the published table's refit
    assert (
        rows["E32-b"]["simulated"] != rows["E32-b"]["published"]
        and "own Ziegler-Nichols designs" in rows["E32-b"]["note"]
    )
    # the literal set has no calibration targets: every claim is derived or predicted, and the headline is the predictions
    assert {r["set_basis"] for r in full.rows} == {"derived", "predicted"}
    assert rows["F512-motor"]["set_basis"] == "derived" and rows["F43-fail"]["set_basis"] == "derived"
    assert "modelled input" in rows["F46-none-os"]["pinned"] and "hard stop" in rows["F39-trend"]["pinned"]


def test_report_is_self_contained_and_complete(full):
    text = (full.out / "report.html").read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//|file:)""", text, re.I)
    assert "<link" not in text.lower() and "@import" not in text
    imgs = re.findall(r"<img src=\"([^\"]+)\"", text)
    assert len(imgs) >= 25
    assert all(s.startswith("data:image/png;base64,") for s in imgs)
    from matplotlib.image import imread

    for s in imgs[:5] + imgs[-3:]:
        a = imread(io.BytesIO(base64.b64decode(s.split(",", 1)[1])), format="png")
        assert a.shape[0] > 100 and a.shape[1] > 100
    for cid in IDS:
        assert f'id="claim-{cid}"' in text
    for _, sid, _ in CHAPTERS:
        assert f'id="{sid}"' in text
    assert "Verdict rule" in text and "25 %" in text and "effect" in text and "p-value" in text
    assert "predicted (headline)" in text and 'id="observations"' in text and 'class="pin"' in text
    assert 'class="basis b-predicted"' in text and 'class="basis b-derived"' in text
    with open(full.out / "observations.csv", newline="") as fh:
        obs = list(csv.DictReader(fh))
    assert [o["obs_id"] for o in obs] == ["O-undershoot", "O-chatter", "O-stops", "O-pump-flow", "O-ripple-source"]
    assert all(o["value"] and o["holds"] in ("yes", "partly", "no") for o in obs)
    assert 'id="provenance-block"' in text and "numpy" in text and "plant step" in text


@pytest.mark.skipif(not (shutil.which("chromium") or shutil.which("chromium-browser")), reason="no chromium")
def test_report_opens_in_headless_chromium(full, chromium):
    p = chromium("--virtual-time-budget=10000", "--dump-dom", (full.out / "report.html").as_uri())
    dom = p.stdout
    assert 'data-broken-images="0"' in dom
    n = int(re.search(r'data-images="(\d+)"', dom).group(1))
    assert n >= 25
    for _, sid, _ in CHAPTERS:
        assert f'id="{sid}"' in dom


def test_two_sets_give_98_rows_each(tmp_path):
    variant = tmp_path / "stiff.toml"
    variant.write_text(
        '[meta]\nname = "stiff"\nbase = "thesis"\ndescription = "test variant"\n'
        '[fluid]\nbulk_modulus = { value = "1.6e9 Pa", source = "test" }\n'
    )
    reproduce(
        tmp_path / "out", ["thesis", str(variant)], experiments=["model-constants", "pump-step"], quick=True, data="csv"
    )
    cols, rows = _rows(tmp_path / "out" / "claims.csv")
    assert cols == CLAIM_COLUMNS and len(rows) == 196
    for s in ("thesis", "stiff"):
        assert [r["claim_id"] for r in rows if r["params"] == s] == IDS
    text = (tmp_path / "out" / "report.html").read_text()
    assert "Quick run" in text and "stiff" in text
    # the derived set's deviation from Appendix C is listed with its source, and only it
    assert "stiff: 1 value(s) that differ from <code>thesis</code>" in text
    assert "<code>fluid.bulk_modulus</code>" in text and "1.45 GPa" in text and "1.6 GPa" in text
    # the data files are linked, relative to the report
    assert 'href="stiff/pump-step/data/"' in text and (tmp_path / "out" / "stiff" / "pump-step" / "data").is_dir()
    assert 'href="thesis/pump-step/metrics.csv"' in text


def test_deviations_of_the_calibrated_set_are_the_ones_its_file_lists():
    import tomllib
    from importlib import resources

    import hydrorig as hr

    text = (resources.files("hydrorig.params") / "data" / "thesis-calibrated.toml").read_text()
    listed = {f"{sec}.{k}" for sec, tab in tomllib.loads(text).items() if sec != "meta" for k in tab}
    dev = hr.load_params("thesis-calibrated").differences(hr.load_params("thesis"))
    assert {k for k, *_ in dev} == listed
    assert all(src for *_, src in dev)
