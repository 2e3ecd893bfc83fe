"""``disturbance-rejection``: the bypass controllers against a prescribed pump flow that
overshoots and undershoots (Section 4.3.2, Figures 4.6, 4.8, 4.10), and the bypass loop's
critical gain and period (Section 4.3.1, Table 4.1)."""

from __future__ import annotations

import math
import re

import numpy as np

from ... import tuning as T
from ...plotting import published as P
from ...plotting.plots import COLORS, time_panels
from ...units import LPM, MPA
from ..spec import ExperimentError, Field
from ._common import column_field, tag
from .base import Procedure

FIELDS: dict[str, Field] = {
    "measure.signal": column_field(default="motor_speed_rad_s"),
    "measure.reference": Field("quantity", "rad/s", required=True, lo=0.0),
    "measure.window": Field("window", "s", required=True),
    "measure.valve_signal": column_field(default="valve_cmd"),
    "measure.opening_threshold": Field(
        "float", default=0.0, lo=0.0, doc="valve command (V) above which the valve counts as open"
    ),
    "critical_gain.backpressure": Field("quantity", "Pa", default=4e6, lo=0.0),
    "critical_gain.speed": Field("quantity", "rad/s", default=100.0, lo=1.0),
    "critical_gain.methods": Field("texts", default=("linearize", "simulate")),
    "critical_gain.source": Field("bool", default=True),
    "figures.groups": Field("texts", default=()),
    "figures.integrator_variant": Field("text"),
}


def _validate(exp) -> None:
    if not exp.variants:
        raise ExperimentError(exp.origin, "variants", "missing section", "[variants.NAME] tables, one per controller")
    for g in exp.get("figures.groups") or ():
        for name in (g.split(":", 1)[1] if ":" in g else g).split(","):
            name = name.strip()
            if name and name not in exp.variants:
                raise ExperimentError(
                    exp.origin,
                    "figures.groups",
                    f"variant {name!r} is not defined",
                    "names from [variants.*] separated by commas, e.g. '4.6: none, p, pi, pid'",
                )
    iv = exp.get("figures.integrator_variant")
    if iv is not None and iv not in exp.variants:
        raise ExperimentError(
            exp.origin, "figures.integrator_variant", f"variant {iv!r} is not defined", ", ".join(exp.variants)
        )


def _plan(exp) -> int:
    return len(exp.variants) * exp.repeats + 1


def _measure(r, ref: float, w, col: str, vcol: str, thr: float) -> dict:
    t = r.t
    x = r[col]
    m = (t >= w[0]) & (t < w[1] + 1e-9)
    tw, xw = t[m], x[m]
    below = np.nonzero(xw < ref)[0]
    t_above = math.nan
    if below.size:
        up = np.nonzero(xw[below[0] :] > ref)[0]
        if up.size:
            j = below[0] + up[0]
            t_above = float(tw[j - 1] + (ref - xw[j - 1]) / (xw[j] - xw[j - 1]) * (tw[j] - tw[j - 1]))
    v = r[vcol][m]
    t_open = math.nan
    if math.isfinite(t_above):
        k = np.nonzero((v > thr) & (tw >= t_above - 1e-9))[0]
        t_open = float(tw[k[0]]) if k.size else math.nan
    after = xw[tw >= t_above] if math.isfinite(t_above) else xw
    qp = r["pump_flow_m3_s"][m]
    qb = r["bypass_flow_m3_s"][m]
    return {
        "overshoot_percent": 100.0 * (float(np.max(after)) - ref) / ref,
        "undershoot_percent": 100.0 * (ref - float(np.min(xw))) / ref,
        "t_first_above_s": t_above,
        "t_valve_open_s": t_open,
        "opening_delay_s": t_open - t_above if math.isfinite(t_open) else math.nan,
        "mean_speed_rad_s": float(np.mean(xw)),
        "bypassed_percent": 100.0 * float(np.mean(qb) / np.mean(qp)) if np.mean(qp) > 0 else math.nan,
    }


