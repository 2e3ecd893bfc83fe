"""What the report prints as a simulated value, its targets and its provenance."""

from __future__ import annotations

import re
import subprocess

from hydrorig.claims.evaluate import LIMIT_CYCLE, _fmt, _fmt_list
from hydrorig.report import html as H


def test_round_off_is_zero_and_no_number_is_nan():
    assert _fmt(7.401e-15) == "0" and _fmt(-3.7e-15) == "0"
    assert _fmt(float("nan")) == "not measured"
    assert _fmt_list([7.401e-15, 2.764e-07, 3.6e-05, 7.14]) == "0, 0, 0, 7.14"
    assert _fmt_list([0.5, 12.0]) == "0.5, 12"


def test_units_beside_simulated_values_and_ranges_low_to_high():
    assert H.simulated_html({"simulated": "16.2", "unit": "ms"}) == "16.2 ms"
    assert H.simulated_html({"simulated": "5.64 to 30.9", "unit": "ms"}) == "5.64 to 30.9 ms"
    assert H.simulated_html({"simulated": "limit cycle", "unit": "%"}) == "limit cycle"
    assert H.simulated_html({"simulated": "0.5", "unit": "-"}) == "0.5"
    c = {"kind": "range", "published": "29.8 to 28.8", "low": "28.8", "high": "29.8", "unit": "Hz"}
    assert H.published_html(c) == "28.8 to 29.8 Hz"
    assert H.published_html({"kind": "range", "published": ">30", "low": "30", "high": "", "unit": "%"}) == "> 30 %"
    assert (
        H.published_html({"kind": "range", "published": "100 +/- 1", "low": "99", "high": "101", "unit": "rad/s"})
        == "100 +/- 1 rad/s (99 to 101)"
    )
    assert H.figure_label("figure-3-7_6.9MPa") == "Figure 3.7 (6.9 MPa)"
    assert H.figure_label("figure-4-3_responses") == "Figure 4.3 (time histories)"


def test_the_report_shows_words_not_nonsense_numbers(both_sets, report_html):
    rows = both_sets.rows
    assert not [r for r in rows if r["simulated"] in ("nan", "")]
    for r in rows:
        if "the run limit-cycles (no settled response)" in r["note"] and r["kind"] in ("value", "range"):
            assert r["simulated"] == LIMIT_CYCLE, r
        for v in re.findall(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?", r["simulated"]):
            if r["unit"] == "%":
                assert abs(float(v)) < 1e4, r  # no "-34402 %" or "3.927e+06 %"
                assert float(v) == 0 or abs(float(v)) > 1e-6, r
    text = report_html.read_text(encoding="utf-8")
    cells = re.findall(r'<td class="num">([^<]*)</td>', text)
    assert cells and not [c for c in cells if c.strip().lower() in ("nan", "inf", "-inf")]
    assert "28.8 to 29.8 Hz" in text


def test_targets_line_for_every_set(both_sets, report_html):
    text = report_html.read_text(encoding="utf-8")
    for s in both_sets.sets:
        assert re.search(rf'<p class="target-line"><b>{re.escape(s)}:</b> \d of 4 targets met', text), s
    # under the effect rule the bypass's halving of the overshoot (F54-half) is "partly": the calibrated set removes
    # 35-46 % of it, within 25 % of the published effect at 4 of the 8 backpressures, so that target is not met
    assert "thesis-calibrated:</b> 3 of 4 targets met (not met: the published trends)" in text


def test_summary_gives_the_three_bases_apart(both_sets, report_html):
    from hydrorig.claims.evaluate import basis_counts

    text = report_html.read_text(encoding="utf-8")
    for s in both_sets.sets:
        bc = basis_counts(both_sets.rows, s)
        n = {b: sum(v.values()) for b, v in bc.items()}
        assert sum(n.values()) == 98
        assert (f'<p class="headline-line"><b>{s}:</b> predicted {bc["predicted"]["yes"]} of {n["predicted"]}') in text
    lit = basis_counts(both_sets.rows, "thesis")
    cal = basis_counts(both_sets.rows, "thesis-calibrated")
    assert sum(lit["fitted"].values()) == 0 and sum(lit["predicted"].values()) == 69
    assert sum(cal["fitted"].values()) == 68 and sum(cal["predicted"].values()) == 1


def test_provenance_block(both_sets, report_html):
    prov = H.provenance(both_sets)
    libs = dict(prov["libraries"])
    for name in ("numpy", "scipy", "numba", "matplotlib", "jinja2"):
        assert libs[name] and libs[name] != "not installed"
    assert prov["solver"] and all(g["control_rate"] for g in prov["solver"])
    import hydrorig as hr

    sc = hr.load_scenario("standard-step")  # the plant step the runs use (the engine's default)
    step = f"{1e3 / (sc.control_rate * sc.substeps):g} ms ({sc.substeps} per sample)"
    assert any(g["plant_step"] == step for g in prov["solver"]), (step, [g["plant_step"] for g in prov["solver"]])
    text = report_html.read_text(encoding="utf-8")
    block = text.split('id="provenance-block"', 1)[1].split("</dl>", 1)[0]
    assert "commit" in block and "libraries" in block and "numba" in block
    assert re.search(r"[0-9a-f]{12} \((clean|dirty)", block) or "not a git checkout" in block or "git is not" in block
    assert "Every parameter, with its unit and source" in text


def test_git_provenance_without_git_or_checkout(tmp_path, monkeypatch):
    assert H._git(tmp_path)["text"] == "not a git checkout (an installed package)"

    def no_git(*a, **k):
        raise FileNotFoundError("git")

    monkeypatch.setattr(subprocess, "run", no_git)
    assert H._git(tmp_path)["text"] == "git is not available"
