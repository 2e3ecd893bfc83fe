"""The report's calibration section: what each calibrated set was fitted to, what its fit says
about its values, and its Chapter 5 claims as predictions beside the other sets.

For every set of the report whose sources name a calibration targets file
(:func:`hydrorig.claims.targets_of`): the targets file and its loss; the fit's record, shipped
beside the targets file as ``<set>.summary.json`` (``hydrorig calibrate --report``): evaluations,
wall time, evaluations per second, the bound flags, the correlated pairs and the parameters the
targets do not determine; the amplifier check (computed here from the set,
:func:`hydrorig.calibration.checks.amplifier_check`); the leave-one-out table
(``<set>.loo.csv``, ``hydrorig calibrate --leave-one-out``) if shipped.  Then every Chapter 5 claim
with, for each set, the simulated value, the verdict and the claim's basis for that set, and the
per-set counts of the Chapter 5 claims that are predictions.
"""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

from ..calibration.checks import amplifier_check
from ..calibration.loo import read_loo_csv
from ..claims.evaluate import targets_of
from ..params import load as load_params

__all__ = ["CHAPTER5_PHYSICS", "calibration_context", "chapter_of", "fit_record"]

#: physics a Chapter 3-4 fit cannot see, and the Chapter 3-4 test that would have identified it
CHAPTER5_PHYSICS: dict[str, str] = {
    "line.wall_compliance": (
        "the hose wall's compliance: Chapter 3's tests run the pump against a relief valve (no motor line) and "
        "Chapter 4's bypass tests are simulations of the thesis's own rigid-line model, so only Chapter 5's "
        "steps see the line; a static test on the Chapter 3 bench would have measured it: the motor line "
        "blocked, the pump displacing a known volume (the swashplate held at a small angle for a set time), "
        "the pressure rise giving the total compliance V/beta + C_wall"
    ),
    "line.wall_lag": (
        "the wall's creep (lag): seen only where the line's pressure moves quickly, in Chapter 5; the same "
        "blocked-line test with the pressure recorded after the pump stops would have shown the wall relaxing "
        "(the pressure's slow decay at constant volume)"
    ),
    "fluid.bulk_modulus": (
        "the oil's effective bulk modulus: with the hose wall it is one compliance, V/beta + C_wall; the "
        "blocked-line test separates neither (a rigid steel line of known volume would give beta alone)"
    ),
}


def chapter_of(ref: str) -> str:
    """The thesis chapter (``"3"``) or appendix (``"B"``) a claim's reference names (``"Figure
    5.4"``, ``"Section 5.4"``, ``"Eq B.6"``); ``""`` if none."""
    m = re.match(r"\s*(?:Figure|Table|Eq|Section)\s+([A-Z]|\d+)", ref or "")
    return m.group(1) if m else ""


def fit_record(targets_path: str, set_name: str, kind: str = "summary") -> dict[str, Any] | None:
    """The fit's record shipped beside its targets file (``<set>.summary.json``, the fit's
    ``--report``; ``kind="check"``: ``<set>.check.json``, ``--check SET --report``), or None."""
    cands = [Path(targets_path).parent / f"{set_name}.{kind}.json"]
    cands.append(Path(str(resources.files("hydrorig") / "calibration" / "data" / f"{set_name}.{kind}.json")))
    p = next((c for c in cands if c.is_file()), None)
    if p is None:
        return None
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def _loo(targets_path: str, set_name: str) -> list[dict[str, str]]:
    for d in (Path(targets_path).parent, Path(str(resources.files("hydrorig") / "calibration" / "data"))):
        rows = read_loo_csv(d / f"{set_name}.loo.csv")
        if rows:
            return rows
    return []


def _set_block(name: str, pset) -> dict[str, Any] | None:
    files = [f for f in targets_of(pset) if f.get("spec") is not None]
    if not files:
        return None
    f = files[0]
    spec = f["spec"]
    rec = fit_record(f["path"], name) or {}
    chk = fit_record(f["path"], name, "check") or {}
    # the check at the fitted values (hydrorig calibrate --check) where shipped, else the fit's own
    diag = chk.get("diagnostics") or rec.get("diagnostics") or {}
    corr = diag.get("correlations") or {}
    undetermined = list(corr.get("undetermined") or [])
    pairs = list(corr.get("pairs") or [])
    touched = set(undetermined) | {p["a"] for p in pairs} | {p["b"] for p in pairs}
    fits_ch5 = any(p == "*" or p.startswith("F5") for p in spec.claims)
    physics = (
        []
        if fits_ch5
        else [
            {"key": k, "text": t}
            for k, t in CHAPTER5_PHYSICS.items()
            if k in touched or k in [x.key for x in spec.free]
        ]
    )
    return {
        "set": name,
        "targets": f.get("name", Path(f["path"]).name),
        "used": f.get("used", False),
        "loss": spec.loss,
        "claims": ", ".join(spec.claims),
        "record": bool(rec),
        "check": {
            "targets": Path(str(chk.get("targets", ""))).name,
            "loss": chk.get("loss", ""),
            "misfit": chk.get("misfit"),
        }
        if chk
        else None,
        "evaluations": rec.get("evaluations"),
        "seconds": rec.get("seconds"),
        "rate": rec.get("evaluations_per_second"),
        "flags": [x for x in diag.get("bound_flags") or []],
        "pairs": pairs,
        "undetermined": undetermined,
        "at_bound": list(corr.get("at_bound") or []),
        "amplifier": [c.__dict__ for c in amplifier_check(pset)],
        "physics": physics,
        "fits_ch5": fits_ch5,
        "loo": _loo(f["path"], name),
    }


def calibration_context(res) -> dict[str, Any] | None:
    """The section's data for a :class:`~hydrorig.report.reproduce.ReproduceResult`; None when
    no set of the report is a calibration's output."""
    psets = {s: res.psets.get(s) or load_params(s) for s in res.sets}
    blocks = [b for b in (_set_block(s, p) for s, p in psets.items()) if b is not None]
    if not blocks:
        return None
    rows_by_set = {s: {r["claim_id"]: r for r in res.rows if r["params"] == s} for s in res.sets}
    first = rows_by_set[res.sets[0]]
    ch5 = [cid for cid, r in first.items() if chapter_of(r["thesis_ref"]) == "5"]
    claims = []
    for cid in ch5:
        r0 = first[cid]
        claims.append(
            {
                "id": cid,
                "ref": r0["thesis_ref"],
                "quantity": r0["quantity"],
                "cells": [
                    {
                        "set": s,
                        "simulated": rows_by_set[s][cid]["simulated"] if cid in rows_by_set[s] else "-",
                        "verdict": rows_by_set[s][cid]["verdict"] if cid in rows_by_set[s] else "no",
                        "basis": rows_by_set[s][cid].get("set_basis", "") if cid in rows_by_set[s] else "",
                    }
                    for s in res.sets
                ],
            }
        )
    counts = []
    for s in res.sets:
        c: dict[str, dict[str, int]] = {}
        for cid in ch5:
            r = rows_by_set[s].get(cid)
            if r is None:
                continue
            b = c.setdefault(r.get("set_basis") or "predicted", {"yes": 0, "partly": 0, "no": 0})
            b[r["verdict"]] += 1
        counts.append({"set": s, "bases": c})
    return {"sets": blocks, "claims": claims, "counts": counts, "report_sets": list(res.sets)}
