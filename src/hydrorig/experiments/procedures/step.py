"""``step-response``: a step of the command at every operating point, for every variant and
repeat; Section 2.5 metrics of the response; optionally the relative efficiency of a pair of
variants (Section 5.2.2) and a controller designed first (the valve test of Section 4.2.1).

Used by pump-step (Section 3.3.3), servo-valve-step (Section 4.2.1), proof-of-concept
(Section 4.4) and constant-load-campaign (Section 5.2).
"""

from __future__ import annotations

import math

import numpy as np

from ...analysis import (
    efficiency_windows,
    has_limit_cycle,
    relative_efficiency_flow,
    relative_efficiency_pointwise,
    relative_efficiency_ratio_of_means,
)
from ...plotting import published as P
from ...plotting.figures import plot_run
from ...plotting.plots import metric_panels, time_panels
from ...tuning import Oscillation, bypass_critical_gain_linear, classify_oscillation, ziegler_nichols
from ...units import LPM, MPA
from ..spec import ExperimentError, Field, _convert, point_unit
from ..spec import Field as F
from ._common import NAN, aggregate, column_field, signal, step_measure, stop_fraction, tag
from .base import Procedure

FIELDS: dict[str, Field] = {
    "measure.signal": column_field(required=True, doc="the response measured"),
    "measure.unit": Field("text", default="", doc="display unit of the signal, e.g. l/min"),
    "measure.filter": Field(
        "quantity", "Hz", default=0.0, lo=0.0, doc="zero-phase low-pass before measuring (0: none)"
    ),
    "measure.step_at": Field("quantity", "s", required=True, lo=0.0),
    "measure.initial": Field("choice", choices=("window", "command"), default="window"),
    "measure.initial_window": Field("window", "s"),
    "measure.final": Field("choice", choices=("window", "command"), default="window"),
    "measure.final_window": Field("window", "s"),
    "measure.settling_band": Field("float", default=0.02, lo=1e-4, hi=0.5),
    "measure.settling_ripple_factor": Field(
        "float", default=0.0, lo=0.0, hi=10.0, doc="widen the band to this many RMS of the steady ripple (0: off)"
    ),
    "measure.settling_despike": Field(
        "quantity",
        "s",
        default=0.0,
        lo=0.0,
        hi=0.05,
        doc="running-median window that removes isolated spurts before the band test (0: off)",
    ),
    "measure.steady_window": Field("window", "s"),
    "measure.limit_cycle_signal": column_field(),
    "measure.limit_cycle_window": Field("window", "s"),
    "measure.limit_cycle_min_amplitude": Field("float", lo=0.0),
    "measure.reached_fraction": Field("float", default=0.98, lo=0.5, hi=1.0),
    "efficiency.with": Field("text"),
    "efficiency.without": Field("text"),
    "efficiency.signal": column_field(),
    "efficiency.transient": Field("quantity", "s", default=0.2, lo=1e-3),
    "efficiency.total": Field("quantity", "s", default=2.0, lo=1e-3),
    "design.kind": Field("choice", choices=("none", "flow-loop-zn"), default="none"),
    "design.at": Field("quantity", "Pa", lo=0.0),
    "design.rule": Field("choice", choices=("p", "pi", "pid"), default="pid"),
    "design.command": Field("quantity", "m^3/s", lo=0.0),
    "design.window": Field("window", "s"),
    "design.duration": Field("quantity", "s", default=1.0, lo=0.1),
    "design.gain_bracket": Field("quantities", "V/(m^3/s)", lo=0.0),
    "design.rtol": Field("float", default=0.01, lo=1e-4, hi=0.5),
    "design.derivative_n": Field(
        "float",
        default=0.0,
        lo=0.0,
        hi=100.0,
        doc="derivative filter T_f = T_d / N of the designed PID (0: the set's filter)",
    ),
    "figures.style": Field(
        "choice", choices=("pump-step", "valve-step", "proof-of-concept", "constant-load"), required=True
    ),
    "figures.response_at": Field("texts"),
    "figures.zoom": Field("window", "s"),
    "ripple_check.enabled": Field("bool", default=False),
    "ripple_check.duration": Field("quantity", "s", default=3.0, lo=0.5),
    "ripple_check.window": Field("window", "s"),
    "ripple_check.speed": Field("quantity", "rad/s", default=100.0, lo=1.0),
    "ripple_check.design_backpressure": Field("quantity", "Pa", default=4e6, lo=0.0),
}


def _validate(exp) -> None:
    for k in ("efficiency.with", "efficiency.without"):
        v = exp.get(k)
        if v is not None and v not in exp.variants:
            raise ExperimentError(
                exp.origin,
                k,
                f"variant {v!r} is not defined",
                "one of " + ", ".join(map(repr, exp.variants)) if exp.variants else "define [variants.NAME] first",
            )
    if exp.get("design.kind") == "flow-loop-zn":
        for k in ("design.at", "design.command", "design.window"):
            if exp.get(k) is None:
                raise ExperimentError(exp.origin, k, "missing key", "needed with design.kind = 'flow-loop-zn'")
    if exp.get("ripple_check.enabled") and exp.get("ripple_check.window") is None:
        raise ExperimentError(exp.origin, "ripple_check.window", "missing key", "needed with ripple_check.enabled")
    _point_indices(exp, "figures.response_at")


