"""The reproduction report as one self-contained HTML file (figures embedded as base64 PNG,
styles inline, no external resource)."""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from pathlib import Path
from typing import Sequence

from ..io import atomic_path
from .claims import RULE_TEXT

__all__ = ["write_report", "CHAPTERS"]

#: report sections, in the thesis's order
CHAPTERS = (
    ("3", "chapter-3", "Chapter 3: controller design of the DC-motor-controlled pump"),
    ("4", "chapter-4", "Chapter 4: controller design of the bypass flow control system"),
    ("5", "chapter-5", "Chapter 5: experimental verification of the bypass flow control concept"),
    ("B", "appendix-b-c", "Appendices B-C: the model's own numbers"),
)

EXPERIMENT_OF_CLAIM = {"model": "model-constants"}

CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;max-width:1200px;padding:1em 2em;color:#222;line-height:1.4}
h1{font-size:1.6em;margin-bottom:.2em} h2{border-bottom:2px solid #1f4e9c;padding-bottom:.2em;margin-top:2em}
h3{margin-top:1.6em;color:#1f4e9c} table{border-collapse:collapse;margin:.6em 0;font-size:.86em;width:100%}
th,td{border:1px solid #ccc;padding:.25em .45em;vertical-align:top;text-align:left} th{background:#eef2f8}
td.num{text-align:right;white-space:nowrap} .v{font-weight:600;padding:.05em .45em;border-radius:.3em;white-space:nowrap}
.v-yes{background:#d4edda;color:#155724}.v-partly{background:#fff3cd;color:#856404}.v-no{background:#f8d7da;color:#721c24}
.note{color:#555;font-size:.92em} figure{display:inline-block;margin:.4em;vertical-align:top;max-width:48%}
figure img{max-width:100%;border:1px solid #ddd} figcaption{font-size:.8em;color:#555}
.proc{background:#f7f7f7;border-left:4px solid #1f4e9c;padding:.4em .8em;font-size:.92em}
.warn{background:#fff3cd;border:1px solid #e0c060;padding:.5em 1em} code{font-size:.92em}
ul.rule li{margin:.2em 0}
"""

SCRIPT = """<script>
window.addEventListener('load', function () {
  var imgs = Array.prototype.slice.call(document.images);
  var broken = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; }).length;
  document.body.setAttribute('data-images', String(imgs.length));
  document.body.setAttribute('data-broken-images', String(broken));
});
</script>"""


def _e(x) -> str:
    return html.escape(str(x), quote=True)


def _badge(v: str) -> str:
    return f'<span class="v v-{_e(v)}">{_e(v)}</span>'


def _img(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img alt="{_e(Path(path).stem)}" src="data:image/png;base64,{data}">'


def _published(r: dict) -> str:
    p = r["published"]
    if r["kind"] == "range" and (r.get("low") or r.get("high")):
        return f"{_e(p)} <span class='note'>[{_e(r.get('low') or '-')}, {_e(r.get('high') or '-')}]</span>"
    return _e(p)


def _rule_html() -> str:
    items, cur = [], []
    for line in RULE_TEXT.splitlines():
        s = line.strip()
        if s.startswith("- "):
            if cur:
                items.append(" ".join(cur))
            cur = [s[2:]]
        elif s:
            cur.append(s)
    if cur:
        items.append(" ".join(cur))
    return "<ul class='rule'>" + "".join(f"<li>{_e(i)}</li>" for i in items) + "</ul>"


def _summary(res, rows) -> str:
    out = ["<table><tr><th>parameter set</th><th>claims</th><th>yes</th><th>partly</th><th>no</th>"
           "<th>yes, predictions</th><th>yes, derived</th><th>experiments failed</th><th>time (s)</th></tr>"]
    for s in res.sets:
        rs = [r for r in rows if r["params"] == s]
        n = len(rs)
        c = {v: sum(r["verdict"] == v for r in rs) for v in ("yes", "partly", "no")}
        pred = [r for r in rs if r["basis"] == "prediction"]
        der = [r for r in rs if r["basis"] == "derived"]
        yp = sum(r["verdict"] == "yes" for r in pred)
        yd = sum(r["verdict"] == "yes" for r in der)
        fails = res.failures.get(s, {})
        out.append(f"<tr><td><b>{_e(s)}</b></td><td class='num'>{n}</td>"
                   + "".join(f"<td class='num'>{c[v]} ({100 * c[v] / max(n, 1):.0f} %)</td>" for v in ("yes", "partly", "no"))
                   + f"<td class='num'>{yp} of {len(pred)} ({100 * yp / max(len(pred), 1):.0f} %)</td>"
                   f"<td class='num'>{yd} of {len(der)}</td><td>{_e(', '.join(fails) or 'none')}</td>"
                   f"<td class='num'>{res.per_set_s.get(s, math.nan):.1f}</td></tr>")
    out.append("</table>")
    return "".join(out)


def _largest(rows, s, n=5) -> str:
    """The claims of set ``s`` that limit cycles leave unjudged, then the ``n`` largest value
    disagreements among the rest (relative error), each with its reason."""
    mine = [r for r in rows if r["params"] == s]
    lc = [r for r in mine if r["verdict"] == "no" and "no settled response" in r["note"]]
    cand = []
    for r in mine:
        if r["verdict"] == "yes" or r in lc:
            continue
        v = r.get("_value")
        try:
            pub = float(r["published"])
        except ValueError:
            pub = math.nan
        if r["kind"] == "value" and v is not None and math.isfinite(v) and math.isfinite(pub) and pub != 0:
            cand.append((abs(v - pub) / abs(pub), r))
    cand.sort(key=lambda t: -t[0])
    txt = ""
    if lc:
        txt += (f"<p><b>{len(lc)} claim(s) are 'no' because every run they rest on limit-cycles</b> (the metric of a "
                f"response that never settles is not judged): {_e(', '.join(r['claim_id'] for r in lc))}.</p>")
    items = [f"<li><b>{_e(r['claim_id'])}</b> ({_e(r['thesis_ref'])}, {_e(r['quantity'])}): published {_e(r['published'])} "
             f"{_e(r['unit'])}, simulated {_e(r['simulated'])} ({100 * e:.0f} % off). <span class='note'>{_e(r['note'])}</span></li>"
             for e, r in cand[:n]]
    txt += (f"<p>The {len(items)} largest disagreements of a settled value:</p><ol>" + "".join(items) + "</ol>") if items else \
        "<p>No settled value disagrees.</p>"
    other = [r for r in mine if r["verdict"] == "no" and r not in lc and r.get("_value") is None]
    if other:
        txt += ("<p class='note'>Other 'no' without a comparable number: "
                + "; ".join(f"{_e(r['claim_id'])} ({_e(r['simulated'])})" for r in other) + ".</p>")
    return txt


def _claims_table(rows_by_set: dict, claims: list[dict], sets: Sequence[str]) -> str:
    head = "<tr><th>claim</th><th>thesis</th><th>quantity (condition)</th><th>kind / basis</th><th>published</th>"
    for s in sets:
        head += f"<th>simulated: {_e(s)}</th><th>verdict</th><th>why</th>"
    out = ["<table>", head + "</tr>"]
    for cl in claims:
        cid = cl["claim_id"]
        out.append(f"<tr id='claim-{_e(cid)}'><td><b>{_e(cid)}</b></td><td>{_e(cl['thesis_ref'])}</td>"
                   f"<td>{_e(cl['quantity'])} <span class='note'>({_e(cl['condition'])})</span></td>"
                   f"<td>{_e(cl['kind'])} / {_e(cl['basis'])}</td><td class='num'>{_published(cl)} {_e(cl['unit'])}</td>")
        for s in sets:
            r = rows_by_set.get(s, {}).get(cid)
            if r is None:
                out.append("<td>-</td><td>-</td><td></td>")
                continue
            out.append(f"<td class='num'>{_e(r['simulated'])}</td><td>{_badge(r['verdict'])}</td>"
                       f"<td class='note'>{_e(r['note'])}</td>")
        out.append("</tr>")
    out.append("</table>")
    return "".join(out)


def _deviations_html(res) -> str:
    """For every set but the literal one: what it changes from Appendix C (the literal set) and why."""
    from ..params import load as load_params

    try:
        literal = load_params("thesis")
    except Exception:  # pragma: no cover - the literal set ships with hydrorig
        return ""
    parts = []
    for s in res.sets:
        ps = res.psets.get(s) or load_params(s)
        if ps.name == literal.name:
            continue
        dev = ps.differences(literal)
        if not dev:
            continue
        parts.append(f"<h3>{_e(ps.name)}: {len(dev)} value(s) that differ from <code>thesis</code> (Appendix C)</h3>"
                     "<p class='note'>Each is a deviation from the published parameters, made to match the published "
                     "results (fitted by <code>hydrorig calibrate</code>, held, or recalibrated), with its bound and "
                     "justification as the set file gives it.</p>"
                     "<table><tr><th>key</th><th>thesis</th><th>this set</th><th>source and justification</th></tr>"
                     + "".join(f"<tr><td><code>{_e(k)}</code></td><td class='num'>{_e(a)}</td><td class='num'>{_e(b)}</td>"
                               f"<td class='note'>{_e(src)}</td></tr>" for k, a, b, src in dev)
                     + "</table>")
    return "".join(parts)


def write_report(path: str | Path, res, claims: list[dict]) -> Path:
    """Render ``report.html`` for a :class:`~hydrorig.report.reproduce.ReproduceResult`."""
    from .. import __version__
    from ..experiments import load_experiment, shipped_experiments
    from ..params import load as load_params

    rows = res.rows
    rows_by_set = {s: {r["claim_id"]: r for r in rows if r["params"] == s} for s in res.sets}
    names = [n for n in shipped_experiments()]
    extra = sorted({n for s in res.outcomes.values() for n in s} - set(names))
    names += extra
    exps = {}
    for n in names:
        o = next((res.outcomes[s][n] for s in res.sets if n in res.outcomes.get(s, {})), None)
        exps[n] = o.experiment if o is not None else load_experiment(n)
    P = []
    P.append("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>hydrorig reproduction report</title><style>{CSS}</style></head><body>")
    when = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    P.append("<h1>hydrorig reproduction report</h1>")
    P.append(f"<p class='note'>The thesis's test campaign (Chapters 3-5) run on the virtual rig, every published result "
             f"beside the simulated one. hydrorig {_e(__version__)}, {when}; parameter sets: {_e(', '.join(res.sets))}; "
             f"{sum(len(v) for v in res.outcomes.values())} experiments run in {res.wall_s:.1f} s. "
             f"Reproduce with <code>hydrorig reproduce --out DIR</code>.</p>")
    if res.quick:
        P.append("<p class='warn'><b>Quick run</b> (<code>--quick</code>): shortened experiments (fewer operating points "
                 "and repeats). Claims at points that were not run are 'no' (not measured). This is not a reproduction.</p>")
    P.append("<nav><b>Contents:</b> <a href='#summary'>Summary</a> &middot; <a href='#rule'>Verdict rule</a> &middot; "
             + " &middot; ".join(f"<a href='#{cid}'>{_e(title.split(':')[0])}</a>" for _, cid, title in CHAPTERS)
             + " &middot; <a href='#sets'>Parameter sets</a></nav>")
    P.append("<h2 id='summary'>Summary</h2>")
    P.append(_summary(res, rows))
    P.append("<p class='note'>Targets (SPEC): with the calibrated set at least 70 % of all claims and 60 % of the "
             "predictions 'yes', every trend right, no limit cycle in the constant-load campaign. 'derived' claims are "
             "inputs, calibration points or arithmetic of published values.</p>")
    for s in res.sets:
        P.append(f"<h3>Largest disagreements: {_e(s)}</h3>")
        P.append(_largest(rows, s))
    P.append("<h2 id='rule'>Verdict rule</h2>")
    P.append("<p>Every claim of <code>data/claims.csv</code> gets a simulated value and a verdict by this rule "
             "(hydrorig.report.claims):</p>" + _rule_html())
    for chap, cid, title in CHAPTERS:
        P.append(f"<section id='{cid}'><h2>{_e(title)}</h2>")
        for n in names:
            e = exps[n]
            if e.chapter != chap:
                continue
            P.append(f"<h3 id='exp-{_e(n)}'>{_e(e.title)}</h3>")
            P.append(f"<p class='note'>Experiment <code>{_e(n)}</code> &middot; thesis {_e(e.thesis)} &middot; "
                     f"<code>hydrorig experiment run {_e(n)} --out DIR</code></p>")
            P.append(f"<div class='proc'><b>Procedure.</b> {_e(e.description)}</div>")
            cl = [c for c in claims if EXPERIMENT_OF_CLAIM.get(c.get("experiment", ""), c.get("experiment", "")) == n]
            if cl:
                P.append(_claims_table(rows_by_set, cl, res.sets))
            for s in res.sets:
                o = res.outcomes.get(s, {}).get(n)
                if o is None:
                    why = res.failures.get(s, {}).get(n, "not run")
                    P.append(f"<p class='warn'>{_e(s)}: the experiment did not complete: {_e(why)}</p>")
                    continue
                bits = [f"{o.runs} runs, {o.elapsed_s:.2f} s"]
                if o.failed_runs:
                    bits.append(f"{o.failed_runs} left the physical domain")
                P.append(f"<p><b>{_e(s)}</b> <span class='note'>({_e(', '.join(bits))})</span></p>")
                if o.notes:
                    P.append("<ul class='note'>" + "".join(f"<li>{_e(t)}</li>" for t in o.notes) + "</ul>")
                if o.errors:
                    P.append(f"<p class='note'>First run error: {_e(o.errors[0][:300])}</p>")
                figs = [f for f in o.figures if Path(f).exists()]
                if figs:
                    P.append("<div>" + "".join(f"<figure>{_img(f)}<figcaption>{_e(s)} / {_e(Path(f).name)}</figcaption></figure>"
                                               for f in figs) + "</div>")
        P.append("</section>")
    P.append("<h2 id='sets'>Parameter sets</h2><table><tr><th>set</th><th>description</th><th>file</th></tr>")
    for s in res.sets:
        ps = res.psets.get(s) or load_params(s)
        P.append(f"<tr><td><b>{_e(ps.name)}</b></td><td>{_e(ps.description)}</td><td><code>{_e(ps.origin)}</code></td></tr>")
    P.append("</table>")
    P.append(_deviations_html(res))
    P.append("<p class='note'>Data: <code>claims.csv</code> beside this file; each experiment's <code>metrics.csv</code>, "
             "figures and time series under <code>&lt;set&gt;/&lt;experiment&gt;/</code>.</p>")
    P.append(SCRIPT + "</body></html>")
    text = "\n".join(P)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)
