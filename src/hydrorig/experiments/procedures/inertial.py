"""``inertial-redesign``: the flywheel load (Section 5.3, Figures 5.11-5.13): the original
controller with and without the bypass, then the thesis's redesign of the swashplate PID on
the loop's two modes (hydrorig.tuning.inertial), at every backpressure."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...plotting import published as P
from ...plotting.plots import time_panels
from ...tuning import inertial as TI
from ...tuning import ziegler_nichols
from ..spec import ExperimentError, Field
from ._common import NAN, step_measure, stop_fraction, tag
from .base import Procedure

FIELDS: dict[str, Field] = {
    "inertial.k_start": Field(
        "float", lo=1e-6, doc="first P gain of the probe (V/deg); absent: the set's controller gain"
    ),
    "inertial.k_max": Field("float", default=2.0, lo=1e-6, doc="largest P gain of the probe (V/deg)"),
    "inertial.acceptable_settling": Field(
        "quantity", "s", default=1.0, lo=0.0, doc="a response that settles later than this is not acceptable"
    ),
    "measure.step_at": Field("quantity", "s", required=True, lo=0.0),
    "measure.settling_band": Field("float", default=0.05, lo=1e-4, hi=0.5),
    "measure.limit_cycle_window": Field("window", "s", required=True),
    "measure.final_window": Field("window", "s"),
    "figures.original_at": Field("texts"),
    "figures.redesign_at": Field("texts"),
}

CONTROLLERS = ("original-no-bypass", "original-bypass", "design-swash-mode", "design-motor-mode")


def _validate(exp) -> None:
    if exp.points_key != "load.backpressure":
        raise ExperimentError(
            exp.origin,
            "operating_points.key",
            f"{exp.points_key!r}: the inertial test sweeps the backpressure",
            "'load.backpressure'",
        )
    if len(exp.rig.get("command.values", ())) != 2:
        raise ExperimentError(
            exp.origin, "rig.command.values", "expected the two speeds of the step", 'e.g. ["40 rad/s", "100 rad/s"]'
        )


def _plan(exp) -> int:
    return len(exp.points) * 6


def _over(kp, ki, kd) -> dict:
    return {
        "swash_controller.kind": "pid",
        "swash_controller.kp": f"{kp:.10g} V/deg",
        "swash_controller.ki": f"{ki:.10g} V/(deg*s)",
        "swash_controller.kd": f"{kd:.10g} V*s/deg",
    }


def _run(ctx) -> None:
    exp = ctx.exp
    ts = exp["measure.step_at"]
    lw = exp["measure.limit_cycle_window"]
    cfg = {
        "signal": "motor_speed_rad_s",
        "step_at": ts,
        "initial": "command",
        "final": "window",
        "final_window": exp.get("measure.final_window") or lw,
        "band": exp.get("measure.settling_band"),
        "lc_signal": "motor_speed_rad_s",
        "lc_window": lw,
    }
    sc0 = ctx.scenario({"load.backpressure": 0.0})
    w0, w1 = sc0.command_values[0], sc0.command_values[-1]
    dur = sc0.duration
    npts = len(exp.points)
    keys = (
        "limit_cycle",
        "lc_frequency_Hz",
        "lc_amplitude",
        "settling_time_ms",
        "percent_overshoot",
        "undershoot_percent",
        "rise_time_ms",
        "final",
        "swash_rms_deg",
        "stop_fraction",
    )
    fw = cfg["final_window"]
    vals = {c: {k: np.full(npts, NAN) for k in keys} for c in CONTROLLERS}
    probe_k = np.full(npts, NAN)
    probe_sw = np.full(npts, NAN)
    probe_mo = np.full(npts, NAN)
    every = np.zeros(npts, bool)
    store = {}
    for i in range(npts):
        label = exp.points_raw[i]
        po = ctx.point_over(i)
        runs = {"original-no-bypass": {"bypass.enabled": False}, "original-bypass": {"bypass.enabled": True}}
        designs = {}
        if TI is not None:
            bp = exp.points[i]
            probe = TI.probe_modes(
                ctx.pset,
                bp,
                k_start=exp.get("inertial.k_start"),
                k_max=exp.get("inertial.k_max"),
                duration=dur,
                t_step=ts,
                w0=w0,
                w1=w1,
            )
            ctx.outcome.runs += len(probe.gains_tried)
            ctx.advance()
            probe_k[i], every[i] = probe.kcr, probe.cycles_at_every_gain
            # the two modes as tuning.inertial.redesign picks them
            sw = probe.swash_peaks_hz[0] if probe.swash_peaks_hz else NAN
            low = [f for f in probe.speed_peaks_hz if not math.isfinite(sw) or f < 0.8 * sw]
            mo = low[0] if low else (probe.speed_peaks_hz[0] if probe.speed_peaks_hz and not math.isfinite(sw) else NAN)
            probe_sw[i], probe_mo[i] = sw, mo
            ctx.row(
                point=label,
                variant="probe (P gain raised until the loop limit-cycles)",
                kcr_V_per_deg=probe.kcr,
                swash_peaks_Hz=";".join(f"{f:.2f}" for f in probe.swash_peaks_hz),
                speed_peaks_Hz=";".join(f"{f:.2f}" for f in probe.speed_peaks_hz),
                cycles_at_every_gain=probe.cycles_at_every_gain,
                gains_tried=len(probe.gains_tried),
            )
            if math.isfinite(probe.kcr):
                runs["probe-p"] = {"bypass.enabled": False, **_over(probe.kcr, 0.0, 0.0)}
                for name, f in (("design-swash-mode", sw), ("design-motor-mode", mo)):
                    if math.isfinite(f) and f > 0:
                        d = ziegler_nichols(probe.kcr, 1.0 / f, "pid", bp)
                        designs[name] = d
                        runs[name] = {"bypass.enabled": False, **_over(d.kp, d.ki, d.kd)}
        for name, over in runs.items():
            sc = ctx.scenario(po, over, name=f"{exp.name}-{name}")
            r = ctx.simulate(sc, tag(exp.name, label, name))
            ctx.advance()
            row = {"point": label, "variant": name}
            if name in designs:
                d = designs[name]
                row.update(kp_V_per_deg=d.kp, ki_V_per_deg_s=d.ki, kd_V_s_per_deg=d.kd, design_freq_Hz=1.0 / d.pcr)
            if r is None:
                row["error"] = ctx.outcome.errors[-1][:200]
                if name in vals:
                    vals[name]["limit_cycle"][i] = 1.0
                ctx.row(**row)
                continue
            store[(i, name)] = r
            m = step_measure(r, sc, cfg)
            # the swashplate after settling (its chatter: RMS about its mean over the final window) and
            # the share of the time after the step on a hard stop
            th = np.asarray(r["swash_deg"], float)[(r.t >= fw[0]) & (r.t < fw[1] + 1e-9)]
            m["swash_rms_deg"] = float(np.std(th)) if th.size > 1 else NAN
            m["stop_fraction"] = stop_fraction(r, ctx.pset, ts)
            row.update(m)
            ctx.row(**row)
            for k in keys:
                if k in m and name in vals:
                    vals[name][k][i] = float(m[k])
        for name in CONTROLLERS + ("probe-p",):
            if name not in runs:
                ctx.advance()
    x = ctx.x()
    for c in CONTROLLERS:
        lc = np.nan_to_num(vals[c]["limit_cycle"]) > 0
        for k in keys:
            unit = {
                "lc_frequency_Hz": "Hz",
                "lc_amplitude": "rad/s",
                "settling_time_ms": "ms",
                "rise_time_ms": "ms",
                "percent_overshoot": "%",
                "undershoot_percent": "%",
                "final": "rad/s",
                "swash_rms_deg": "deg",
            }.get(k, "")
            ctx.series(f"{c}:{k}", x, vals[c][k], unit, lc=lc if k != "limit_cycle" else None)
    ctx.series("probe:kcr", x, probe_k, "V/deg")
    ctx.series("probe:swash_mode_Hz", x, probe_sw, "Hz")
    ctx.series("probe:motor_mode_Hz", x, probe_mo, "Hz")
    ctx.series("probe:cycles_at_every_gain", x, every.astype(float), "")
    ctx.note(
        "Section 5.3's redesign (hydrorig.tuning.inertial): with the flywheel, the P gain of the swashplate "
        "controller raised by factors of 1.5 from "
        + (
            f"{exp.get('inertial.k_start'):g} V/deg"
            if exp.get("inertial.k_start") is not None
            else "the set's controller gain at the steady pump pressure (Eq 3.2)"
        )
        + " until the motor speed or the swashplate angle limit-cycles; the PSD (Eq E.3) of the swashplate angle and of the motor speed there; a ZN PID on the "
        "swashplate's strongest mode and one on the motor speed's strongest lower mode (the thesis: 30 Hz and "
        "11 Hz), each run on the step without the bypass. A response counts as a limit cycle when the motor "
        f"speed oscillates over {lw[0]:g}-{lw[1]:g} s; settling time in a {100 * exp.get('measure.settling_band'):g} % band. "
        "The flywheel inertia is not published (parameter hydraulic_motor.flywheel_inertia)."
    )
    if every.any():
        ctx.note(
            "The probe's first gain already limit-cycles at "
            + ", ".join(exp.points_raw[i] for i in range(npts) if every[i])
            + ": the 'critical gain' there is only an upper bound."
        )
    _figures(ctx, store, x)


def _figures(ctx, store, x) -> None:
    if not ctx.draw:
        return

    exp = ctx.exp
    ts = exp["measure.step_at"]
    xl = (ts - 0.2, min(ts + 2.0, exp["measure.limit_cycle_window"][1]))
    want_o = exp.get("figures.original_at") or exp.points_raw
    want_r = exp.get("figures.redesign_at") or exp.points_raw
    for i, label in enumerate(exp.points_raw):
        if label in want_o:
            lines = [
                {
                    "t": store[(i, n)].t,
                    "y": store[(i, n)]["motor_speed_rad_s"],
                    "label": n.replace("original-", ""),
                    "ls": "--" if "no-" in n else "-",
                }
                for n in ("original-no-bypass", "original-bypass")
                if (i, n) in store
            ]
            if lines:
                time_panels(
                    ctx.figure_path(f"figure-5-11_{tag(label)}"),
                    [
                        {
                            "ylabel": "motor speed (rad/s)",
                            "xlim": xl,
                            "lines": lines,
                            "legend_loc": "outside",
                            "overlays": [
                                P.note("F511-lc", "without the bypass a limit cycle"),
                                P.note("F511-by", "with the bypass it settles (long settling, large undershoot)"),
                            ],
                        }
                    ],
                    title=f"Figure 5.11: flywheel, original controller, backpressure {label} ({ctx.pset.name})",
                    height=3.0,
                    width=8.5,
                    caption=f"Motor speed after the step with the flywheel at {label}, the original swashplate "
                    f"controller, with and without the bypass.",
                )
        if label in want_r:
            fig = "5-12" if label in (exp.get("figures.original_at") or ()) else "5-13"
            notes = (
                {
                    "probe-p": [
                        P.note(
                            ("F512-swash", "F512-motor"),
                            f"at the critical gain the swashplate oscillates at {P.published_text('F512-swash')}, "
                            f"the motor speed's second mode at {P.published_text('F512-motor')}",
                        )
                    ],
                    "design-swash-mode": [P.note("F512-30", "the design on the 30 Hz mode oscillates at 11 Hz")],
                    "design-motor-mode": [P.note("F512-11", "the design on the 11 Hz mode settles")],
                }
                if fig == "5-12"
                else {
                    "design-motor-mode": [
                        P.vline(
                            "F513-settle",
                            offset=ts,
                            scale=1e-3,
                            label=f"thesis: steady about {P.published_text('F513-settle')} after the step",
                        )
                    ]
                }
            )
            panels: list[dict[str, Any]] = []
            for n, ttl in (
                ("probe-p", "(a) P gain at the probe's critical gain"),
                ("original-no-bypass", "original controller"),
                ("design-swash-mode", "(b) ZN PID on the swashplate mode"),
                ("design-motor-mode", "(c) ZN PID on the motor-speed mode"),
            ):
                r = store.get((i, n))
                if r is None:
                    continue
                panels.append(
                    {
                        "ylabel": "motor speed (rad/s)",
                        "xlim": xl,
                        "title": ttl,
                        "overlays": notes.get(n, []),
                        "legend_loc": "lower right",
                        "notes_loc": "upper right",
                        "lines": [
                            {"t": r.t, "y": r["motor_speed_rad_s"], "label": "motor speed"},
                            {"t": r.t, "y": r["speed_cmd_rad_s"], "label": "command", "color": "k", "ls": ":"},
                        ],
                    }
                )
                panels.append(
                    {
                        "ylabel": "swashplate (deg)",
                        "xlim": xl,
                        "title": ttl,
                        "lines": [{"t": r.t, "y": r["swash_deg"], "label": "angle"}],
                        "legend": False,
                    }
                )
            if panels:
                time_panels(
                    ctx.figure_path(f"figure-{fig}_{tag(label)}"),
                    panels,
                    ncols=2,
                    sharex=False,
                    title=f"Figure {fig.replace('-', '.')}: redesign of the DC motor controller with the flywheel, "
                    f"{label} ({ctx.pset.name})",
                    height=2.1,
                    caption=f"Motor speed and swashplate angle after the step with the flywheel at {label}: the "
                    f"probe's P gain, the original controller and the two Ziegler-Nichols redesigns, all "
                    f"without the bypass.",
                )


PROCEDURE = Procedure("inertial-redesign", FIELDS, _run, _plan, _validate, __doc__ or "")