def _point_indices(exp, key: str) -> list[int]:
    """Indices of the operating points named in ``key`` (nearest, must be within 2 %)."""
    raw = exp.get(key) or ()
    if not raw or not exp.points:
        return []
    vals = _convert(exp.origin, key, F("quantities", point_unit(exp.points_key)), list(raw))
    pts = np.asarray(exp.points)
    out = []
    for v in vals:
        i = int(np.argmin(np.abs(pts - v)))
        scale = max(abs(v), float(np.ptp(pts)) if pts.size > 1 else 1.0, 1e-12)
        if abs(pts[i] - v) <= 0.02 * scale:
            if i not in out:
                out.append(i)
        elif not exp.quick:
            raise ExperimentError(
                exp.origin, key, f"{v:g} is not one of the operating points", "values from operating_points.values"
            )
    return out


def _cfg(exp) -> dict:
    return {
        "signal": exp["measure.signal"],
        "unit": exp.get("measure.unit", ""),
        "filter_hz": exp.get("measure.filter", 0.0),
        "step_at": exp["measure.step_at"],
        "initial": exp.get("measure.initial"),
        "initial_window": exp.get("measure.initial_window"),
        "final": exp.get("measure.final"),
        "final_window": exp.get("measure.final_window"),
        "band": exp.get("measure.settling_band"),
        "band_ripple_factor": exp.get("measure.settling_ripple_factor"),
        "despike_s": exp.get("measure.settling_despike"),
        "steady_window": exp.get("measure.steady_window"),
        "lc_signal": exp.get("measure.limit_cycle_signal"),
        "lc_window": exp.get("measure.limit_cycle_window"),
        "lc_min_amplitude": exp.get("measure.limit_cycle_min_amplitude"),
        "reached_fraction": exp.get("measure.reached_fraction"),
    }


def _plan(exp) -> int:
    n = max(1, len(exp.points)) * max(1, len(exp.variants)) * exp.repeats
    if exp.get("ripple_check.enabled"):
        n += max(1, len(exp.points))
    if exp.get("design.kind") == "flow-loop-zn":
        n += 1
    return n


# --------------------------------------------------------------------------- the design stage
def _design_flow_loop(ctx) -> dict:
    """Section 4.2.1: a ZN controller for the valve's flow loop at ``design.at``: raise the P
    gain until the valve flow oscillates (bisection, tuning.classify_oscillation), then the rule."""
    exp = ctx.exp
    w0, w1 = exp["design.window"]
    dur = exp.get("design.duration")
    t_cmd = exp["measure.step_at"]
    cache: dict[float, object] = {}

    def test(k: float):
        if k not in cache:
            sc = ctx.scenario(
                {
                    "bench.relief_setting": exp["design.at"],
                    "bench.flow_kp": k,
                    "bench.flow_ki": 0.0,
                    "bench.flow_kd": 0.0,
                    "scenario.duration": dur,
                    "command.times": [0.0, t_cmd],
                    "command.values": [0.0, exp["design.command"]],
                },
                name=f"{exp.name}-design",
            )
            r = ctx.simulate(sc)
            if r is None:
                cache[k] = Oscillation("growing", math.inf, math.nan, math.inf)
            else:
                q = r["bypass_flow_m3_s"] / LPM
                cache[k] = classify_oscillation(r.t, q, w0, min(w1, r.t[-1]), floor=0.02)
        return cache[k]

    br = exp.get("design.gain_bracket") or (1e3 * 6e4, 1e6 * 6e4)
    lo, hi = float(br[0]), float(br[-1])
    while test(lo).unstable and lo > 1e-6:
        hi, lo = lo, lo / 4
    n = 0
    while not test(hi).unstable and n < 12:
        lo, hi, n = hi, hi * 3, n + 1
    rtol = exp.get("design.rtol")
    while (hi - lo) / hi > rtol and len(cache) < 60:
        mid = math.sqrt(lo * hi)
        if test(mid).unstable:
            hi = mid
        else:
            lo = mid
    osc = test(hi)
    kcr, f = 0.5 * (lo + hi), osc.frequency
    ctx.advance()
    if not (math.isfinite(f) and f > 0):
        ctx.note("flow-loop design: no sustained oscillation found; the valve runs with the rig's gains.")
        return {}
    d = ziegler_nichols(kcr, 1.0 / f, exp.get("design.rule"), exp["design.at"])
    ctx.scalar("design.kcr", kcr)
    ctx.scalar("design.freq_Hz", f)
    ctx.scalar("design.kp", d.kp)
    ctx.scalar("design.ki", d.ki)
    ctx.scalar("design.kd", d.kd)
    ctx.row(
        point=f"{exp['design.at'] / MPA:g} MPa",
        variant="flow-loop design",
        kcr_V_per_m3_s=kcr,
        freq_Hz=f,
        kp_V_per_m3_s=d.kp,
        ki_V_per_m3=d.ki,
        kd_V_s2_per_m3=d.kd,
        runs=len(cache),
    )
    ctx.note(
        f"Flow-loop controller (Section 4.2.1, designed at {exp['design.at'] / MPA:g} MPa by Ziegler-Nichols "
        f"{exp.get('design.rule').upper()} on the simulated rig): K_cr = {kcr * LPM:.4g} V/(l/min), "
        f"f_cr = {f:.1f} Hz; gains K_p = {d.kp:.4g} V/(m^3/s), K_i = {d.ki:.4g} V/m^3, K_d = {d.kd:.4g} V s^2/m^3 "
        f"(K_p = {d.kp * LPM:.4g} V/(l/min))."
    )
    out = {"bench.flow_kp": d.kp, "bench.flow_ki": d.ki, "bench.flow_kd": d.kd}
    n_d = exp.get("design.derivative_n")
    if n_d and d.kp > 0 and d.kd > 0:
        # the designed PID's derivative filter in proportion to its own derivative time
        out["bench.flow_derivative_filter"] = d.kd / d.kp / n_d
        ctx.note(
            f"Flow-loop derivative filter T_f = T_d / {n_d:g} = {1e3 * d.kd / d.kp / n_d:.3g} ms "
            f"(T_d = K_d / K_p = {1e3 * d.kd / d.kp:.3g} ms)."
        )
    return out


