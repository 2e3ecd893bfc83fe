"""``ripple-spectrum``: the PSD of the steady motor speed (Eq E.3, 4096 points at 1 kHz),
its peaks attributed to the pump, motor, pistons and commutator (Section 5.2.3, Figures 5.9,
5.10), at every backpressure, with and without the bypass."""

from __future__ import annotations

import numpy as np

from ...analysis import SOURCES, attribute_peaks, find_peaks_psd, psd_e3
from ...plotting import published as P
from ...plotting.backend import pyplot
from ...plotting.plots import COLORS, metric_panels, place_legend, save, wrap_title
from ..spec import Field
from ._common import NAN, aggregate, column_field, stop_fraction, tag, unsettled
from .base import Procedure

FIELDS: dict[str, Field] = {
    "spectrum.signal": column_field(default="motor_speed_meas_rad_s"),
    "spectrum.n": Field("int", default=4096, lo=64, hi=2**20),
    "spectrum.settle": Field("quantity", "s", default=0.5, lo=0.0),
    "spectrum.peaks": Field("int", default=12, lo=1, hi=100),
    "spectrum.min_prominence_db": Field("float", default=3.0, lo=0.0),
    "spectrum.f_max": Field("quantity", "Hz", default=500.0, lo=1.0),
    "spectrum.tol_hz": Field("float", default=1.0, lo=0.0),
    "spectrum.rel_tol": Field("float", default=0.03, lo=0.0, hi=0.5),
    "spectrum.limit_cycle_signal": column_field(default="motor_speed_rad_s"),
    "figures.spectrum_at": Field("texts"),
}

SHORT = {
    "motor shaft": "motor",
    "pump shaft": "pump",
    "motor 2nd harmonic": "motor2",
    "motor 4th harmonic": "motor4",
    "piston passing": "piston",
    "tachometer commutator": "commutator",
}


def _plan(exp) -> int:
    return max(1, len(exp.points)) * max(1, len(exp.variants)) * exp.repeats


def _analyse(r, exp, pset) -> dict:
    n, settle = exp.get("spectrum.n"), exp.get("spectrum.settle")
    fs = r.scenario.control_rate
    x = r[exp.get("spectrum.signal")]
    i0 = int(round(settle * fs))
    seg = x[i0 : i0 + n]
    out: dict = {}
    if seg.size < n:
        out["error"] = f"only {seg.size} samples after {settle:g} s; Eq E.3 needs {n} (lengthen scenario.duration)"
        return out
    f, P = psd_e3(seg, fs, n)
    pdb = 10 * np.log10(np.maximum(P, 1e-300))
    w_true = r["motor_speed_rad_s"][i0 : i0 + n]
    wm = float(np.mean(w_true))
    wp = float(pset["pump.speed"])
    nb = int(pset.get("ripple.commutator_bars", 22) or 22)
    try:
        fpk, _ = find_peaks_psd(
            f,
            P,
            n=exp.get("spectrum.peaks"),
            min_prominence_db=exp.get("spectrum.min_prominence_db"),
            f_range=(1.0, exp.get("spectrum.f_max")),
        )
    except ValueError:
        fpk = np.empty(0)
    attr = attribute_peaks(
        fpk,
        wp,
        wm,
        n_pistons=int(pset["pump.n_pistons"]),
        n_commutator=nb,
        tol_hz=exp.get("spectrum.tol_hz"),
        rel_tol=exp.get("spectrum.rel_tol"),
    )
    fm, fp = wm / (2 * np.pi), wp / (2 * np.pi)
    expected = dict(zip(SOURCES, (fm, fp, 2 * fm, 4 * fm, int(pset["pump.n_pistons"]) * fp, nb * fm)))
    out.update(
        mean_speed_rad_s=wm,
        rms_rad_s=float(np.std(seg)),
        peaks_Hz=";".join(f"{v:.2f}" for v in fpk),
        unattributed=sum(1 for a in attr if a.source == "unattributed"),
    )
    h = f.size // 2
    for src, fe in expected.items():
        key = SHORT[src]
        hits = [a for a in attr if a.source == src]
        out[f"freq_{key}_Hz"] = hits[0].frequency if hits else NAN
        tol = exp.get("spectrum.tol_hz") + exp.get("spectrum.rel_tol") * fe
        m = (f[:h] >= fe - tol) & (f[:h] <= fe + tol)
        out[f"psd_{key}_dB"] = float(np.max(pdb[:h][m])) if m.any() else NAN
        out[f"expected_{key}_Hz"] = fe

    flag, _ = unsettled(r.t, r[exp.get("spectrum.limit_cycle_signal")], r.t[i0], r.t[min(i0 + n, r.t.size - 1)])
    out["limit_cycle"] = flag
    out["_spectrum"] = (f[:h], pdb[:h], fpk, attr)
    return out


