"""``ramp-tracking``: the pump's steady-state test (Section 3.3.2, Figure 3.6): the angle held
near full stroke, then ramped down slowly; the tracking error and the flow against the angle."""

from __future__ import annotations

import numpy as np

from ...plotting import published as P
from ...plotting.plots import time_panels
from ...units import DEG, LPM, MPA
from ..spec import Field
from ._common import column_field, tag
from .base import Procedure

FIELDS: dict[str, Field] = {
    "tracking.signal": column_field(default="swash_deg"),
    "tracking.reference": column_field(default="swash_cmd_deg"),
    "tracking.window": Field("window", "s", required=True),
    "tracking.min_command": Field("quantity", "rad", default=1 * DEG, lo=0.0),
    "tracking.visible_error": Field(
        "quantity",
        "rad",
        default=0.2 * DEG,
        lo=0.0,
        doc="the largest error that would not show on the thesis's 0-20 deg plot",
    ),
    "figures.response_at": Field("texts"),
}


def _plan(exp) -> int:
    return max(1, len(exp.points)) * exp.repeats


def _run(ctx) -> None:
    exp = ctx.exp
    t0, t1 = exp["tracking.window"]
    vis = exp.get("tracking.visible_error") / DEG
    cmin = exp.get("tracking.min_command") / DEG
    npts = max(1, len(exp.points))
    emax = np.full(npts, np.nan)
    erms = np.full(npts, np.nan)
    elag = np.full(npts, np.nan)
    runs = {}
    for i in range(npts):
        for k, seed in enumerate(exp.seeds):
            sc = ctx.scenario(ctx.point_over(i if exp.points else None), {"scenario.seed": seed})
            label = exp.points_raw[i] if exp.points else ""
            r = ctx.simulate(sc, tag(exp.name, label, f"r{k + 1}"))
            ctx.advance()
            if r is None:
                ctx.row(point=label, repeat=k + 1, seed=seed, error=ctx.outcome.errors[-1][:200])
                continue
            if k == 0:
                runs[i] = r
            th, ref = r[exp.get("tracking.signal")], r[exp.get("tracking.reference")]
            m = (r.t >= t0) & (r.t < t1) & (ref >= cmin)
            e = th[m] - ref[m]
            row = {
                "point": label,
                "repeat": k + 1,
                "seed": seed,
                "max_abs_error_deg": float(np.max(np.abs(e))) if e.size else np.nan,
                "rms_error_deg": float(np.sqrt(np.mean(e**2))) if e.size else np.nan,
                "mean_error_deg": float(np.mean(e)) if e.size else np.nan,
                "visible_difference": bool(e.size and np.max(np.abs(e)) > vis),
            }
            if k == 0:
                emax[i], erms[i], elag[i] = row["max_abs_error_deg"], row["rms_error_deg"], row["mean_error_deg"]
            ctx.row(**row)
    x = ctx.x() if exp.points else np.zeros(1)
    ctx.series("max_abs_error", x, emax, "deg")
    ctx.series("rms_error", x, erms, "deg")
    ctx.series("mean_error", x, elag, "deg")
    ctx.scalar("visible_error_deg", vis)
    ctx.note(
        f"Tracking judged while the command is above {cmin:g} deg, {t0:g}-{t1:g} s; a difference is taken as visible "
        f"on the thesis's 0-20 deg plot when it exceeds {vis:g} deg (a modelling of 'no visual difference')."
    )
    if ctx.draw:
        names = exp.get("figures.response_at") or ()
        for i, r in runs.items():
            if names and exp.points_raw[i] not in names:
                continue
            net = (r["pump_flow_m3_s"] - r["leak_flow_m3_s"]) / LPM
            tl = "time (s)"
            time_panels(
                ctx.figure_path(f"figure-3-6_{tag(exp.points_raw[i])}"),
                [
                    {
                        "ylabel": "swashplate angle (deg)",
                        "xlabel": tl,
                        "legend_loc": "upper right",
                        "lines": [
                            {"t": r.t, "y": r["swash_cmd_deg"], "label": "input", "color": "k", "ls": ":"},
                            {"t": r.t, "y": r["swash_deg"], "label": "simulated angle"},
                        ],
                    },
                    {
                        "ylabel": "error (deg)",
                        "xlabel": tl,
                        "lines": [{"t": r.t, "y": r["swash_deg"] - r["swash_cmd_deg"], "label": "angle - input"}],
                        "ylim": (-1, 1),
                        "legend_loc": "lower right",
                        "overlays": [
                            P.band(
                                "F36-track",
                                -vis,
                                vis,
                                label=f"thesis: no visible difference (here |error| < {vis:g} deg)",
                            )
                        ],
                    },
                    {
                        "ylabel": "pressure (MPa)",
                        "xlabel": tl,
                        "lines": [{"t": r.t, "y": r["pump_pressure_Pa"] / MPA}],
                        "legend": False,
                    },
                    {
                        "ylabel": "flow (l/min)",
                        "xlabel": tl,
                        "lines": [{"t": r.t, "y": net, "label": "pump flow less leakage"}],
                    },
                    {
                        "ylabel": "flow (l/min)",
                        "xlabel": "swashplate angle (deg)",
                        "lines": [{"t": r["swash_deg"], "y": net}],
                        "title": "flow against angle",
                        "legend": False,
                    },
                ],
                sharex=False,
                height=1.9,
                title=f"Figure 3.6: steady-state test, 19.7 deg then -1 deg/s, relief {exp.points_raw[i]} ({ctx.pset.name})",
                caption=f"The swashplate held at 19.7 deg, then ramped down at 1 deg/s, relief setting "
                f"{exp.points_raw[i]}: the angle and its input, the tracking error, the pressure, the pump's net "
                f"flow, and that flow against the angle.",
            )


PROCEDURE = Procedure("ramp-tracking", FIELDS, _run, _plan, None, __doc__ or "")