# --------------------------------------------------------------------------- the runs
METRICS = (
    "rise_time_ms",
    "rise_time_10_90_ms",
    "percent_overshoot",
    "undershoot_percent",
    "settling_time_ms",
    "overshoot_duration_ms",
    "steady_mean",
    "rms_ripple",
    "max_value",
    "final",
    "initial",
    "peak",
    "stop_fraction",
    "pump_flow_max_lpm",
    "pump_delivered_max_lpm",
)


def _run(ctx) -> None:
    exp = ctx.exp
    design = _design_flow_loop(ctx) if exp.get("design.kind") == "flow-loop-zn" else {}
    cfg = _cfg(exp)
    variants = exp.variants or {"run": {}}
    npts = max(1, len(exp.points))
    nrep = exp.repeats
    store: dict[tuple[int, str, int], object] = {}
    vals: dict[str, dict[str, np.ndarray]] = {
        v: {m: np.full((npts, nrep), NAN) for m in METRICS + ("limit_cycle", "reached", "failed", "eta_flow")}
        for v in variants
    }
    plan = []  # every run is independent: one batch (hydrorig.batch)
    for i in range(npts):
        pi = i if exp.points else None
        for vname, vkeys in variants.items():
            for k, seed in enumerate(exp.seeds):
                sc = ctx.scenario(design, ctx.point_over(pi), vkeys, {"scenario.seed": seed}, name=f"{exp.name}")
                label = exp.points_raw[i] if exp.points else ""
                plan.append((i, vname, k, seed, sc, label))
    done = ctx.simulate_many([(sc, tag(exp.name, label, vname, f"r{k + 1}")) for i, vname, k, seed, sc, label in plan])
    for (i, vname, k, seed, sc, label), (r, err) in zip(plan, done):
        row = {"point": label, "variant": vname, "repeat": k + 1, "seed": seed}
        if r is None:
            vals[vname]["failed"][i, k] = 1.0
            row["error"] = err[:200]
            ctx.row(**row)
            ctx.advance()
            continue
        store[(i, vname, k)] = r
        m = step_measure(r, sc, cfg)
        # what pins a value: the swashplate on a hard stop after the step; the pump's largest
        # flow, ideal (Eq B.13) and less its leakage (the valve bench: against the thesis's 19 l/min)
        m["stop_fraction"] = stop_fraction(r, ctx.pset, cfg["step_at"])
        m["pump_flow_max_lpm"] = float(np.max(r["pump_flow_m3_s"])) / LPM
        m["pump_delivered_max_lpm"] = float(np.max(r["pump_flow_m3_s"] - r["leak_flow_m3_s"])) / LPM
        if exp.get("efficiency.with"):  # Eq 2.3 per run: 1 - bypass/pump flow (leakage excluded)
            qp, qb = r["pump_flow_m3_s"], r["bypass_flow_m3_s"]
            ts = cfg["step_at"]
            win = (r.t >= ts) & (r.t < ts + exp.get("efficiency.total"))
            m["eta_flow"] = (
                float(1.0 - np.mean(qb[win]) / np.mean(qp[win])) if win.any() and np.mean(qp[win]) > 0 else NAN
            )
        for key in METRICS + ("eta_flow",):
            if key in m:
                vals[vname][key][i, k] = m[key]
        vals[vname]["limit_cycle"][i, k] = float(m.get("limit_cycle", False))
        vals[vname]["reached"][i, k] = float(m.get("reached", True))
        vals[vname]["failed"][i, k] = 0.0
        row.update(m)
        ctx.row(**row)
        ctx.advance()
    x = ctx.x() if exp.points else np.array([np.nan])  # no operating points: one run, no x
    unit = exp.get("measure.unit") or ""
    units = {
        "rise_time_ms": "ms",
        "rise_time_10_90_ms": "ms",
        "settling_time_ms": "ms",
        "overshoot_duration_ms": "ms",
        "percent_overshoot": "%",
        "undershoot_percent": "%",
        "steady_mean": unit,
        "rms_ripple": unit,
        "max_value": unit,
        "final": unit,
        "initial": unit,
        "peak": unit,
        "eta_flow": "%",
        "stop_fraction": "",
        "pump_flow_max_lpm": "l/min",
        "pump_delivered_max_lpm": "l/min",
    }
    for vname in variants:
        v = vals[vname]
        lc = np.nan_to_num(v["limit_cycle"], nan=0.0).max(axis=1) > 0
        failed = np.nan_to_num(v["failed"], nan=1.0).min(axis=1) > 0
        for key in METRICS + ("eta_flow",):
            pr = v[key] * (100.0 if key == "eta_flow" else 1.0)
            ctx.series(f"{vname}:{key}", x, aggregate(pr), units.get(key, ""), lc=lc, failed=failed, per_repeat=pr)
        ctx.series(f"{vname}:limit_cycle", x, lc.astype(float), "", lc=lc, failed=failed)
        ctx.series(f"{vname}:reached", x, np.nan_to_num(v["reached"], nan=0.0).min(axis=1), "", lc=lc, failed=failed)
    _efficiency(ctx, store, variants, x, vals)
    if exp.get("ripple_check.enabled"):
        _ripple_check(ctx, x)
    _figures(ctx, store, vals, x)