def _run(ctx) -> None:
    exp = ctx.exp
    variants = exp.variants or {"run": {}}
    npts = max(1, len(exp.points))
    keys = (
        [f"freq_{SHORT[s]}_Hz" for s in SOURCES]
        + [f"psd_{SHORT[s]}_dB" for s in SOURCES]
        + ["rms_rad_s", "mean_speed_rad_s", "stop_fraction"]
    )
    vals = {v: {k: np.full((npts, exp.repeats), NAN) for k in keys + ["limit_cycle"]} for v in variants}
    spectra = {}
    for i in range(npts):
        for vname, vkeys in variants.items():
            for k, seed in enumerate(exp.seeds):
                sc = ctx.scenario(ctx.point_over(i if exp.points else None), vkeys, {"scenario.seed": seed})
                label = exp.points_raw[i] if exp.points else ""
                r = ctx.simulate(sc, tag(exp.name, label, vname, f"r{k + 1}"))
                ctx.advance()
                row = {"point": label, "variant": vname, "repeat": k + 1, "seed": seed}
                if r is None:
                    row["error"] = ctx.outcome.errors[-1][:200]
                    ctx.row(**row)
                    continue
                a = _analyse(r, exp, ctx.pset)
                a["stop_fraction"] = stop_fraction(r, ctx.pset, exp.get("spectrum.settle"))  # the swashplate on a stop
                spec = a.pop("_spectrum", None)
                if k == 0 and spec is not None:
                    spectra[(i, vname)] = (r, spec)
                row.update(a)
                ctx.row(**row)
                for key in keys:
                    if key in a:
                        vals[vname][key][i, k] = a[key]
                vals[vname]["limit_cycle"][i, k] = float(a.get("limit_cycle", False))
    x = ctx.x() if exp.points else np.zeros(1)

    for vname in variants:
        lc = np.nan_to_num(vals[vname]["limit_cycle"]).max(axis=1) > 0
        for key in keys:
            unit = (
                "Hz"
                if key.endswith("_Hz")
                else ("dB/Hz" if key.endswith("_dB") else "" if key == "stop_fraction" else "rad/s")
            )
            ctx.series(f"{vname}:{key}", x, aggregate(vals[vname][key]), unit, lc=lc, per_repeat=vals[vname][key])
        ctx.series(f"{vname}:limit_cycle", x, lc.astype(float), "", lc=lc)
    ctx.note(
        f"PSD (Eq E.3, docs/conventions.md, PSD): {exp.get('spectrum.signal')} unfiltered (as the thesis), mean removed, "
        f"N = L = {exp.get('spectrum.n')} samples after {exp.get('spectrum.settle'):g} s, two-sided, dB/Hz; peaks "
        f"by prominence >= {exp.get('spectrum.min_prominence_db'):g} dB, attributed to a source within "
        f"{exp.get('spectrum.tol_hz'):g} Hz + {100 * exp.get('spectrum.rel_tol'):g} % of its expected frequency "
        "(from the set's pump speed and the run's mean motor speed). The ripple and noise sources are a "
        "modelling choice (the thesis attributes them to wear; components/ripple.py)."
    )
    _figures(ctx, spectra, vals, x)


PEAK_CLAIMS = {
    "motor shaft": "F59-f1",
    "pump shaft": "F59-f2",
    "motor 2nd harmonic": "F59-f3",
    "motor 4th harmonic": "F59-f4",
    "piston passing": "F59-f5",
    "tachometer commutator": "F59-f6",
}


def _label_positions(freqs, f_max: float, min_gap: float) -> list[float]:
    """x positions of peak labels, in frequency order, pushed apart to at least ``min_gap``
    (so neighbouring peaks such as 29 and 32 Hz get labels that do not overlap)."""
    pos: list[float] = []
    for f in freqs:
        pos.append(max(f, pos[-1] + min_gap) if pos else f)
    over = pos[-1] - 0.97 * f_max if pos else 0.0
    if over > 0:  # shift back from the right edge, keeping the gaps
        pos = [p - over for p in pos]
        for k in range(len(pos) - 2, -1, -1):
            pos[k] = min(pos[k], pos[k + 1] - min_gap)
    return pos


