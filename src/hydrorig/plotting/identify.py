"""Fit-versus-data figures of the identifications, drawn like the thesis's (PNG, atomic)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..io import atomic_path
from ..units import MPA


def _plt():
    import matplotlib  # lazy: matplotlib only when a figure is drawn (as in plotting.backend)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plt.rcParams.update({"font.size": 8.5, "axes.grid": True, "grid.alpha": 0.3, "savefig.dpi": 130})
    return plt


def _save(fig, path) -> Path:
    plt = _plt()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)
    return path


def plot_friction(ident, logs, path) -> Path:
    """Figure B.5 (torque in both directions of one ramp) and Figure B.6 (T_f against speed)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
    log = logs[len(logs) // 2]
    ax[0].plot(np.degrees(log["angle"]), log["torque"], ".", ms=1, alpha=0.4)
    lo, hi = ident.details["window_deg"]
    ax[0].axvspan(lo, hi, color="0.9", zorder=0, label="analysis window")
    ax[0].set_xlabel("swashplate angle (deg)")
    ax[0].set_ylabel("measured torque (N m)")
    ax[0].set_title(f"Figure B.5: {Path(log.path).name}", fontsize=8)
    ax[0].legend(fontsize=7)
    pts = ident.details["points"]
    w = np.array([p["speed_rad_s"] for p in pts])
    tf = np.array([p["tf_Nm"] for p in pts])
    se = np.array([p["tf_se"] for p in pts])
    ax[1].errorbar(w, tf, yerr=1.96 * np.nan_to_num(se), fmt="o", label="Eq B.20 per ramp speed")
    fit = ident.details["fit"]
    ww = np.linspace(0, w.max() * 1.1, 50)
    c = np.asarray(fit["cov"])
    band = 1.96 * np.sqrt(np.clip(c[0, 0] + 2 * ww * c[0, 1] + ww**2 * c[1, 1], 0, None))
    yy = fit["intercept"] + fit["slope"] * ww
    ax[1].plot(
        ww, yy, "-", label=f"T_fc = {ident['coulomb'].value:.4g} N m, B_p = {ident['viscous'].value:.4g} N m s/rad"
    )
    ax[1].fill_between(ww, yy - band, yy + band, alpha=0.2, label="95 % band of the line")
    ax[1].set_xlabel("swashplate speed (rad/s)")
    ax[1].set_ylabel("frictional torque T_f (N m)")
    ax[1].set_title("Figure B.6: frictional torque of the swashplate", fontsize=8)
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_pressure_torque(ident, path) -> Path:
    """Figure B.8 (T_d - T_f against angle per pressure, with Eq B.22) and Figure B.9."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(9, 3.8))
    b = ident.details["fit"]
    for c in ident.details["curves"]:
        pm = np.nanmean(c["P"])
        (l,) = ax[0].plot(np.degrees(c["theta"]), c["T"], "o", ms=2.5)
        th = c["theta"]
        ax[0].plot(
            np.degrees(th), b[0] + b[1] * th - b[2] * c["P"] + b[3] * c["P"] * th, "-", lw=0.8, color=l.get_color()
        )
        ax[0].text(
            np.degrees(th[-1]) if np.isfinite(th[-1]) else 19,
            c["T"][-1] if np.isfinite(c["T"][-1]) else 0,
            f" {pm / MPA:.1f}",
            fontsize=6,
            va="center",
        )
    ax[0].set_xlabel("swashplate angle (deg)")
    ax[0].set_ylabel("T_d - T_f (N m)")
    ax[0].set_title("Figure B.8: points; lines: Eq B.22 fitted (labels: MPa)", fontsize=8)
    lines = ident.details["lines"]
    show = [ln for ln in lines if round(ln["angle_deg"]) in (3, 7, 11, 15, 19)]
    for ln in show:
        j = ln["index"]
        P = np.array([c["P"][j] for c in ident.details["curves"]])
        T = np.array([c["T"][j] for c in ident.details["curves"]])
        (l,) = ax[1].plot(P / MPA, T, "o", ms=3, label=f"{ln['angle_deg']:.0f} deg")
        pp = np.linspace(0, np.nanmax(P) if np.isfinite(P).any() else 8e6, 20)
        ax[1].plot(pp / MPA, ln["intercept"] + ln["slope"] * pp, "-", lw=0.8, color=l.get_color())
    ax[1].set_xlabel("pressure (MPa)")
    ax[1].set_ylabel("T_d - T_f (N m)")
    e = ident.estimates
    ax[1].set_title(
        f"Figure B.9: S1 {e['s1'].value:.3g}, S2 {e['s2'].value:.3g}, Kp1 {e['kp1'].value:.3g}, "
        f"Kp2 {e['kp2'].value:.3g}",
        fontsize=8,
    )
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_motor_friction(ident, path) -> Path:
    """Figure D.3: inlet pressure against motor speed, both branches, the fitted line, break-away."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 3.8))
    for log in ident.details["logs"]:
        ax.plot(log["speed"], log["pressure"] / MPA, ".", ms=0.8, alpha=0.3, color="0.5")
    b = ident.details["fit"]
    W, _ = ident.details["points"]
    ww = np.linspace(0, max(W.max(), 1.0), 40)
    ax.plot(ww, (b[0] + b[1] * ww) / MPA, "r-", label=f"line: {b[0] / MPA:.3g} MPa + {b[1]:.4g} Pa s/rad x omega")
    pk = np.asarray(ident.details["peaks_Pa"])
    ax.plot(np.zeros_like(pk), pk / MPA, "k^", label=f"break-away {pk.mean() / MPA:.3g} MPa")
    for name, br in ident.details["branches"].items():
        ax.plot(ww, (br["coulomb_Pa"] + br["slope_Pa_s"] * ww) / MPA, "--", lw=0.8, label=f"{name} branch")
    ax.set_xlabel("motor speed (rad/s)")
    ax.set_ylabel("inlet pressure (MPa)")
    e = ident.estimates
    ax.set_title(
        f"Figure D.3: T_sm {e['static_friction'].value:.3g} N m, T_fm {e['coulomb'].value:.3g} N m, "
        f"B_m {e['viscous'].value:.3g} N m s/rad",
        fontsize=8,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def plot_sensor(ident, kind, path) -> Path:
    """Figures A.2-A.9: output against reference with the calibration curve, and the error."""
    plt = _plt()
    fig, ax = plt.subplots(2, 1, figsize=(5.5, 4.8), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    x, y = ident.details["x"], ident.details["y"]
    fit = ident.details["fit"]
    xx = np.linspace(x.min(), x.max(), 100)
    if kind.name == "flowmeter":
        q = fit(y)
        ax[0].plot(x, np.sqrt(np.clip(y, 0, None)), "o", ms=3, label="sqrt(raw output)")
        ax[0].plot(
            xx, xx / fit.q_fs * math.sqrt(fit.v_fs), "-", label=f"Eq A.1: Q_fs = {fit.q_fs:.4g} {kind.input_unit}"
        )
        ax[0].set_ylabel("sqrt(V)")
        ax[1].plot(x, q - x, "o", ms=3)
        ax[1].set_ylabel(f"error ({kind.input_unit})")
    else:
        ax[0].plot(x, y, "o", ms=3, label="calibration points")
        ax[0].plot(xx, fit(xx), "-", label=f"best fit: {fit.slope:.5g} x + {fit.intercept:.4g}")
        band = fit.band(xx)
        ax[0].fill_between(xx, fit(xx) - band, fit(xx) + band, alpha=0.2, label="95 % prediction band")
        ax[0].set_ylabel(f"output ({kind.output_unit})")
        ax[1].plot(x, y - fit(x), "o", ms=3)
        ax[1].fill_between(xx, -band, band, alpha=0.2)
        ax[1].set_ylabel(f"error ({kind.output_unit})")
    ax[0].legend(fontsize=7)
    ax[0].set_title(f"{kind.what} ({kind.thesis})", fontsize=8)
    ax[1].set_xlabel(f"reference ({kind.input_unit})")
    fig.tight_layout()
    return _save(fig, path)