def _efficiency(ctx, store, variants, x, vals) -> None:
    exp = ctx.exp
    a, b = exp.get("efficiency.with"), exp.get("efficiency.without")
    if not a or not b:
        return

    col = exp.get("efficiency.signal") or exp["measure.signal"]
    fhz = exp.get("measure.filter", 0.0)
    wins = efficiency_windows(exp["measure.step_at"], exp.get("efficiency.transient"), exp.get("efficiency.total"))
    npts, nrep = max(1, len(exp.points)), exp.repeats
    res = {f"{kind}:{w}": np.full((npts, nrep), NAN) for kind in ("pointwise", "ratio_of_means", "flow") for w in wins}
    for i in range(npts):
        for k in range(nrep):
            ra, rb = store.get((i, a, k)), store.get((i, b, k))
            if ra is None or rb is None:
                continue
            wa, wb = signal(ra, col, "", fhz), signal(rb, col, "", fhz)
            for w, (t0, t1) in wins.items():
                try:
                    res[f"pointwise:{w}"][i, k] = relative_efficiency_pointwise(ra.t, wa, wb, t0, t1)
                    res[f"ratio_of_means:{w}"][i, k] = relative_efficiency_ratio_of_means(ra.t, wa, wb, t0, t1)
                    qp = ra["pump_flow_m3_s"]
                    res[f"flow:{w}"][i, k] = relative_efficiency_flow(ra.t, qp - ra["bypass_flow_m3_s"], qp, t0, t1)
                except ValueError:
                    pass
            ctx.row(
                point=exp.points_raw[i] if exp.points else "",
                variant=f"efficiency {a} / {b}",
                repeat=k + 1,
                seed=exp.seeds[k],
                **{f"eta_{key.replace(':', '_')}_percent": 100 * v[i, k] for key, v in res.items()},
            )
    lc = (np.nan_to_num(vals[a]["limit_cycle"]).max(axis=1) > 0) | (
        np.nan_to_num(vals[b]["limit_cycle"]).max(axis=1) > 0
    )
    for key, v in res.items():
        ctx.series(f"efficiency:{key}", x, aggregate(100 * v), "%", lc=lc, per_repeat=100 * v)
    ctx.note(
        f"Relative efficiency (Section 5.2.2, docs/conventions.md, efficiency): runs paired by seed, the mean over samples of "
        f"{col} with {a!r} over {b!r} (low-passed at {fhz:g} Hz as the thesis filtered), Eq 2.5 over "
        f"{nrep} repeat(s); windows: transient {wins['transient'][0]:g}-{wins['transient'][1]:g} s, steady "
        f"{wins['steady'][0]:g}-{wins['steady'][1]:g} s, whole {wins['whole'][0]:g}-{wins['whole'][1]:g} s. "
        "The ratio of means (Eq 2.4 read literally) and the flow-based Eq 2.3 (1 - bypass/pump flow, leakage "
        "excluded as in the thesis) are in metrics.csv."
    )