def _run(ctx) -> None:
    exp = ctx.exp
    ref = exp["measure.reference"]
    w = exp["measure.window"]
    col, vcol, thr = exp.get("measure.signal"), exp.get("measure.valve_signal"), exp.get("measure.opening_threshold")
    store = {}
    for vname, vkeys in exp.variants.items():
        for k, seed in enumerate(exp.seeds):
            sc = ctx.scenario(vkeys, {"scenario.seed": seed}, name=f"{exp.name}-{vname}")
            r = ctx.simulate(sc, tag(exp.name, vname, f"r{k + 1}"))
            ctx.advance()
            row = {
                "variant": vname,
                "repeat": k + 1,
                "seed": seed,
                "controller": sc.bypass_controller if sc.bypass else "none",
                "kp": sc.params["bypass_controller.kp"] if sc.bypass else math.nan,
                "ki": sc.params["bypass_controller.ki"] if sc.bypass else math.nan,
                "kd": sc.params["bypass_controller.kd"] if sc.bypass else math.nan,
            }
            if r is None:
                row["error"] = ctx.outcome.errors[-1][:200]
                ctx.row(**row)
                continue
            m = _measure(r, ref, w, col, vcol, thr)
            row.update(m)
            ctx.row(**row)
            if k == 0:
                store[vname] = r
                for key, val in m.items():
                    ctx.scalar(f"{vname}:{key}", val)
    _critical(ctx)
    _figures(ctx, store, ref)


def _critical(ctx) -> None:
    exp = ctx.exp
    ctx.scalar("tuning_available", True)
    bp, sp, src = exp.get("critical_gain.backpressure"), exp.get("critical_gain.speed"), exp.get("critical_gain.source")
    for m in exp.get("critical_gain.methods"):
        try:
            if m == "linearize":
                cg = T.bypass_critical_gain_linear(ctx.pset, bp, sp, source=src)
            elif m == "simulate":
                cg = T.bypass_critical_gain_simulated(ctx.pset, bp, sp)
                ctx.outcome.runs += int(cg.info.get("runs") or 0)
            else:
                continue
        except (ValueError, RuntimeError) as exc:
            ctx.note(f"bypass critical gain ({m}): {exc}")
            continue
        ctx.scalar(f"kcr:{m}", cg.kcr)
        ctx.scalar(f"pcr:{m}", cg.pcr)
        ctx.row(
            variant=f"bypass critical gain ({m})",
            kcr_V_per_rad_s=cg.kcr,
            freq_Hz=cg.freq_hz,
            pcr_s=cg.pcr,
            backpressure_MPa=bp / MPA,
            speed_rad_s=sp,
        )
    ctx.advance()
    ctx.note(
        f"Bypass critical gain (Section 4.3.1, Table 4.1 corrected: K_cr = 0.021 V/(rad/s), P_cr = 0.035 s): "
        f"{bp / MPA:g} MPa backpressure, motor at {sp:g} rad/s, the pump as a prescribed flow "
        f"({'flow-source configuration of the engine' if src else 'pump at full stroke'}); linearised 1 kHz loop and "
        "simulated P loop (hydrorig.tuning). The controllers of this experiment use Table 4.1's gains, as the "
        "thesis's simulation did."
    )


def _published(fig: str, ref: float) -> list:
    """The published speeds of Figures 4.6 and 4.10 on the speed axis (percent of ``ref``)."""
    pc = ref / 100.0
    none = [
        P.hline("F46-none-os", offset=ref, scale=pc, label=f"thesis, no bypass: +{P.published_text('F46-none-os')}"),
        P.hline("F46-none-us", offset=ref, scale=-pc, label=f"thesis, no bypass: -{P.published_text('F46-none-us')}"),
    ]
    if fig == "4.6":
        return none + [
            P.hline("F46-P", offset=ref, scale=pc, label=f"thesis, P: +{P.published_text('F46-P')}"),
            P.band("F46-PIPID", offset=ref, scale=pc, label=f"thesis, PI and PID: +{P.published_text('F46-PIPID')}"),
        ]
    if fig == "4.10":
        return none + [
            P.note("F410-best", "the resettable PID overshoots least (lower than the resettable PI and the P)")
        ]
    return []


