"""The fidelity targets a parameter set is held to (docs/report.md, targets), judged on the
report's own claim rows: the report prints, for every set, whether each was met.

- at least 70 % of all claims "yes";
- at least 60 % of the prediction claims "yes" (the headline);
- the published trends right: the rise time falling with pressure (F38-trend, F55-trend),
  the bypass removing about half of the overshoot (F54-half), the steady relative efficiency
  falling with pressure (F58-ss-lo > F58-ss-mid > F58-ss-hi);
- no limit cycle in the constant-load campaign (no run, with or without the bypass).

The targets are set for the calibrated set; the literal set (Appendix C as printed) is
shown against them too, and fails them where it limit-cycles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["TARGETS", "judge_targets"]

ALL_YES = 0.70
PRED_YES = 0.60
TREND_CLAIMS = ("F38-trend", "F55-trend", "F54-half")
EFFICIENCY_CLAIMS = ("F58-ss-lo", "F58-ss-mid", "F58-ss-hi")
CAMPAIGN = "constant-load-campaign"
LC_SERIES = ("no-bypass:limit_cycle", "bypass:limit_cycle")

#: (short name, statement) of each target
SHORT = ("70 % of all claims", "60 % of the predictions", "the published trends", "no limit cycle")
TARGETS = (
    f"at least {100 * ALL_YES:.0f} % of all claims 'yes'",
    f"at least {100 * PRED_YES:.0f} % of the prediction claims 'yes'",
    "the published trends right: rise time falling with pressure (F38-trend, F55-trend), overshoot halved by the "
    "bypass (F54-half), steady efficiency falling with pressure (F58-ss-lo > F58-ss-mid > F58-ss-hi)",
    "no limit cycle in the constant-load campaign",
)


def judge_targets(rows: Mapping[str, dict], outcomes: Mapping[str, Any]) -> list[dict]:
    """One dict per target: ``text``, ``met`` (True/False) and ``detail`` (the numbers)."""
    out = []
    n = len(rows)
    yes = sum(r["verdict"] == "yes" for r in rows.values())
    out.append(
        {
            "text": TARGETS[0],
            "met": n > 0 and yes >= ALL_YES * n,
            "detail": f"{yes} of {n} ({100 * yes / max(n, 1):.0f} %)",
        }
    )
    pred = [r for r in rows.values() if r["basis"] == "prediction"]
    py = sum(r["verdict"] == "yes" for r in pred)
    out.append(
        {
            "text": TARGETS[1],
            "met": bool(pred) and py >= PRED_YES * len(pred),
            "detail": f"{py} of {len(pred)} ({100 * py / max(len(pred), 1):.0f} %)",
        }
    )
    bad = [c for c in TREND_CLAIMS if rows.get(c, {}).get("verdict") != "yes"]
    eff_raw = [rows.get(c, {}).get("_value") for c in EFFICIENCY_CLAIMS]
    eff = [float(v) if v is not None and math.isfinite(float(v)) else math.nan for v in eff_raw]
    falling = all(np.isfinite(eff)) and eff[0] > eff[1] > eff[2]
    det = [f"{c}: {rows.get(c, {}).get('verdict', 'not judged')}" for c in TREND_CLAIMS]
    det.append(
        "steady efficiency "
        + (
            ", ".join(f"{v:.3g}" for v in eff) + " % at the three pressures"
            if all(np.isfinite(eff))
            else "not measured"
        )
        + (" (falling)" if falling else " (not falling)")
    )
    out.append({"text": TARGETS[2], "met": not bad and falling, "detail": "; ".join(det)})
    o = outcomes.get(CAMPAIGN)
    if o is None:
        out.append({"text": TARGETS[3], "met": False, "detail": "the campaign was not run"})
    else:
        pts = []
        for name in LC_SERIES:
            s = o.series.get(name)
            if s is None:
                continue
            pts += [f"{name.split(':')[0]} at {x:g} MPa" for x, y in zip(s.x, s.y) if np.isfinite(y) and y > 0.5]
        out.append(
            {
                "text": TARGETS[3],
                "met": not pts,
                "detail": "no run limit-cycles" if not pts else f"{len(pts)} limit cycle(s): " + ", ".join(pts),
            }
        )
    for t, short in zip(out, SHORT):
        t["short"] = short
    return out
