"""``critical-gain``: the pump's P loop at each relief pressure (Sections 3.1.2-3.2).

At each pressure the swashplate's critical proportional gain and the frequency of the
sustained oscillation it starts, two ways (hydrorig.tuning): the linearised 1 kHz
sample-and-hold loop (the thesis's Section 3.2 step 1, and the way the amplifier gain was
calibrated on Table 3.1 at 0 MPa, docs/conventions.md, timing) and the simulated rig (raise K_p until a
sustained limit cycle; bisection; friction on).  Then Ziegler-Nichols designs at the Table 3.3
pressures (P_cr = 1 / f_cr), the Eqs 3.2-3.4 schedule fitted through the designs, and the
Table 3.2 procedure: T_e identified at each pressure from the published Table 3.1 gain.
"""

from __future__ import annotations

import numpy as np

from ... import tuning as T
from ...params import load as load_params
from ...params import thesis_table
from ...plotting import published as P
from ...plotting.plots import metric_panels
from ...units import DEG, MPA
from ..spec import ExperimentError, Field
from .base import Procedure

FIELDS: dict[str, Field] = {
    "critical_gain.methods": Field("texts", default=("linearize", "simulate")),
    "critical_gain.primary": Field("choice", choices=("linearize", "simulate"), default="linearize"),
    "critical_gain.angle": Field("quantity", "rad", default=8 * DEG, lo=0.0, hi=20 * DEG),
    "critical_gain.step": Field("quantity", "rad", default=4 * DEG, lo=0.0, hi=20 * DEG),
    "critical_gain.duration": Field("quantity", "s", default=3.0, lo=0.5),
    "critical_gain.rtol": Field("float", default=0.01, lo=1e-4, hi=0.5),
    "critical_gain.friction": Field("bool", default=True),
    "ziegler_nichols.rule": Field("choice", choices=("p", "pi", "pid"), default="pid"),
    "ziegler_nichols.design_points": Field("quantities", "Pa", lo=0.0),
    "te_identification.enabled": Field("bool", default=True),
    "te_identification.points": Field("quantities", "Pa", lo=0.0),
    "schedule.fit": Field("bool", default=True),
}


def _validate(exp) -> None:
    for m in exp.get("critical_gain.methods"):
        if m not in ("linearize", "simulate"):
            raise ExperimentError(
                exp.origin, "critical_gain.methods", f"unknown method {m!r}", "'linearize', 'simulate'"
            )
    if exp.get("critical_gain.primary") not in exp.get("critical_gain.methods"):
        raise ExperimentError(
            exp.origin,
            "critical_gain.primary",
            "the primary method must be one of critical_gain.methods",
            ", ".join(exp.get("critical_gain.methods")),
        )
    if exp.points_key != "bench.relief_setting":
        raise ExperimentError(
            exp.origin,
            "operating_points.key",
            f"{exp.points_key!r}: the critical-gain test sweeps the relief pressure",
            "'bench.relief_setting'",
        )


def _plan(exp) -> int:
    return len(exp.points) + (
        len(exp.get("te_identification.points") or ()) if exp.get("te_identification.enabled") else 0
    )


def _nearest(pts, v):
    i = int(np.argmin(np.abs(np.asarray(pts) - v)))
    return i if abs(pts[i] - v) <= 0.02 * max(abs(v), 1e6) else None