def _figures(ctx, store, ref) -> None:
    if not ctx.draw or not store:
        return

    exp = ctx.exp
    w = exp["measure.window"]
    color = {n: COLORS[j % len(COLORS)] for j, n in enumerate(exp.variants)}
    for g in exp.get("figures.groups") or ():
        if ":" in g:
            fig, names = g.split(":", 1)
        else:
            fig, names = "", g
        fig = fig.strip()
        names = [n.strip() for n in names.split(",") if n.strip() in store]
        lines = [
            {
                "t": store[n].t,
                "y": store[n][exp.get("measure.signal")],
                "label": n,
                "color": color[n],
                "ls": "-" if n != "none" else "--",
            }
            for n in names
        ]
        lines.append({"t": np.array(w), "y": np.array([ref, ref]), "label": "desired", "color": "k", "ls": ":"})
        vl = [
            {"t": store[n].t, "y": store[n]["bypass_flow_m3_s"] / LPM, "label": n, "color": color[n]}
            for n in names
            if n != "none"
        ]
        p = ctx.figure_path(f"figure-{fig.replace('.', '-')}" if fig else tag(exp.name, *names))
        time_panels(
            p,
            [
                {
                    "ylabel": "motor speed (rad/s)",
                    "xlim": w,
                    "lines": lines,
                    "legend_loc": "outside",
                    "overlays": _published(fig, ref),
                    "notes_loc": "lower left",
                },
                {"ylabel": "bypass flow (l/min)", "xlim": w, "lines": vl, "legend_loc": "outside"},
            ],
            title=f"Figure {fig}: bypass controllers ({', '.join(n for n in names)}), 100 rad/s with a 10 rad/s "
            f"sine and a 2 rad/s bias, 4 MPa ({ctx.pset.name})",
            width=8.5,
            height=2.6,
            caption=f"Motor speed and bypass flow with the pump's flow swinging about 100 rad/s (5 Hz sine), "
            f"controllers {', '.join(names)}; the overshoot and undershoot are read against 100 rad/s.",
        )
    iv = exp.get("figures.integrator_variant")
    if iv and iv in store:
        r = store[iv]
        sc = r.scenario
        kp = sc.params["bypass_controller.kp"]
        e = r[exp.get("measure.signal")] - ref

        m = re.search(r"at ([0-9.]+) s", P.claim("F48-delay")["quantity"])
        events = [
            P.vline("F48-delay", label=f"thesis: the plain PI opens the valve at {P.published_text('F48-delay')}")
        ]
        if m:
            events.insert(
                0, P.vline("F48-delay", float(m.group(1)), label=f"thesis: the overshoot begins at {m.group(1)} s")
            )
        for ev, ls in zip(events, ("--", ":")):
            ev.style = {"ls": ls}
        time_panels(
            ctx.figure_path("figure-4-8"),
            [
                {
                    "ylabel": "motor speed (rad/s)",
                    "xlim": w,
                    "legend_loc": "outside",
                    "overlays": events,
                    "lines": [
                        {"t": r.t, "y": r["motor_speed_rad_s"], "label": iv},
                        {"t": np.array(w), "y": np.array([ref, ref]), "color": "k", "ls": ":", "label": "desired"},
                    ],
                },
                {
                    "ylabel": "P output (V)",
                    "xlim": w,
                    "lines": [{"t": r.t, "y": kp * e}],
                    "overlays": events,
                    "legend": False,
                },
                {
                    "ylabel": "I output (V)",
                    "xlim": w,
                    "lines": [{"t": r.t, "y": r["bypass_integrator_V"]}],
                    "overlays": events,
                    "legend": False,
                },
                {
                    "ylabel": "valve command (V)",
                    "xlim": w,
                    "lines": [{"t": r.t, "y": r["valve_cmd"]}],
                    "overlays": events,
                    "legend": False,
                },
            ],
            title=f"Figure 4.8: the plain PI's integrator winds up during the undershoot ({ctx.pset.name})",
            height=1.8,
            width=8.5,
            caption="Motor speed and the plain PI's proportional and integral outputs and valve command "
            "(conditioned, one-sided) through the first undershoot and overshoot.",
        )


PROCEDURE = Procedure("disturbance-rejection", FIELDS, _run, _plan, _validate, __doc__ or "")
