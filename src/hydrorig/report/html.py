"""The reproduction report as one self-contained HTML file (figures embedded as base64 palette
PNG, styles and script inline, no external resource), rendered from the Jinja2 template
``templates/report.html.j2``.

This module gathers what the page shows (:func:`report_context`); the template lays it out.
"""

from __future__ import annotations

import base64
import csv
import datetime as _dt
import math
import os
import platform
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path
from typing import Any

from .._version import __version__
from ..claims import AUDIT, BASES, BASIS_TEXT, OBSERVATIONS, RULE_TEXT, SCATTER, basis_counts
from ..experiments import load_experiment, shipped_experiments
from ..io import atomic_path
from ..params import SPECS
from ..params import load as load_params
from ..plotting.plots import read_meta
from ..scenarios import make_scenario
from .calibration import calibration_context
from .targets import judge_targets

__all__ = [
    "write_report",
    "render_report",
    "report_context",
    "CHAPTERS",
    "provenance",
    "published_html",
    "simulated_html",
    "figure_label",
]

#: report sections, in the thesis's order
CHAPTERS = (
    ("3", "chapter-3", "Chapter 3: controller design of the DC-motor-controlled pump"),
    ("4", "chapter-4", "Chapter 4: controller design of the bypass flow control system"),
    ("5", "chapter-5", "Chapter 5: experimental verification of the bypass flow control concept"),
    ("B", "appendix-b-c", "Appendices B-C: the model's own numbers"),
)

EXPERIMENT_OF_CLAIM = {"model": "model-constants"}

#: library versions printed in the provenance block
LIBRARIES = (
    "numpy",
    "scipy",
    "numba",
    "llvmlite",
    "matplotlib",
    "pint",
    "pyarrow",
    "pillow",
    "jinja2",
    "typer",
    "control",
    "rich",
)

_NUMERIC = re.compile(r"^[-+]?(\d+(\.\d*)?|\.\d+)(e[-+]?\d+)?( to [-+]?(\d+(\.\d*)?|\.\d+)(e[-+]?\d+)?)?$", re.I)


# --------------------------------------------------------------------------- cell texts
def _unit(u: str) -> str:
    return "" if u in ("", "-") else u


def published_html(claim: dict) -> str:
    """The published value as the table shows it (plain text; the template escapes it):
    ranges low to high ('28.8 to 29.8 Hz', '> 30 %', '100 +/- 1 rad/s (99 to 101)'), values
    with their unit, statements as written."""
    unit = _unit(claim.get("unit", ""))
    sfx = f" {unit}" if unit else ""
    p = claim.get("published", "")
    if claim.get("kind") == "range":
        lo, hi = claim.get("low") or "", claim.get("high") or ""
        if lo and hi:
            span = f"{_g(lo)} to {_g(hi)}"
            return f"{p}{sfx} ({span})" if "+/-" in p else f"{span}{sfx}"
        if lo:
            return f"> {_g(lo)}{sfx}"
        if hi:
            return f"< {_g(hi)}{sfx}"
    if claim.get("kind") == "value":
        return f"{p}{sfx}"
    return p


def _g(s: str) -> str:
    try:
        return f"{float(s):g}"
    except ValueError:
        return s


def simulated_html(row: dict) -> str:
    """The simulated value with its unit ('16.2 ms', '5.64 to 30.9 ms'); words ('limit cycle',
    'not settled', 'no peak', '3 of 8 points') as they are."""
    sim = str(row.get("simulated", ""))
    unit = _unit(row.get("unit", ""))
    if unit and _NUMERIC.match(sim.strip()):
        return f"{sim} {unit}"
    return sim


def figure_label(stem: str) -> str:
    """'figure-3-7_6.9MPa' -> 'Figure 3.7 (6.9 MPa)'; other stems: words."""
    m = re.match(r"figure-(\d+)-(\d+)(?:_(.*))?$", stem)
    if not m:
        return stem.replace("-", " ").replace("_", " ").capitalize()
    lab = f"Figure {m.group(1)}.{m.group(2)}"
    if m.group(3):
        if m.group(3) == "responses":
            lab += " (time histories)"
        else:
            lab += " (" + re.sub(r"(\d)([A-Za-z])", r"\1 \2", m.group(3)) + ")"
    return lab