def _run(ctx) -> None:
    exp = ctx.exp
    ctx.scalar("tuning_available", True)
    pset = ctx.pset
    methods = exp.get("critical_gain.methods")
    angle = exp.get("critical_gain.angle")
    setup = T.SimulationSetup(
        angle=angle,
        step=exp.get("critical_gain.step"),
        duration=exp.get("critical_gain.duration"),
        rtol=exp.get("critical_gain.rtol"),
    )
    friction = exp.get("critical_gain.friction")
    pts = np.asarray(exp.points)
    n = pts.size
    res = {m: (np.full(n, np.nan), np.full(n, np.nan)) for m in ("linearize", "simulate")}
    te_set = np.full(n, np.nan)
    for i, p in enumerate(pts):
        row = {"point": exp.points_raw[i], "pressure_MPa": p / MPA}
        k31, f31 = T.table_3_1_at(p / MPA, tol_mpa=0.02)
        row.update(kcr_table_3_1_V_per_deg=k31, freq_table_3_1_Hz=f31)
        if "linearize" in methods:
            try:
                cg = T.pump_critical_gain(pset, float(p), angle)
                res["linearize"][0][i], res["linearize"][1][i] = cg.kcr_deg, cg.freq_hz
                te_set[i] = cg.info.get("te_s", np.nan)
            except (ValueError, RuntimeError) as exc:
                ctx.note(f"linearised critical gain at {p / MPA:g} MPa: {exc}")
        if "simulate" in methods:
            try:
                cs = T.critical_gain_simulated(
                    pset,
                    float(p),
                    setup,
                    friction=friction,
                    guess=res["linearize"][0][i] / DEG if np.isfinite(res["linearize"][0][i]) else None,
                )
                res["simulate"][0][i], res["simulate"][1][i] = cs.kcr_deg, cs.freq_hz
                row["sim_runs"] = cs.info.get("runs")
                ctx.outcome.runs += int(cs.info.get("runs") or 0)
            except (ValueError, RuntimeError) as exc:
                ctx.note(f"simulated critical gain at {p / MPA:g} MPa: {exc}")
        row.update(
            kcr_linear_V_per_deg=res["linearize"][0][i],
            freq_linear_Hz=res["linearize"][1][i],
            kcr_simulated_V_per_deg=res["simulate"][0][i],
            freq_simulated_Hz=res["simulate"][1][i],
            te_set_ms=te_set[i] * 1e3,
        )
        ctx.row(**row)
        ctx.advance()
    x = pts / MPA
    for m, (k, f) in res.items():
        ctx.series(f"{m}:kcr", x, k, "V/deg")
        ctx.series(f"{m}:freq", x, f, "Hz")
    prim = exp.get("critical_gain.primary")
    ctx.series("kcr", x, res[prim][0], "V/deg", label=f"K_cr ({prim})")
    ctx.series("freq", x, res[prim][1], "Hz", label=f"f_cr ({prim})")
    ctx.series("te_set", x, te_set, "s")
    ctx.note(
        f"Critical gains: the primary values are by {'linearisation of the 1 kHz sampled loop' if prim == 'linearize' else 'simulation'} "
        f"at {angle / DEG:g} deg (the middle of the 2 -> 14 deg step), as the thesis computed Table 3.3 and as the amplifier "
        "gain was calibrated on Table 3.1 at 0 MPa; the simulated-rig values (raise K_p until the angle sustains an "
        f"oscillation, {setup.step / DEG:g} deg step, Coulomb friction {'on' if friction else 'off'}) are in metrics.csv "
        "and Figure 3.2. Coulomb friction damps small oscillations, so the simulated rig needs a larger gain at low pressure."
    )

    # Ziegler-Nichols designs (Table 3.3) and the schedule (Eqs 3.2-3.4)
    rule = exp.get("ziegler_nichols.rule")
    kp = np.full(n, np.nan)
    ki = np.full(n, np.nan)
    kd = np.full(n, np.nan)
    for i in range(n):
        k, f = res[prim][0][i], res[prim][1][i]
        if np.isfinite(k) and np.isfinite(f) and f > 0:
            d = T.ziegler_nichols(k, 1.0 / f, rule, pts[i])
            kp[i], ki[i], kd[i] = d.kp, d.ki, d.kd
    design_pts = exp.get("ziegler_nichols.design_points") or tuple(pts)
    idx = [j for j in (_nearest(pts, v) for v in design_pts) if j is not None]
    ctx.series("zn:kp", x[idx], kp[idx], "V/deg")
    ctx.series("zn:ki", x[idx], ki[idx], "V/(deg s)")
    ctx.series("zn:kd", x[idx], kd[idx], "V s/deg")
    for j in idx:
        t33 = T.table_3_3_at(x[j], tol_mpa=0.02) or {}
        ctx.row(
            point=exp.points_raw[j],
            variant=f"ZN {rule.upper()} design",
            pressure_MPa=x[j],
            kp_V_per_deg=kp[j],
            ki_V_per_deg_s=ki[j],
            kd_V_s_per_deg=kd[j],
            kp_table_3_3=t33.get("kp"),
            ki_table_3_3=t33.get("ki"),
            kd_table_3_3=t33.get("kd"),
        )
    if exp.get("schedule.fit"):
        # Eqs 3.2-3.4 fitted through this set's own designs (what E32/E33 judge); the thesis's
        # coefficients are its fit of its own Table 3.3, which the fitting code gives back from the
        # table (a test of the code, tests/report/test_honest_scoring.py), not a simulated value
        ok = [j for j in idx if np.isfinite(kp[j]) and kp[j] > 0 and ki[j] > 0]
        if len(ok) >= 3:
            try:
                mod = T.fit_schedule(x[ok], kp[ok], ki[ok], kd[ok], f"ZN designs of {pset.name}")
                for k_ in ("kp_a", "kp_b", "ki_a", "ki_b", "kd_c2", "kd_c1", "kd_c0"):
                    ctx.scalar(f"schedule_model.{k_}", getattr(mod, k_))
                ctx.scalar("schedule_model", mod)
                ctx.note(
                    f"Eqs 3.2-3.4 fitted through this set's {len(ok)} Ziegler-Nichols designs "
                    f"({', '.join(f'{x[j]:g}' for j in ok)} MPa): K_p = {mod.kp_a:.4g} exp({mod.kp_b:.4g} P), "
                    f"K_i = {mod.ki_a:.4g} exp({mod.ki_b:.4g} P) (the thesis's fit of its Table 3.3: "
                    f"{P.value('E32-a'):g} exp({P.value('E32-b'):g} P), {P.value('E33-a'):g} exp({P.value('E33-b'):g} P))."
                )
            except ValueError as exc:
                ctx.note(f"schedule fit of this set's designs: {exc}")
        else:
            ctx.note(f"schedule fit: only {len(ok)} usable design(s); Eqs 3.2-3.4 need 3")
        ctx.scalar("schedule_set", T.schedule_from_pset(pset))

    # Table 3.2: T_e identified from the published critical gains
    te_pts = exp.get("te_identification.points") or ()
    if exp.get("te_identification.enabled") and te_pts:
        xs, te_g, te_b = [], [], []
        for p in te_pts:
            k31, f31 = T.table_3_1_at(p / MPA, tol_mpa=0.02)
            xs.append(p / MPA)
            if not np.isfinite(k31):
                te_g.append(np.nan)
                te_b.append(np.nan)
                ctx.advance()
                continue
            try:
                est = T.identify_te(pset, float(p), k31, f31, angle=angle)
                te_g.append(est.te_gain)
                te_b.append(est.te_both)
                ctx.row(
                    point=f"{p / MPA:g} MPa",
                    variant="T_e identification (Table 3.2 procedure)",
                    pressure_MPa=p / MPA,
                    kcr_table_3_1_V_per_deg=k31,
                    te_from_gain_ms=est.te_gain * 1e3,
                    te_from_gain_and_freq_ms=est.te_both * 1e3,
                    te_table_3_2_ms=T.table_3_2_at(p / MPA, tol_mpa=0.02) * 1e3,
                    sens_dlnK_dlnTe=est.sens_gain,
                )
            except (ValueError, RuntimeError) as exc:
                te_g.append(np.nan)
                te_b.append(np.nan)
                ctx.note(f"T_e identification at {p / MPA:g} MPa: {exc}")
            ctx.advance()
        ctx.series("te:identified", xs, te_g, "s")
        ctx.series("te:identified_gain_and_freq", xs, te_b, "s")
        ctx.note(
            "T_e identification (Section 3.1.3, Table 3.2's procedure): at each pressure the electrical time constant at "
            "which this set's linearised loop is critical at the published Table 3.1 gain (gain only, as the thesis did; "
            "gain and frequency together in metrics.csv)."
        )
    _figures(ctx, x, res, te_set)