def _ripple_check(ctx, x) -> None:
    """Section 5.2.2's reason isolated: the pump as a prescribed steady flow (source-speed mode),
    the bypass with a ZN PID on the model's own bypass critical gain; steady efficiency with the
    ripple sources on and off."""
    exp = ctx.exp
    speed = exp.get("ripple_check.speed")
    try:
        cg = bypass_critical_gain_linear(ctx.pset, exp.get("ripple_check.design_backpressure"), speed, source=True)
        d = ziegler_nichols(cg.kcr, cg.pcr, "pid")
    except (ValueError, RuntimeError) as exc:
        ctx.note(f"ripple check skipped: no bypass critical gain ({exc})")
        return
    gains = {
        "bypass.controller": "resettable-pid",
        "bypass_controller.kp": f"{d.kp:.8g} V/(rad/s)",
        "bypass_controller.ki": f"{d.ki:.8g} V/rad",
        "bypass_controller.kd": f"{d.kd:.8g} V*s^2/rad",
    }
    base = {
        "scenario.circuit": "full",
        "command.kind": "source-speed",
        "command.times": [0.0],
        "command.values": [speed],
        "bypass.setpoint": speed,
        "scenario.duration": exp.get("ripple_check.duration"),
    }
    t0, t1 = exp["ripple_check.window"]
    npts = max(1, len(exp.points))
    eff = np.full((npts, exp.repeats), NAN)
    eff0 = np.full(npts, NAN)
    lcs = np.zeros(npts, bool)

    for i in range(npts):
        po = ctx.point_over(i if exp.points else None)
        for k, seed in enumerate(exp.seeds):
            runs = {}
            for by in (True, False):
                sc = ctx.scenario(
                    base,
                    po,
                    gains,
                    {"bypass.enabled": by, "ripple.enabled": True, "scenario.seed": seed},
                    name=f"{exp.name}-ripple-check",
                    base={},
                )
                runs[by] = ctx.simulate(sc)
            if runs[True] is not None and runs[False] is not None:
                r = runs[True]
                eff[i, k] = relative_efficiency_pointwise(
                    r.t, r["motor_speed_meas_rad_s"], runs[False]["motor_speed_meas_rad_s"], t0, t1
                )
                lcs[i] |= has_limit_cycle(r.t, r["motor_speed_rad_s"], t0, t1).flag
        runs0 = [
            ctx.simulate(
                ctx.scenario(
                    base,
                    po,
                    gains,
                    {"bypass.enabled": by, "ripple.enabled": False},
                    name=f"{exp.name}-ripple-check",
                    base={},
                )
            )
            for by in (True, False)
        ]
        if all(r is not None for r in runs0):
            eff0[i] = relative_efficiency_pointwise(
                runs0[0].t, runs0[0]["motor_speed_rad_s"], runs0[1]["motor_speed_rad_s"], t0, t1
            )
        ctx.row(
            point=exp.points_raw[i] if exp.points else "",
            variant="ripple check (source-speed)",
            eta_steady_ripple_on_percent=100 * float(np.nanmean(eff[i])),
            eta_steady_ripple_off_percent=100 * eff0[i],
            limit_cycle=bool(lcs[i]),
        )
        ctx.advance()
    ctx.series("ripple_check:steady_efficiency", x, aggregate(100 * eff), "%", lc=lcs, per_repeat=100 * eff)
    ctx.series("ripple_check:steady_efficiency_no_ripple", x, 100 * eff0, "%", lc=lcs)
    ctx.scalar("ripple_check.kp", d.kp)
    ctx.scalar("ripple_check.ki", d.ki)
    ctx.scalar("ripple_check.kd", d.kd)
    ctx.note(
        f"Ripple check (Section 5.2.2's explanation, isolated): the pump as a prescribed steady flow of "
        f"{speed:g} rad/s of motor speed (command.kind = source-speed, so no swashplate loop can limit-cycle), "
        f"the bypass a resettable PID with Ziegler-Nichols gains on this set's own bypass critical gain at "
        f"{exp.get('ripple_check.design_backpressure') / MPA:g} MPa (K_cr = {cg.kcr:.4g} V/(rad/s), "
        f"{cg.freq_hz:.1f} Hz: K_p = {d.kp:.4g}, K_i = {d.ki:.4g}, K_d = {d.kd:.3g}); steady efficiency over "
        f"{t0:g}-{t1:g} s with the ripple sources on and off."
    )
    if exp.get("ripple_check.enabled"):
        p = ctx.figure_path("ripple-efficiency-check")
        if p is not None:
            metric_panels(
                p,
                x,
                [
                    {
                        "ylabel": "steady relative efficiency (%)",
                        "curves": [
                            {"label": "ripple sources on", "per_repeat": 100 * eff, "lc": lcs},
                            {"label": "ripple sources off", "y": 100 * eff0, "ls": "--", "marker": "s"},
                        ],
                    }
                ],
                xlabel=f"backpressure ({exp.points_unit})",
                title=f"Why the bypass costs efficiency: ripple read as overshoot ({ctx.pset.name})",
                caption="Steady relative efficiency with the pump as a prescribed steady flow (no swashplate loop), the "
                "ripple sources on and off: what the bypass loses by answering ripple as if it were overshoot.",
            )


# --------------------------------------------------------------------------- figures
def _figures(ctx, store, vals, x) -> None:
    if not ctx.draw:
        return
    style = ctx.exp["figures.style"]
    {"pump-step": _fig_pump, "valve-step": _fig_valve, "proof-of-concept": _fig_poc, "constant-load": _fig_constant}[
        style
    ](ctx, store, vals, x)


def _lc_of(vals, v):
    return np.nan_to_num(vals[v]["limit_cycle"]).max(axis=1) > 0