def _figure_sort_key(stem: str):
    m = re.match(r"figure-(\d+)-(\d+)(?:_(.*))?$", stem)
    if not m:
        return (99, 99, stem)
    tail = m.group(3) or ""
    num = re.match(r"([\d.]+)", tail)
    return (int(m.group(1)), int(m.group(2)), 0 if not tail else 1, float(num.group(1)) if num else 0.0, tail)


def _data_uri(path: Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f"data:image/png;base64,{data}"


def _rel(path: Path, base: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), Path(base).resolve())).as_posix()


# --------------------------------------------------------------------------- summary pieces
def _rule_items() -> list[str]:
    items: list[str] = []
    cur: list[str] = []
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
    return items


def _summary(res, rows) -> list[dict]:
    """Per set: the verdicts of the predicted (the headline), fitted and derived claims apart, and all."""
    out = []
    for s in res.sets:
        rs = [r for r in rows if r["params"] == s]
        n = len(rs)
        c = {v: sum(r["verdict"] == v for r in rs) for v in ("yes", "partly", "no")}
        bc = basis_counts(rs)
        by = {b: {**bc[b], "n": sum(bc[b].values())} for b in BASES}
        pred = by["predicted"]
        out.append(
            {
                "set": s,
                "n": n,
                "counts": c,
                "pct": {v: 100 * c[v] / max(n, 1) for v in c},
                "by": by,
                "pred_yes": pred["yes"],
                "pred_n": pred["n"],
                "der_yes": by["derived"]["yes"],
                "der_n": by["derived"]["n"],
                "fit_yes": by["fitted"]["yes"],
                "fit_n": by["fitted"]["n"],
                "failed": ", ".join(res.failures.get(s, {})) or "none",
                "time_s": res.per_set_s.get(s, math.nan),
            }
        )
    return out


def _short_pin(text: str) -> str:
    """'hard stop', 'limit', 'modelled input' (the labels beside a verdict), from the pinned text."""
    kinds = []
    for part in (text or "").split("; "):
        k = part.split(":", 1)[0].strip()
        if k in ("hard stop", "limit", "modelled input") and k not in kinds:
            kinds.append(k)
    return ", ".join(kinds)


def _observations(res) -> list[dict]:
    rows = getattr(res, "observations", None) or []
    out = []
    for oid, ref, what, _ in OBSERVATIONS:
        per = []
        for s in res.sets:
            r = next((o for o in rows if o["obs_id"] == oid and o["params"] == s), None)
            per.append(
                {
                    "set": s,
                    "value": r["value"] if r else "-",
                    "holds": r["holds"] if r else "",
                    "note": r["note"] if r else "not run",
                }
            )
        out.append({"id": oid, "ref": ref, "what": what, "sets": per})
    return out


def _largest(rows, s, n=5) -> dict:
    """The claims of set ``s`` that limit cycles leave unjudged, then the ``n`` largest value
    disagreements among the rest (relative error), each with its reason."""
    mine = [r for r in rows if r["params"] == s]
    lc = [r for r in mine if r["verdict"] == "no" and r["simulated"] == "limit cycle"]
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
    items = [
        {
            "id": r["claim_id"],
            "ref": r["thesis_ref"],
            "quantity": r["quantity"],
            "published": published_html(r),
            "simulated": simulated_html(r),
            "off": 100 * e,
            "note": r["note"],
        }
        for e, r in cand[:n]
    ]
    other = [
        {"id": r["claim_id"], "simulated": simulated_html(r)}
        for r in mine
        if r["verdict"] == "no" and r not in lc and r.get("_value") is None
    ]
    return {"set": s, "lc": [r["claim_id"] for r in lc], "worst": items, "other": other}


def _targets(res, rows) -> list[dict]:
    return [
        {
            "set": s,
            "targets": judge_targets({r["claim_id"]: r for r in rows if r["params"] == s}, res.outcomes.get(s, {})),
        }
        for s in res.sets
    ]


