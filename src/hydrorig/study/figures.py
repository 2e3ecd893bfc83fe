"""The study's figures, drawn as the report's (:mod:`hydrorig.plotting.plots`: palette PNG written
atomically, caption in the metadata): the efficiency-performance chart (Pareto), the loss
breakdown per circuit and the duty cycle's time traces of every circuit on one page."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..plotting.backend import pyplot
from ..plotting.plots import COLORS, place_legend, save, wrap_title
from .entries import Entry

__all__ = ["place_name", "pareto_figure", "loss_figure", "duty_cycle_figure", "pareto_front", "LOSS_REFERENCE_MPA"]

#: the step's backpressure the loss breakdown shows (Figure 5.2's)
LOSS_REFERENCE_MPA = 5.18
_MARKERS = {"constant": "o", "flywheel": "s"}
#: one colour per entry, far apart (up to ten entries; the report's palette has near neighbours)
ENTRY_COLORS = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#9467bd",
    "#ff7f0e",
    "#17becf",
    "#7f7f7f",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
)


def _plt():
    return pyplot()  # matplotlib is imported on the first figure, not with this module


def _ok(rows: Sequence[Mapping[str, Any]], **where) -> list[Mapping[str, Any]]:
    return [r for r in rows if r["status"] == "ok" and all(r[k] == v for k, v in where.items())]


def _colour(entries: Sequence[str]) -> dict[str, str]:
    return {e: ENTRY_COLORS[i % len(ENTRY_COLORS)] for i, e in enumerate(entries)}


def pareto_front(points: Sequence[tuple[float, float]]) -> list[int]:
    """Indices of the points no other point beats on both (x lower, y higher), sorted by x."""
    idx = []
    for i, (x, y) in enumerate(points):
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        beaten = any(
            (x2 <= x and y2 >= y and (x2 < x or y2 > y))
            for j, (x2, y2) in enumerate(points)
            if j != i and math.isfinite(x2) and math.isfinite(y2)
        )
        if not beaten:
            idx.append(i)
    return sorted(idx, key=lambda i: points[i][0])


def pareto_figure(rows: Sequence[Mapping[str, Any]], entries: Sequence[Entry], path: str | Path) -> Path | None:
    """Efficiency against overshoot and against settling time for the step: one marker per
    circuit and backpressure, the entry's points joined in order of backpressure (the lowest
    and highest labelled in MPa), a row per load, the points no other point of the panel beats
    on both ringed (None: no step ran)."""
    if not _ok(rows, task="step"):
        return None
    plt = _plt()
    loads = [ld for ld in ("constant", "flywheel") if _ok(rows, task="step", load=ld)]
    fig, axes = plt.subplots(
        len(loads), 2, figsize=(9.6, 3.6 * len(loads) + 0.6), layout="constrained", sharey=True, squeeze=False
    )
    col = _colour([e.name for e in entries])
    for row_axes, load in zip(axes, loads):
        for ax, (xkey, xlabel) in zip(
            row_axes, (("overshoot_percent", "overshoot [%]"), ("settling_time_s", "settling time (2 %) [s]"))
        ):
            pts: list[tuple[float, float]] = []
            for e in entries:
                rs = sorted(_ok(rows, entry=e.name, task="step", load=load), key=lambda r: r["backpressure_MPa"])
                if not rs:
                    continue
                x = np.array([r[xkey] for r in rs], float)
                y = 100.0 * np.array([r["efficiency"] for r in rs], float)
                ax.plot(x, y, "-", color=col[e.name], lw=0.6, alpha=0.5)
                ax.plot(x, y, _MARKERS[load], color=col[e.name], ms=4.5, label=e.title)
                for r, xi, yi in ((rs[0], x[0], y[0]), (rs[-1], x[-1], y[-1])):
                    ax.annotate(
                        f"{r['backpressure_MPa']:g}", (xi, yi), fontsize=6, xytext=(3, 2), textcoords="offset points"
                    )
                pts.extend(zip(x.tolist(), y.tolist()))
            front = pareto_front(pts)
            if front:
                fx, fy = zip(*[pts[i] for i in front])
                ax.plot(fx, fy, "o", ms=10, mfc="none", mec="#444444", mew=0.8, label="not beaten on both")
            ax.set_xlabel(xlabel)
            ax.set_title(f"{load} load", fontsize=9)
        row_axes[0].set_ylabel("energy efficiency out / in [%]")
    place_legend(axes[0][1], "outside")
    fig.suptitle(
        wrap_title("Efficiency against performance: the Chapter 5 step at every backpressure (MPa at the ends)")
    )
    return save(
        fig,
        path,
        caption="Energy efficiency (load work / input energy over the run) against the step's overshoot and "
        "settling time, one marker per circuit and backpressure (a row per load); ringed: points no other "
        "point of the panel beats on both.",
    )


def _j(row: Mapping[str, Any], col: str) -> float:
    """A row's energy term [J], 0 where the circuit has no such place (NaN or absent)."""
    v = row.get(col)
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else 0.0


def place_name(col: str) -> str:
    """A loss column's place as a reader names it: ``loss_motor_viscous_J`` -> ``motor viscous``."""
    # loss_motor_viscous_J -> motor viscous
    body = col[len("loss_") : -len("_J")]
    inst, _, what = body.partition("_")
    return inst if what in ("", inst) else f"{inst} {what.replace('_', ' ')}"


