"""The report as an engineer reads it, in headless Chromium: at 1400 px no table is wider than
the page, every figure loads, every in-page link (claim ids, contents) has its target and every
file link its file; printed to PDF, every parameter set's verdicts are on the page.

Skipped where Chromium (Debian ``chromium``) is not installed; the print test also needs
``pdftotext`` (poppler-utils).  ``.ci/run`` installs both.
"""

from __future__ import annotations

import html
import json
import re
import shutil
import subprocess
from pathlib import Path
from urllib.parse import unquote

import pytest

pytestmark = pytest.mark.skipif(
    not (shutil.which("chromium") or shutil.which("chromium-browser")), reason="chromium is not installed"
)

PROBE = """<script>
window.addEventListener('load', function () {
  var de = document.documentElement;
  var out = {cw: de.clientWidth, sw: de.scrollWidth, tables: [], imgs: 0, broken: [], links: 0, dead: []};
  document.querySelectorAll('table').forEach(function (t, i) {
    var r = t.getBoundingClientRect();
    out.tables.push([t.id || t.className || ('table ' + i), Math.round(r.right), Math.round(r.width)]);
  });
  document.querySelectorAll('figure img').forEach(function (im) {
    out.imgs += 1;
    if (!im.complete || im.naturalWidth === 0) { out.broken.push(im.alt); }
  });
  document.querySelectorAll('a[href^="#"]').forEach(function (a) {
    out.links += 1;
    var id = decodeURIComponent(a.getAttribute('href').slice(1));
    if (!document.getElementById(id)) { out.dead.push(id); }
  });
  var pre = document.createElement('pre');
  pre.id = 'hydrorig-probe';
  pre.textContent = JSON.stringify(out);
  document.body.appendChild(pre);
});
</script>"""


@pytest.fixture(scope="module")
def probe(report_html, chromium):
    """The report measured in Chromium at a 1400 px wide window (a copy with a probe script)."""
    copy = report_html.parent / "report-probe.html"
    copy.write_text(report_html.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"), encoding="utf-8")
    try:
        p = chromium(
            "--window-size=1400,1000", "--hide-scrollbars", "--virtual-time-budget=20000", "--dump-dom", copy.as_uri()
        )
    finally:
        copy.unlink()
    m = re.search(r'<pre id="hydrorig-probe">(.*?)</pre>', p.stdout, re.S)
    assert m, f"the probe did not run (chromium rc {p.returncode}): {p.stderr[-2000:]}"
    return json.loads(html.unescape(m.group(1)))


def test_no_table_wider_than_the_page_at_1400px(probe):
    assert probe["cw"] >= 1380
    wide = [(name, right) for name, right, _ in probe["tables"] if right > probe["cw"]]
    assert not wide, f"tables wider than the {probe['cw']} px page: {wide[:10]}"
    assert probe["sw"] <= probe["cw"], f"the page scrolls sideways: {probe['sw']} px > {probe['cw']} px"


def test_every_figure_loaded(probe, both_sets):
    drawn = sum(1 for s in both_sets.outcomes.values() for o in s.values() for f in o.figures if Path(f).exists())
    assert drawn >= 50
    assert probe["imgs"] == drawn
    assert probe["broken"] == []


def test_every_claim_link_resolves(probe, report_html, both_sets):
    assert probe["links"] > 200
    assert probe["dead"] == []
    text = report_html.read_text(encoding="utf-8")
    ids = {r["claim_id"] for r in both_sets.rows}
    for cid in ids:  # every claim has its row and is linked to it
        assert f'id="claim-{cid}"' in text
        assert f'href="#claim-{cid}"' in text
    # the summary's links to claims resolve as well (they are among the in-page links checked above)
    summary = text.split('<h2 id="rule">')[0]
    assert len(re.findall(r'href="#claim-', summary)) >= 10


def test_file_links_resolve(report_html):
    text = report_html.read_text(encoding="utf-8")
    hrefs = [unquote(h) for h in re.findall(r'href="([^"#][^"]*)"', text)]
    assert "claims.csv" in hrefs
    assert sum(h.endswith("metrics.csv") for h in hrefs) >= 10
    for h in hrefs:
        assert not re.match(r"(https?:|//|file:)", h), h
        assert (report_html.parent / h).exists(), f"{h} does not exist beside the report"


def test_print_shows_every_sets_verdicts(report_html, both_sets, tmp_path, chromium):
    if shutil.which("pdftotext") is None:
        pytest.skip("pdftotext (poppler-utils) is not installed")
    pdf = tmp_path / "report.pdf"
    p = chromium(
        "--no-pdf-header-footer",
        f"--print-to-pdf={pdf}",
        "--virtual-time-budget=20000",
        report_html.as_uri(),
        timeout=400,
    )
    assert pdf.exists() and pdf.stat().st_size > 100_000, p.stderr[-2000:]
    txt = subprocess.run(["pdftotext", "-layout", str(pdf), "-"], capture_output=True, text=True, timeout=200).stdout
    lines = txt.splitlines()
    sets = list(both_sets.sets)
    verdict = {(r["params"], r["claim_id"]): r["verdict"] for r in both_sets.rows}
    missing = []
    for cid in dict.fromkeys(r["claim_id"] for r in both_sets.rows):
        want = [verdict[(s, cid)] for s in sets]
        # the verdict matrix: one line per claim, the id first and every set's verdict last
        if not any(ln.split()[:1] == [cid] and ln.split()[-len(sets) :] == want for ln in lines if ln.strip()):
            missing.append((cid, want))
    assert not missing, f"printed verdict rows missing or cut off: {missing[:10]}"
    # the claims tables: a row per claim and set, each starting its set's cells with the set's name
    for s in sets:
        n = len(re.findall(rf"(?<![\w-]){re.escape(s)}(?![\w-])", txt))
        assert n >= len(verdict) / len(sets), (s, n)
    # the right-most column of the claims tables (the reason) is printed too
    assert txt.count("from the published value") >= 50