# --------------------------------------------------------------------------- experiments
def _experiment(n, e, res, claims, rows_by_set, report_dir: Path) -> dict:
    cl = [c for c in claims if EXPERIMENT_OF_CLAIM.get(c.get("experiment", ""), c.get("experiment", "")) == n]
    claim_rows = []
    for c in cl:
        per = []
        for s in res.sets:
            r = rows_by_set.get(s, {}).get(c["claim_id"])
            per.append(
                {
                    "set": s,
                    "simulated": simulated_html(r) if r else "-",
                    "verdict": r["verdict"] if r else "",
                    "note": r["note"] if r else "not run",
                    "basis": r.get("set_basis", "") if r else "",
                    "basis_reason": r.get("basis_reason", "") if r else "",
                    "pinned": r.get("pinned", "") if r else "",
                    "pin": _short_pin(r.get("pinned", "")) if r else "",
                }
            )
        claim_rows.append(
            {
                "id": c["claim_id"],
                "ref": c["thesis_ref"],
                "quantity": c["quantity"],
                "condition": c.get("condition", ""),
                "kind": c["kind"],
                "basis": c["basis"],
                "published": published_html(c),
                "sets": per,
            }
        )
    runs, files = [], []
    figs: dict[str, dict] = {}
    for s in res.sets:
        o = res.outcomes.get(s, {}).get(n)
        if o is None:
            runs.append({"set": s, "failed": res.failures.get(s, {}).get(n, "not run")})
            continue
        bits = [f"{o.runs} runs, {o.elapsed_s:.2f} s"]
        if o.failed_runs:
            bits.append(f"{o.failed_runs} left the physical domain")
        runs.append(
            {
                "set": s,
                "failed": "",
                "info": ", ".join(bits),
                "notes": list(o.notes),
                "error": o.errors[0][:300] if o.errors else "",
            }
        )
        f = {"set": s}
        if o.metrics_csv is not None and Path(o.metrics_csv).exists():
            f["metrics"] = _rel(o.metrics_csv, report_dir)
        if o.data_files:
            d = Path(o.data_files[0]).parent
            if d.exists():
                f["data"] = _rel(d, report_dir) + "/"
                f["n_data"] = len(o.data_files)
        files.append(f)
        for p in o.figures:
            p = Path(p)
            if not p.exists():
                continue
            meta = read_meta(p)
            row = figs.setdefault(p.stem, {"key": p.stem, "label": figure_label(p.stem), "cells": {}, "published": []})
            row["cells"][s] = {
                "src": _data_uri(p),
                "title": meta["title"],
                "description": meta["description"],
                "file": _rel(p, report_dir),
                "id": f"fig-{s}-{n}-{p.stem}",
            }
            for cid, what in meta["published"]:
                if (cid, what) not in row["published"]:
                    row["published"].append((cid, what))
    fig_rows = []
    for key in sorted(figs, key=_figure_sort_key):
        row = figs[key]
        cells = [row["cells"].get(s) for s in res.sets]
        desc = next((c["description"] for c in cells if c and c["description"]), "")
        # the claims drawn, grouped by what is drawn: 'thesis: 15-35 ms (F38-range)'
        grouped: dict[str, list[str]] = {}
        for cid, what in row["published"]:
            grouped.setdefault(what, []).append(cid)
        fig_rows.append(
            {
                "key": key,
                "label": row["label"],
                "description": desc,
                "cells": [dict(c, set=s) if c else {"set": s, "missing": True} for s, c in zip(res.sets, cells)],
                "published": [{"what": w, "ids": ids} for w, ids in grouped.items()],
            }
        )
    return {
        "name": n,
        "title": e.title,
        "thesis": e.thesis,
        "description": e.description,
        "claims": claim_rows,
        "runs": runs,
        "figures": fig_rows,
        "files": files,
        "seeds": list(e.seeds),
    }


# --------------------------------------------------------------------------- parameter sets
def _parameter_tables(res) -> dict:
    psets = [res.psets.get(s) or load_params(s) for s in res.sets]
    rows = []
    for key, sp in SPECS.items():
        vals = [p.display(key) if key in p.values else "-" for p in psets]
        srcs = [p.sources.get(key, "") for p in psets]
        if len(set(srcs)) == 1:
            src = [{"set": "", "text": srcs[0]}]
        else:
            src = [{"set": p.name, "text": t} for p, t in zip(psets, srcs)]
        rows.append(
            {
                "key": key,
                "symbol": sp.symbol,
                "meaning": sp.meaning,
                "unit": sp.display_unit,
                "vals": vals,
                "differs": len(set(vals)) > 1,
                "sources": src,
            }
        )
    sets = [{"name": p.name, "description": p.description, "origin": p.origin} for p in psets]
    try:
        literal = load_params("thesis")
    except Exception:  # pragma: no cover - the literal set ships with hydrorig
        literal = None
    devs = []
    for p in psets:
        if literal is None or p.name == literal.name:
            continue
        d = p.differences(literal)
        if d:
            devs.append(
                {"set": p.name, "rows": [{"key": k, "base": a, "here": b, "source": src} for k, a, b, src in d]}
            )
    return {"sets": sets, "rows": rows, "deviations": devs}