def _table_claims(prefix: str, pressures) -> list[str]:
    """The claim ids of a published table's rows (T31-k0 ... at the table's pressures)."""
    out = []
    for k, p in enumerate(pressures):
        cid = f"{prefix}{k}"
        try:
            P.claim(cid)
        except KeyError:
            continue
        if P.condition_x(cid) is not None and abs(P.condition_x(cid) - p) < 0.05:
            out.append(cid)
    return out


def _figures(ctx, x, res, te_set) -> None:
    if not ctx.draw:
        return

    t1 = thesis_table("3.1")
    s = ctx.outcome.series
    p1 = list(t1["pressure_MPa"])
    t32 = [c for c in ("T32-te0", "T32-te2", "T32-te4", "T32-te6", "T32-te8")]
    metric_panels(
        ctx.figure_path("figure-3-2"),
        x,
        [
            {
                "ylabel": "critical gain (V/deg)",
                "legend_loc": "outside",
                "overlays": [
                    P.points(
                        _table_claims("T31-k", p1) or ["T31-k0"],
                        t1["pressure_MPa"],
                        t1["critical_gain_V_per_deg"],
                        label="Table 3.1 (measured)",
                    )
                ],
                "curves": [
                    {"label": "model, linearised 1 kHz loop", "y": res["linearize"][0]},
                    {"label": "model, simulated rig (friction)", "y": res["simulate"][0], "marker": "s", "ls": "--"},
                ],
            },
            {
                "ylabel": "oscillation frequency (Hz)",
                "legend_loc": "outside",
                "overlays": [
                    P.points(
                        _table_claims("T31-f", p1) or ["T31-f0"],
                        t1["pressure_MPa"],
                        t1["frequency_Hz"],
                        label="Table 3.1 (measured)",
                    )
                ],
                "curves": [
                    {"label": "model, linearised", "y": res["linearize"][1]},
                    {"label": "model, simulated rig", "y": res["simulate"][1], "marker": "s", "ls": "--"},
                ],
            },
            {
                "ylabel": "T_e (ms)",
                "legend_loc": "outside",
                "overlays": [
                    P.points(
                        t32,
                        [P.condition_x(c) for c in t32],
                        [1e3 * P.value(c) for c in t32],
                        label="Table 3.2 (published)",
                    )
                ],
                "curves": [{"label": "this set's T_e(P)", "y": 1e3 * te_set}]
                + (
                    [
                        {
                            "label": "identified from Table 3.1 gains",
                            "y": 1e3 * np.interp(x, s["te:identified"].x, s["te:identified"].y),
                            "marker": "^",
                            "ls": "none",
                        }
                    ]
                    if "te:identified" in s and s["te:identified"].x.size
                    else []
                ),
            },
        ],
        xlabel="pressure (MPa)",
        title=f"Figure 3.2 / Table 3.1: critical gain, frequency and T_e ({ctx.pset.name})",
        caption="The pump's P loop at each relief pressure: the critical gain and the frequency of the oscillation it "
        "starts, by linearisation and on the simulated rig, against Table 3.1; the amplifier's electrical time "
        "constant T_e of this set and the one identified from Table 3.1's gains, against Table 3.2.",
    )
    sched = ctx.outcome.scalars.get("schedule_model")
    eq = ctx.outcome.scalars.get("schedule_set")
    try:
        printed = T.schedule_from_pset(load_params("thesis"))  # Eqs 3.2-3.4 as printed
    except Exception:  # pragma: no cover - the literal set ships with hydrorig
        printed = None
    xx = np.linspace(0, max(13.8, float(x.max()) if x.size else 13.8), 60)
    t3 = thesis_table("3.3")
    p3 = list(t3["pressure_MPa"])
    same = (
        printed is not None
        and eq is not None
        and all(np.allclose(getattr(eq, k)(xx), getattr(printed, k)(xx), rtol=1e-9) for k in ("kp", "ki", "kd"))
    )
    panels = []
    for key, lab, col, eqc in (
        ("kp", "K_p (V/deg)", "kp_V_per_deg", ("E32-a", "E32-b")),
        ("ki", "K_i (V/(deg s))", "ki_V_per_deg_s", ("E33-a", "E33-b")),
        ("kd", "K_d (V s/deg)", "kd_V_s_per_deg", ()),
    ):
        ovs = [
            P.points(
                _table_claims(f"T33-{key}", p3) or [f"T33-{key}0"],
                t3["pressure_MPa"],
                t3[col],
                label="Table 3.3 (the thesis's ZN designs)",
            )
        ]
        if printed is not None:
            lab_eq = "Eqs 3.2-3.4 (the thesis's fit" + (", used by this set)" if same else ")")
            ovs.append(P.curve(eqc or ovs[0].claims, xx, getattr(printed, key)(xx), label=lab_eq))
        curves = []
        if eq is not None and not same:
            curves.append(
                {"label": "this set's schedule", "y": getattr(eq, key)(xx), "color": "0.2", "ls": "-", "marker": None}
            )
        if sched is not None:
            curves.append(
                {
                    "label": "fit through this model's ZN designs",
                    "y": getattr(sched, key)(xx),
                    "ls": "--",
                    "marker": None,
                }
            )
        panels.append({"ylabel": lab, "curves": curves, "overlays": ovs, "legend_loc": "outside"})
    metric_panels(
        ctx.figure_path("figure-3-4"),
        xx,
        panels,
        xlabel="pressure (MPa)",
        title=f"Figure 3.4: nonlinear DC motor PID gains, Eqs 3.2-3.4 ({ctx.pset.name})",
        caption="The swashplate PID's gains against pressure: Table 3.3's five Ziegler-Nichols designs, the "
        "thesis's exponential and quadratic fit through them (Eqs 3.2-3.4), and the same fit through "
        "this model's own designs.",
    )


PROCEDURE = Procedure("critical-gain", FIELDS, _run, _plan, _validate, __doc__ or "")