def loss_figure(rows: Sequence[Mapping[str, Any]], entries: Sequence[Entry], path: str | Path) -> Path | None:
    """Stacked bars per circuit: the load's work and every loss place, in % of the input
    energy, for the step at :data:`LOSS_REFERENCE_MPA` and for the duty cycle (constant load)."""
    plt = _plt()
    panels = []
    for task in ("step", "duty-cycle"):
        got = []
        for e in entries:
            rs = _ok(rows, entry=e.name, task=task, load="constant")
            if task == "step":
                rs = [r for r in rs if abs(r["backpressure_MPa"] - LOSS_REFERENCE_MPA) < 1e-6] or rs[:0]
            if rs:
                got.append((e, rs[0]))
        if got:
            panels.append((task, got))
    if not panels:
        return None
    places = sorted(
        {
            k
            for _, got in panels
            for _, r in got
            for k, v in r.items()
            if k.startswith("loss_") and k.endswith("_J") and isinstance(v, float) and math.isfinite(v) and v > 0
        }
    )
    # the largest places first (over every bar), the rest stacked as one
    total = {p: sum(_j(r, p) / r["energy_in_J"] for _, got in panels for _, r in got) for p in places}
    places.sort(key=lambda p: -total[p])
    shown, rest = places[:9], places[9:]
    fig, axes = plt.subplots(
        1, len(panels), figsize=(4.6 * len(panels) + 1.6, 4.4), layout="constrained", squeeze=False
    )
    pal = list(COLORS) + ["#a6761d", "#666666"]
    for ax, (task, got) in zip(axes[0], panels):
        x = np.arange(len(got))
        base = np.zeros(len(got))
        out = np.array([100.0 * r["energy_out_J"] / r["energy_in_J"] for _, r in got])
        ax.bar(x, out, color="#dddddd", edgecolor="#555555", hatch="//", label="work on the load (out)")
        base += out
        for i, p in enumerate(shown):
            v = np.array([100.0 * _j(r, p) / r["energy_in_J"] for _, r in got])
            ax.bar(x, v, bottom=base, color=pal[i % len(pal)], label=place_name(p))
            base += v
        if rest:
            v = np.array([100.0 * sum(_j(r, p) for p in rest) / r["energy_in_J"] for _, r in got])
            ax.bar(x, v, bottom=base, color="#999999", label="other losses")
        ax.set_xticks(x, [e.title for e, _ in got], rotation=30, ha="right", fontsize=7)
        ax.set_ylabel("% of the input energy")
        what = f"step at {LOSS_REFERENCE_MPA:g} MPa" if task == "step" else f"duty cycle ({got[0][1]['backpressure']})"
        ax.set_title(what, fontsize=9)
    place_legend(axes[0][-1], "outside")
    fig.suptitle(wrap_title("Where the energy goes: the load's work and the losses by place (constant load)"))
    return save(
        fig,
        path,
        caption="Stacked bars per circuit: the work done on the load and each loss term of the energy account "
        "(Result.energy), in % of the input energy over the run; the stored-energy change and the residual "
        "make the rest up to 100 %.",
    )


def duty_cycle_figure(
    traces: Mapping[tuple[str, str], Mapping[str, Sequence[float]]], entries: Sequence[Entry], path: str | Path
) -> Path | None:
    """The duty cycle's time traces of every circuit on one page: motor speed (with the
    command), pump pressure and pump flow; a column per load."""
    loads = [ld for ld in ("constant", "flywheel") if any(k[1] == ld for k in traces)]
    if not loads:
        return None
    plt = _plt()
    fig, axes = plt.subplots(
        3, len(loads), figsize=(5.2 * len(loads) + 1.8, 7.6), sharex=True, layout="constrained", squeeze=False
    )
    col = _colour([e.name for e in entries])
    for j, load in enumerate(loads):
        cmd_drawn = False
        for e in entries:
            tr = traces.get((e.name, load))
            if tr is None:
                continue
            t = np.asarray(tr["t_s"], float)
            if not cmd_drawn:
                axes[0][j].plot(t, tr["speed_cmd_rad_s"], color="#000000", lw=0.8, ls="--", label="command")
                cmd_drawn = True
            axes[0][j].plot(t, tr["motor_speed_rad_s"], color=col[e.name], label=e.title)
            axes[1][j].plot(t, tr["pump_pressure_Pa"], color=col[e.name], label=e.title)
            axes[2][j].plot(t, tr["pump_flow_m3_s"], color=col[e.name], label=e.title)
        axes[0][j].set_title(f"{load} load", fontsize=9)
        axes[2][j].set_xlabel("time [s]")
    axes[0][0].set_ylabel("motor speed [rad/s]")
    axes[1][0].set_ylabel("pump pressure [MPa]")
    axes[2][0].set_ylabel("pump flow [l/min]")
    seen: dict[str, Any] = {}  # one legend for every panel (a circuit may have run with one load only)
    for ax in axes[0]:
        for h, lab in zip(*ax.get_legend_handles_labels()):
            seen.setdefault(lab, h)
    axes[0][-1].legend(
        list(seen.values()), list(seen), fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0
    )
    fig.suptitle(wrap_title("The duty cycle: steps, ramps, holds and the load change, every circuit"))
    return save(
        fig,
        path,
        caption="Time traces of the duty cycle (sampled at 100 Hz) for every circuit that ran: motor speed "
        "with the command, pump pressure and pump flow, with the constant load and with the flywheel.",
    )