# --------------------------------------------------------------------------- provenance
def _git(root: Path) -> dict:
    """Commit and dirtiness of the checkout hydrorig runs from (a plain install has none)."""

    def git(*args):
        return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10)

    try:
        top = git("rev-parse", "--show-toplevel")
        if top.returncode != 0 or not (root / "pyproject.toml").exists():
            return {"commit": "", "text": "not a git checkout (an installed package)"}
        head = git("rev-parse", "HEAD").stdout.strip()
        desc = git("log", "-1", "--format=%cd %s", "--date=short").stdout.strip()
        if len(desc) > 90:
            desc = desc[:87].rstrip() + "..."
        st = git("status", "--porcelain", "--untracked-files=no")
        dirty = bool(st.stdout.strip()) if st.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        return {"commit": "", "text": "git is not available"}
    state = "dirty (uncommitted changes)" if dirty else "clean" if dirty is False else "state unknown"
    return {"commit": head, "dirty": dirty, "text": f"{head[:12]} ({state}; {desc})"}


def provenance(res) -> dict:
    """What produced the report: hydrorig's version and commit, the libraries, the solver
    settings, the seeds and the parameter sets (their files)."""
    libs = []
    for name in LIBRARIES:
        try:
            libs.append((name, metadata.version(name)))
        except metadata.PackageNotFoundError:
            libs.append((name, "not installed"))
    root = Path(__file__).resolve().parents[3]
    solver = _solver_settings(res)
    return {
        "version": __version__,
        "git": _git(root),
        "python": platform.python_version(),
        "platform": f"{platform.system()} {platform.release()} ({platform.machine()})",
        "executable": sys.executable,
        "libraries": libs,
        "solver": solver,
        "when": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
        "wall_s": res.wall_s,
        "jobs": getattr(res, "jobs", None),
    }


def _solver_settings(res) -> list[dict]:
    """The solver settings of each experiment's runs (from its base scenario), grouped."""
    groups: dict[tuple, list[str]] = {}
    for n in _experiment_names(res):
        try:
            o = next((res.outcomes[s][n] for s in res.sets if n in res.outcomes.get(s, {})), None)
            e = o.experiment if o is not None else load_experiment(n)
            sc = _base_scenario(e, res)
        except Exception:  # an experiment whose base scenario cannot be built: say so below
            sc = None
        if sc is None:
            key = ("-", "-", "-", "-", "-")
        else:
            key = (
                f"{sc.control_rate:g} Hz",
                f"{1e3 / (sc.control_rate * sc.substeps):g} ms ({sc.substeps} per sample)",
                str(sc.delay_samples),
                sc.friction + (f" ({sc.friction_smoothing:g} rad/s)" if sc.friction == "tanh" else ""),
                "on" if sc.ripple else "off",
            )
        groups.setdefault(key, []).append(n)
    return [
        {
            "control_rate": k[0],
            "plant_step": k[1],
            "delay": k[2],
            "friction": k[3],
            "ripple": k[4],
            "experiments": v,
            "note": "no scenario of its own (computed from the parameters, or runs made by "
            "hydrorig.tuning with the default solver settings)"
            if k[0] == "-"
            else "",
        }
        for k, v in groups.items()
    ]


def _base_scenario(e, res):
    if not e.rig:
        return None
    ps = next(iter(res.psets.values()), None) or load_params("thesis")
    flat = dict(e.rig)
    if e.points_key and e.points_raw:
        flat[e.points_key] = e.points_raw[0]
    flat.setdefault("scenario.name", e.name)
    return make_scenario(params=ps, **flat)


def _experiment_names(res) -> list[str]:
    names = list(shipped_experiments())
    names += sorted({n for s in res.outcomes.values() for n in s} - set(names))
    return names