def _figures(ctx, spectra, vals, x) -> None:
    if not ctx.draw:
        return

    exp = ctx.exp
    names = list(vals)
    want = exp.get("figures.spectrum_at") or ()
    plt = pyplot()
    f_max = exp.get("spectrum.f_max")
    for (i, vname), (r, (f, pdb, _fpk, attr)) in spectra.items():
        if vname != names[0] or (want and exp.points_raw[i] not in want):
            continue
        fig, ax = plt.subplots(2, 1, figsize=(7.5, 6.4), layout="constrained", height_ratios=(1, 1.5))
        n0 = int(round(exp.get("spectrum.settle") * r.scenario.control_rate))
        sig = r[exp.get("spectrum.signal")]
        ax[0].plot(r.t[n0 : n0 + 1000], sig[n0 : n0 + 1000], lw=0.7)
        ax[0].set_xlabel("time (s)")
        ax[0].set_ylabel("motor speed (rad/s)")
        ax[0].set_title("(a) measured (tachometer) speed, 1 s of the steady record", fontsize=9)
        ax[1].plot(f, pdb, lw=0.6, color=COLORS[0], label="PSD (simulated)")
        band = pdb[(f > 1.0) & (f <= f_max)]
        lo, hi = float(np.percentile(band, 0.5)) - 5.0, float(np.max(band)) + 52.0
        ax[1].set_ylim(lo, hi)
        ax[1].set_xlim(0, f_max)
        named = sorted((a for a in attr if a.source != "unattributed"), key=lambda a: a.frequency)
        top = float(np.max(band))
        xs = _label_positions([a.frequency for a in named], f_max, 0.045 * f_max)
        for a, xl in zip(named, xs):
            j = int(np.argmin(np.abs(f - a.frequency)))
            j = max(0, j - 3) + int(np.argmax(pdb[max(0, j - 3) : j + 4]))  # the peak's own bin
            ax[1].annotate(
                f"{a.frequency:.0f} Hz {SHORT[a.source]}",
                xy=(f[j], pdb[j]),
                xytext=(xl, top + 5.0),
                textcoords="data",
                fontsize=6.5,
                rotation=90,
                ha="center",
                va="bottom",
                arrowprops=dict(arrowstyle="-", color="0.55", lw=0.6, shrinkA=0, shrinkB=2),
            )
        cids = [PEAK_CLAIMS[s] for s in SOURCES]
        P.draw(
            ax[1],
            P.vticks(
                cids,
                [P.value(c) for c in cids],
                label="thesis peaks: " + ", ".join(f"{P.value(c):g}" for c in cids) + " Hz",
            ),
        )
        lo_p, hi_p = P.span("F510-pump")
        P.draw(
            ax[1],
            P.xspan("F510-pump", lo_p, hi_p, label=f"thesis pump shaft: {P.published_text('F510-pump')} (0-12.1 MPa)"),
        )
        place_legend(ax[1], "lower right")
        ax[1].set_xlabel("frequency (Hz)")
        ax[1].set_ylabel("PSD (dB/Hz)")
        ax[1].set_title(f"(b) PSD, Eq E.3, N = {exp.get('spectrum.n')}; peaks attributed to their sources", fontsize=9)
        fig.suptitle(
            wrap_title(f"Figure 5.9: steady 100 rad/s at {exp.points_raw[i]}, {vname} ({ctx.pset.name})", 70),
            fontsize=10,
        )
        save(
            fig,
            ctx.figure_path(f"figure-5-9_{tag(exp.points_raw[i])}"),
            caption=f"One second of the unfiltered tachometer speed at a steady 100 rad/s, backpressure "
            f"{exp.points_raw[i]} ({vname}), and the PSD of 4096 samples (docs/conventions.md, PSD) with the "
            f"peaks the attribution names.",
        )
    panels = []
    for s in SOURCES:
        key = f"psd_{SHORT[s]}_dB"
        curves = []
        for j, vn in enumerate(names):
            lc = np.nan_to_num(vals[vn]["limit_cycle"]).max(axis=1) > 0
            curves.append(
                {
                    "label": vn,
                    "per_repeat": vals[vn][key],
                    "lc": lc,
                    "ls": "-" if j == 0 else "--",
                    "marker": "o" if j == 0 else "s",
                }
            )
        ovs = []
        if s == SOURCES[0]:
            ovs = [
                P.note("F510-trend", "PSD magnitudes increase with pressure at most frequencies"),
                P.note("F510-bypass", "larger with the bypass than without at most pressures"),
            ]
        panels.append(
            {
                "ylabel": "PSD (dB/Hz)",
                "title": s,
                "curves": curves,
                "legend": s == SOURCES[0],
                "overlays": ovs,
                "notes_loc": "upper left",
            }
        )
    metric_panels(
        ctx.figure_path("figure-5-10"),
        x,
        panels,
        ncols=2,
        xlabel=f"backpressure ({exp.points_unit})",
        title=f"Figure 5.10: PSD at the six ripple frequencies against pressure ({ctx.pset.name})",
        caption="The PSD at each source's frequency (largest value within the attribution tolerance) against "
        "the backpressure, with and without the bypass.",
    )


PROCEDURE = Procedure("ripple-spectrum", FIELDS, _run, _plan, None, __doc__ or "")
