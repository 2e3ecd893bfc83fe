"""Every figure that has published values draws them: for each experiment, each figure its file
declares (``figures = ["3.7", "3.8", ...]``), every claim of ``claims.csv`` that names that
figure is drawn on it (the PNG's ``hydrorig.published`` metadata), for every parameter set.
The overlays take their numbers from ``claims.csv`` itself."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from hydrorig.claims.evaluate import load_claims
from hydrorig.experiments import load_experiment, shipped_experiments
from hydrorig.plotting import published as P
from hydrorig.plotting.plots import read_meta
from hydrorig.report.html import EXPERIMENT_OF_CLAIM


def _claims_of_figure(exp_name: str, fig: str) -> set[str]:
    """Claims of ``exp_name`` whose thesis reference is Figure ``fig`` (or a panel of it)."""
    pat = re.compile(rf"^Figure {re.escape(fig)}(\(|$|\s)")
    return {
        c["claim_id"]
        for c in load_claims()
        if EXPERIMENT_OF_CLAIM.get(c["experiment"], c["experiment"]) == exp_name and pat.match(c["thesis_ref"])
    }


def _figure_files(outcome, fig: str) -> list[Path]:
    stem = "figure-" + fig.replace(".", "-")
    return [Path(f) for f in outcome.figures if Path(f).exists() and re.match(rf"{stem}(_|$)", Path(f).stem)]


CASES = [(n, f) for n in shipped_experiments() for f in load_experiment(n).figures]


def test_the_experiments_declare_the_figures_with_published_values():
    declared = {(n, f) for n, f in CASES}
    with_claims = {
        (EXPERIMENT_OF_CLAIM.get(c["experiment"], c["experiment"]), m.group(1))
        for c in load_claims()
        for m in [re.match(r"^Figure (\d+\.\d+)", c["thesis_ref"])]
        if m
    }
    assert with_claims <= declared, sorted(with_claims - declared)


@pytest.mark.parametrize("exp_name, fig", CASES)
def test_every_figure_draws_its_published_values(both_sets, exp_name, fig):
    want = _claims_of_figure(exp_name, fig)
    for s in both_sets.sets:
        o = both_sets.outcomes[s][exp_name]
        files = _figure_files(o, fig)
        assert files, f"{s}: Figure {fig} of {exp_name} was not drawn"
        drawn = {cid for f in files for cid, _ in read_meta(f)["published"]}
        assert want <= drawn, f"{s}: Figure {fig} does not draw {sorted(want - drawn)}"
        for f in files:  # every figure says what it shows
            meta = read_meta(f)
            assert meta["title"].startswith(f"Figure {fig}")
            assert len(meta["description"]) > 40


def test_tables_on_figures_3_2_and_3_4(both_sets):
    o = both_sets.outcomes[both_sets.sets[0]]["critical-gain-sweep"]
    drawn = {cid for f in o.figures for cid, _ in read_meta(f)["published"]}
    assert {f"T31-k{k}" for k in range(9)} | {f"T31-f{k}" for k in range(9)} <= drawn
    assert {"T33-kp0", "T33-kp2", "T33-kp4", "E32-a", "E32-b", "E33-a", "E33-b"} <= drawn
    labels = [what for f in o.figures if Path(f).stem == "figure-3-4" for _, what in read_meta(f)["published"]]
    assert any("Eqs 3.2-3.4" in w for w in labels) and any("Table 3.3" in w for w in labels)


def test_overlays_take_their_numbers_from_the_claims():
    assert P.band("F38-range").y == (15.0, 35.0)
    assert P.published_text("F38-range") == "15-35 ms"
    assert P.published_text("F54-none") == "> 30 %"
    assert P.published_text("F510-pump") == "28.8-29.8 Hz"
    assert P.vline("F48-delay").x == pytest.approx(0.13)
    assert P.vline("F52-rise", offset=2.0, scale=1e-3).x == pytest.approx(2.034)
    assert P.point("F43-3.45").x == [3.45] and P.point("F43-3.45").y == [20.0]
    ov = P.hline("F46-none-os", offset=100.0, scale=1.0)
    assert ov.y == pytest.approx(112.0) and ov.claims == ("F46-none-os",)
    with pytest.raises(KeyError):
        P.band("no-such-claim")


def test_a_drawn_overlay_is_recorded_in_the_png(tmp_path):
    from hydrorig.plotting.plots import metric_panels

    p = metric_panels(
        tmp_path / "f.png",
        [0.0, 1.0, 2.0],
        [
            {
                "ylabel": "rise time (ms)",
                "overlays": [P.band("F38-range"), P.note("F38-trend", "decreasing")],
                "curves": [{"label": "x", "y": [20.0, 18.0, 16.0]}],
            }
        ],
        xlabel="pressure (MPa)",
        title="Figure 3.8: test",
        caption="A test figure.",
    )
    meta = read_meta(p)
    assert meta["title"] == "Figure 3.8: test" and meta["description"] == "A test figure."
    assert [c for c, _ in meta["published"]] == ["F38-range", "F38-trend"]
    from PIL import Image

    with Image.open(p) as im:
        assert im.mode == "P"  # a palette PNG