# --------------------------------------------------------------------------- the page
def report_context(res, claims: list[dict], report_dir: Path) -> dict:
    """Everything the template shows, as plain data."""
    rows = res.rows
    rows_by_set = {s: {r["claim_id"]: r for r in rows if r["params"] == s} for s in res.sets}
    names = _experiment_names(res)
    exps = {}
    for n in names:
        o = next((res.outcomes[s][n] for s in res.sets if n in res.outcomes.get(s, {})), None)
        exps[n] = o.experiment if o is not None else load_experiment(n)
    chapters: list[dict[str, Any]] = []
    for chap, cid, title in CHAPTERS:
        items = [
            _experiment(n, exps[n], res, claims, rows_by_set, report_dir) for n in names if exps[n].chapter == chap
        ]
        chapters.append({"id": cid, "title": title, "short": title.split(":")[0], "experiments": items})
    claims_csv = Path(res.claims_csv) if getattr(res, "claims_csv", None) else report_dir / "claims.csv"
    return {
        "sets": list(res.sets),
        "quick": res.quick,
        "n_claims": len(claims),
        "n_runs": sum(len(v) for v in res.outcomes.values()),
        "wall_s": res.wall_s,
        "summary": _summary(res, rows),
        "targets": _targets(res, rows),
        "observations": _observations(res),
        "basis_text": BASIS_TEXT,
        "audit": [{"id": k, "was": a, "now": b} for k, (a, b) in AUDIT.items()],
        "scatter": [{"id": k, "value": v, "where": w} for k, (v, w) in SCATTER.items()],
        "largest": [_largest(rows, s) for s in res.sets],
        "rule": _rule_items(),
        "chapters": chapters,
        "params": _parameter_tables(res),
        "provenance": provenance(res),
        "claims_csv": _rel(claims_csv, report_dir),
        "n_figures": sum(len(r["cells"]) for ch in chapters for e in ch["experiments"] for r in e["figures"]),
        "study": study_link(report_dir),
        "calibration": calibration_context(res),
    }


#: where ``hydrorig reproduce --with-study`` (or ``hydrorig study architectures --out OUT/study``)
#: writes the architecture study's chapter, relative to the report
STUDY_CHAPTER = Path("study") / "architectures.html"


def study_link(report_dir: Path) -> dict | None:
    """The architecture study's chapter beside the report, if it is there: its link and, from its
    table, each entry's efficiency on the Chapter 5 step at 5.18 MPa with the constant load."""
    html = Path(report_dir) / STUDY_CHAPTER
    if not html.is_file():
        return None
    rows: list[dict] = []
    table = html.with_suffix(".csv")
    try:
        with open(table, newline="", encoding="utf-8") as fh:
            for r in csv.DictReader(fh):
                if r.get("task") == "step" and r.get("load") == "constant" and r.get("backpressure") == "5.18 MPa":
                    rows.append(
                        {"entry": r["entry"], "efficiency": float(r["efficiency"]) if r["efficiency"] else None}
                    )
                elif r.get("status") == "circuit not available":
                    rows.append({"entry": r["entry"], "efficiency": None})
    except (OSError, ValueError, KeyError):
        rows = []
    return {"href": STUDY_CHAPTER.as_posix(), "rows": rows}


def _environment():
    # lazy: jinja2 only when a report page is written (the CLI's start does not pay)
    from jinja2 import Environment, PackageLoader, StrictUndefined, select_autoescape

    env = Environment(
        loader=PackageLoader("hydrorig.report", "templates"),
        autoescape=select_autoescape(["html", "j2"]),
        undefined=StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
    )
    env.filters["pct"] = lambda v: f"{v:.0f} %"
    env.filters["f1"] = lambda v: "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.1f}"
    env.filters["slug"] = lambda s: re.sub(r"[^A-Za-z0-9_.-]+", "-", str(s))
    return env


def render_report(res, claims: list[dict], report_dir: Path) -> str:
    """The page's HTML text."""
    ctx = report_context(res, claims, report_dir)
    return _environment().get_template("report.html.j2").render(**ctx)


def write_report(path: str | Path, res, claims: list[dict]) -> Path:
    """Render ``report.html`` for a :class:`~hydrorig.report.reproduce.ReproduceResult`."""
    path = Path(path)
    text = render_report(res, claims, path.parent)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path