def _fig_pump(ctx, store, vals, x) -> None:
    exp = ctx.exp
    v = next(iter(vals))
    ts = exp["measure.step_at"]
    zoom = exp.get("figures.zoom") or (ts - 0.05, ts + 0.3)
    for i in _point_indices(exp, "figures.response_at"):
        r = store.get((i, v, 0))
        if r is None:
            continue
        p = ctx.figure_path(f"figure-3-7_{tag(exp.points_raw[i])}")
        ovs = []
        if P.condition_x("F37-6.9") is not None and abs(P.condition_x("F37-6.9") - x[i]) < 0.05:
            ovs.append(
                P.vline(
                    "F37-6.9",
                    offset=ts,
                    scale=1e-3,
                    label=f"thesis: rise time {P.published_text('F37-6.9')} (first crossing of 14 deg)",
                )
            )
        time_panels(
            p,
            [
                {
                    "ylabel": "swashplate angle (deg)",
                    "xlim": zoom,
                    "overlays": ovs,
                    "legend_loc": "lower right",
                    "lines": [
                        {"t": r.t, "y": r["swash_cmd_deg"], "label": "desired", "color": "k", "ls": ":"},
                        {"t": r.t, "y": r["swash_deg"], "label": "simulated angle"},
                    ],
                },
                {
                    "ylabel": "pump pressure (MPa)",
                    "xlim": zoom,
                    "lines": [{"t": r.t, "y": r["pump_pressure_Pa"] / MPA}],
                },
            ],
            title=f"Figure 3.7: swashplate step 2 -> 14 deg at {exp.points_raw[i]} ({ctx.pset.name})",
            caption=f"The swashplate angle and the pump pressure after the 2 -> 14 deg step at a relief setting of "
            f"{exp.points_raw[i]} (first repeat), with the desired angle.",
        )
    lc = _lc_of(vals, v)
    xl = f"pressure ({exp.points_unit})"
    metric_panels(
        ctx.figure_path("figure-3-8"),
        x,
        [
            {
                "ylabel": "rise time (ms)",
                "overlays": [
                    P.band("F38-range"),
                    P.hline("F38-hiP", x=(6.9, None), label=f"thesis above 6.9 MPa: {P.published_text('F38-hiP')}"),
                    P.note("F38-trend", "rise time decreasing with pressure up to 6.9 MPa"),
                ],
                "curves": [{"label": "simulated tests and average", "per_repeat": vals[v]["rise_time_ms"], "lc": lc}],
            }
        ],
        xlabel=xl,
        title=f"Figure 3.8: rise time of the swashplate angle ({ctx.pset.name})",
        caption="Rise time (first crossing of the final angle) of the 2 -> 14 deg step against the relief pressure: "
        "each repeated test a marker, their mean a line.",
    )
    metric_panels(
        ctx.figure_path("figure-3-9"),
        x,
        [
            {
                "ylabel": "percent (%)",
                "overlays": [
                    P.band("F39-range", label=f"thesis overshoot: {P.published_text('F39-range')}"),
                    P.note("F39-trend", "overshoot increasing with pressure"),
                    P.note("F39-under", "undershoot small (some zero)"),
                ],
                "notes_loc": "upper left",
                "legend_loc": "center right",
                "curves": [
                    {"label": "overshoot", "per_repeat": vals[v]["percent_overshoot"], "lc": lc},
                    {"label": "undershoot", "per_repeat": vals[v]["undershoot_percent"], "lc": lc, "marker": "s"},
                ],
            }
        ],
        xlabel=xl,
        title=f"Figure 3.9: overshoot and undershoot of the swashplate angle ({ctx.pset.name})",
        caption="Percent overshoot and undershoot (docs/conventions.md, undershoot) of the swashplate angle against "
        "the relief pressure: each repeated test a marker, their mean a line.",
    )


def _fig_valve(ctx, store, vals, x) -> None:
    exp = ctx.exp
    v = next(iter(vals))
    ts = exp["measure.step_at"]
    from matplotlib import colormaps  # lazy: matplotlib only when a figure is drawn
    from matplotlib.colors import to_hex

    cmap = colormaps["viridis"]
    npt = max(1, len(exp.points) - 1)
    lines = []
    for i in range(len(exp.points)):
        r = store.get((i, v, 0))
        if r is not None:
            lines.append(
                {
                    "t": (r.t - ts) * 1e3,
                    "y": r["bypass_flow_m3_s"] / LPM,
                    "label": exp.points_raw[i],
                    "color": to_hex(cmap(0.92 * i / npt)),
                    "lw": 0.9,
                }
            )
    time_panels(
        ctx.figure_path("figure-4-3_responses"),
        [
            {
                "ylabel": "valve flow (l/min)",
                "xlim": (-10, 150),
                "legend_loc": "outside",
                "lines": lines
                + [
                    {
                        "t": np.array([-10, 0, 0, 150]),
                        "y": np.array([0, 0, 15.1, 15.1]),
                        "label": "command 15.1 l/min",
                        "color": "k",
                        "ls": ":",
                    }
                ],
                "overlays": [
                    P.vline("F43-3.45", label=f"thesis: rise {P.published_text('F43-3.45')} at 3.45 MPa"),
                    P.vline("F43-hi", label=f"thesis: rise about {P.published_text('F43-hi')} above 6 MPa"),
                    P.note("F43-fail", "below 2 MPa the flow never reaches the command"),
                ],
            }
        ],
        title=f"Figure 4.3: servo valve flow step at supply pressures ({ctx.pset.name})",
        xlabel="time after the step (ms)",
        height=3.4,
        width=8.5,
        caption="The valve's flow after the 0 -> 15.1 l/min step, one curve per supply pressure (first repeat), "
        "the valve in its closed flow loop.",
    )
    lc = _lc_of(vals, v)
    reached = np.nan_to_num(vals[v]["reached"], nan=0).min(axis=1) > 0
    fail = P.xspan("F43-fail", None, 2.0, label="thesis: fails below 2 MPa")
    metric_panels(
        ctx.figure_path("figure-4-3"),
        x,
        [
            {
                "ylabel": "rise time (ms)",
                "legend_loc": "outside",
                "overlays": [
                    fail,
                    P.point("F43-3.45"),
                    P.hline("F43-hi", x=(6.0, None), label=f"thesis above 6 MPa: about {P.published_text('F43-hi')}"),
                ],
                "curves": [
                    {
                        "label": "rise time (none where the flow is not reached)",
                        "per_repeat": vals[v]["rise_time_ms"],
                        "lc": lc,
                    }
                ],
            },
            {
                "ylabel": "overshoot (%)",
                "legend_loc": "outside",
                "overlays": [fail, P.note("F43-flat", "no appreciable change from 6.9 to 7.6 MPa")],
                "notes_loc": "lower right",
                "curves": [{"label": "overshoot", "per_repeat": vals[v]["percent_overshoot"], "lc": lc}],
            },
            {
                "ylabel": "reached 98 % of 15.1 l/min",
                "legend_loc": "outside",
                "overlays": [fail],
                "curves": [{"label": "reached (1) or not (0)", "y": reached.astype(float), "marker": "s"}],
                "ylim": (-0.1, 1.1),
            },
        ],
        xlabel=f"supply pressure ({exp.points_unit})",
        title=f"Figure 4.3: pressure influence on the servo valve ({ctx.pset.name})",
        caption="Rise time, overshoot and whether the flow reaches 98 % of the 15.1 l/min command, against the supply "
        "pressure (each repeat a marker, the mean a line).",
    )


def _fig_poc(ctx, store, vals, x) -> None:
    runs = [(vn, store[(0, vn, 0)]) for vn in vals if (0, vn, 0) in store]
    if runs:
        p = ctx.figure_path("figure-4-11")
        plot_run(
            runs,
            p,
            title=f"Figure 4.11: proof of concept, step 30 -> 100 rad/s at 0.2 s, 4 MPa ({ctx.pset.name})",
            overlays={
                0: [
                    P.note("F411-rise", "the same rise time with and without the bypass"),
                    P.note("F411-os", "with the bypass the overshoot is lower and shorter"),
                ]
            },
            caption="Motor speed, swashplate angle, pump pressure and bypass flow after the 30 -> 100 rad/s step, "
            "with and without the bypass (first repeat).",
        )


def _fig_constant(ctx, store, vals, x) -> None:
    exp = ctx.exp
    names = list(vals)
    a = exp.get("efficiency.with") or names[-1]
    b = exp.get("efficiency.without") or names[0]
    col, fhz = exp["measure.signal"], exp.get("measure.filter", 0.0)
    idx = _point_indices(exp, "figures.response_at")
    ts = exp["measure.step_at"]
    if idx:
        i = idx[0]
        runs = [(f"{vn}", store[(i, vn, 0)]) for vn in (b, a) if (i, vn, 0) in store]
        if runs:
            ovs = []
            if P.condition_x("F52-rise") is not None and abs(P.condition_x("F52-rise") - x[i]) < 0.05:
                ovs.append(
                    P.vline(
                        "F52-rise",
                        offset=ts,
                        scale=1e-3,
                        label=f"thesis: rise time about {P.published_text('F52-rise')} at {P.condition_x('F52-rise'):g} MPa",
                    )
                )
            plot_run(
                runs,
                ctx.figure_path("figure-5-2"),
                overlays={0: ovs},
                xlim=(ts - 0.2, ts + 1.0),
                title=f"Figure 5.2: step 40 -> 100 rad/s at 2 s, backpressure {exp.points_raw[i]} ({ctx.pset.name})",
                caption=f"Motor speed, swashplate angle, pump pressure and bypass flow from 0.2 s before the step to "
                f"1 s after it, backpressure {exp.points_raw[i]}, with and without the bypass (first repeat).",
            )
    panels = []
    order = sorted(idx[:4], key=lambda j: x[j])  # in pressure order
    settle = P.vline(
        "F54-settle",
        offset=ts,
        scale=1e-3,
        label=f"thesis: steady about {P.published_text('F54-settle')} after the step",
    )
    for k, i in enumerate(order):
        lines = []
        for vn, ls in ((b, "--"), (a, "-")):
            r = store.get((i, vn, 0))
            if r is not None:
                lines.append({"t": r.t, "y": signal(r, col, "", fhz), "label": vn, "ls": ls})
        ovs = [settle]
        if k == len(order) - 1:
            ovs.append(P.note("F53-trend", "overshoot increasing with backpressure"))
        panels.append(
            {
                "ylabel": "motor speed (rad/s)",
                "xlim": (ts - 0.1, ts + 0.5),
                "lines": lines,
                "overlays": ovs,
                "title": f"backpressure {exp.points_raw[i]}",
                "legend": k == 0,
                "legend_loc": "lower right",
            }
        )
    if panels:
        time_panels(
            ctx.figure_path("figure-5-3"),
            panels,
            ncols=2,
            sharex=True,
            sharey=True,
            title=f"Figure 5.3: motor speed at four backpressures, {fhz:g} Hz low-pass ({ctx.pset.name})",
            caption=f"The motor speed ({fhz:g} Hz zero-phase low-pass, as the thesis filtered) around the "
            f"40 -> 100 rad/s step at four backpressures in rising order, one y scale, with and without "
            f"the bypass (first repeat).",
        )
    lca, lcb = _lc_of(vals, a), _lc_of(vals, b)
    xl = f"backpressure ({exp.points_unit})"

    def two(metric, ylabel, overlays=(), **kw):
        return {
            "ylabel": ylabel,
            "overlays": list(overlays),
            "curves": [
                {"label": f"{b}", "per_repeat": vals[b][metric], "lc": lcb, "ls": "-"},
                {"label": f"{a}", "per_repeat": vals[a][metric], "lc": lca, "ls": "--", "marker": "s"},
            ],
            **kw,
        }

    mean_b = {m: aggregate(vals[b][m]) for m in ("percent_overshoot", "rms_ripple")}
    mean_b = {m: np.where(lcb, np.nan, y) for m, y in mean_b.items()}
    metric_panels(
        ctx.figure_path("figure-5-4"),
        x,
        [
            two(
                "percent_overshoot",
                "percent overshoot (%)",
                [
                    P.band("F54-none", label=f"thesis without bypass: {P.published_text('F54-none')}"),
                    P.curve(
                        "F54-half",
                        x,
                        P.value("F54-half") * mean_b["percent_overshoot"],
                        label=f"thesis: with bypass {P.published_text('F54-half')} x the overshoot without",
                    ),
                ],
                legend_loc="outside",
            )
        ],
        xlabel=xl,
        title=f"Figure 5.4: overshoot with and without bypass ({ctx.pset.name})",
        caption="Percent overshoot of the motor speed after the 40 -> 100 rad/s step against the backpressure, with and "
        "without the bypass: each repeated test a marker, their mean a line.",
    )
    metric_panels(
        ctx.figure_path("figure-5-5"),
        x,
        [
            two(
                "rise_time_ms",
                "rise time (ms)",
                [
                    P.band("F55-range"),
                    P.note("F55-trend", "rise time decreasing with backpressure"),
                    P.note("F55-same", "the same with and without the bypass"),
                ],
                legend_loc="outside",
            )
        ],
        xlabel=xl,
        title=f"Figure 5.5: rise time of the motor speed ({ctx.pset.name})",
        caption="Rise time (first crossing of the final speed) against the backpressure, with and without the bypass.",
    )
    metric_panels(
        ctx.figure_path("figure-5-6"),
        x,
        [
            two(
                "rms_ripple",
                "RMS ripple (rad/s)",
                [
                    P.curve(
                        "F56-ratio",
                        x,
                        P.value("F56-ratio") * mean_b["rms_ripple"],
                        label=f"thesis: with bypass {P.published_text('F56-ratio')} x the ripple without",
                    ),
                    P.note("F56-trend", "ripple increasing with backpressure (sharply above 5.2 MPa)"),
                ],
                legend_loc="outside",
                notes_loc="upper left",
            )
        ],
        xlabel=xl,
        title=f"Figure 5.6: RMS ripple of the motor speed ({ctx.pset.name})",
        caption="RMS ripple (Eq 2.2) of the steady motor speed against the backpressure, with and without the bypass.",
    )
    metric_panels(
        ctx.figure_path("figure-5-7"),
        x,
        [
            two(
                "steady_mean",
                "steady speed (rad/s)",
                [
                    P.band(
                        "F57-ss", x=(None, 6.9), label=f"thesis below 6.9 MPa: {P.claim('F57-ss')['published']} rad/s"
                    ),
                    P.note("F57-hi", "above 6.9 MPa lower with the bypass than without"),
                ],
                legend_loc="outside",
            )
        ],
        xlabel=xl,
        title=f"Figure 5.7: steady-state motor speed ({ctx.pset.name})",
        caption="Steady-state mean (Eq 2.1) of the motor speed against the backpressure, with and without the bypass.",
    )
    s = ctx.outcome.series
    if "efficiency:pointwise:transient" in s:
        pan = []
        for w, ttl, ovs in (
            ("transient", "(a) transient (200 ms)", [P.band("F58-tr")]),
            (
                "steady",
                "(b) steady (1800 ms)",
                [
                    P.points(
                        ("F58-ss-lo", "F58-ss-mid", "F58-ss-hi"),
                        [P.condition_x(c) for c in ("F58-ss-lo", "F58-ss-mid", "F58-ss-hi")],
                        [P.value(c) for c in ("F58-ss-lo", "F58-ss-mid", "F58-ss-hi")],
                        label="thesis: 100, 99, 95 % at 0, 8.6, 12 MPa",
                    )
                ],
            ),
            (
                "whole",
                "(c) whole (2-4 s)",
                [P.hline("F58-all", x=(None, 6.9), label=f"thesis below 6.9 MPa: {P.published_text('F58-all')}")],
            ),
        ):
            ser = s[f"efficiency:pointwise:{w}"]
            pan.append(
                {
                    "ylabel": "relative efficiency (%)",
                    "title": ttl,
                    "overlays": ovs,
                    "fallback_ylim": (0.0, 110.0),
                    "legend_loc": "outside",
                    "curves": [{"label": "tests and average", "per_repeat": ser.per_repeat, "lc": ser.lc}],
                }
            )
        metric_panels(
            ctx.figure_path("figure-5-8"),
            x,
            pan,
            xlabel=xl,
            title=f"Figure 5.8: relative efficiency of the bypass flow control ({ctx.pset.name})",
            caption="Relative efficiency (docs/conventions.md, efficiency) of the bypass flow control against "
            "the backpressure over the 200 ms transient, the 1.8 s steady window and the whole 2 s.",
        )


PROCEDURE = Procedure("step-response", FIELDS, _run, _plan, _validate, __doc__ or "")
