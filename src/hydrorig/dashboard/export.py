"""What the page exports: the run's data (CSV, Parquet, MAT), the figure (PNG), and the run
itself as two TOML files, a derived parameter set and a scenario, such that

    hydrorig simulate SCENARIO.toml --params PARAMS.toml

reproduces the run exactly: the scenario file holds every scenario key of the run (the shipped
scenario's and the page's overrides, as typed) and the set file names its base
(``[meta] base = ...``, a shipped set or the absolute path of the file the page loaded) and
the values the page changed, as typed, so that both go through the same loaders again.
"""

from __future__ import annotations

import io
import json
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .model import PLOTS, Built, Run, scenario_raw

PARAMS_FILE = "dashboard-params.toml"
SOURCE = "hydrorig dashboard"


def _toml(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return json.dumps(str(v), ensure_ascii=False)


def _sections(keys: Mapping[str, Any], first: tuple[str, ...] = ()) -> list[tuple[str, list[tuple[str, Any]]]]:
    out: dict[str, list[tuple[str, Any]]] = {s: [] for s in first}
    for key, value in keys.items():
        sec, leaf = key.split(".", 1)
        out.setdefault(sec, []).append((leaf, value))
    return [(s, items) for s, items in out.items() if items]


def split_overrides(built: Built) -> tuple[dict[str, Any], dict[str, Any]]:
    """The run's overrides as (scenario keys, parameter keys)."""
    pkeys = built.scenario.params.values
    scen = {k: v for k, v in built.overrides.items() if k not in pkeys}
    par = {k: v for k, v in built.overrides.items() if k in pkeys}
    return scen, par


def scenario_toml(built: Built, params_file: str = PARAMS_FILE) -> str:
    """The run's scenario: the shipped scenario's keys with the page's overrides applied."""
    scen, _ = split_overrides(built)
    raw = scenario_raw(built.base_file)
    raw.update(scen)
    raw["scenario.params"] = params_file
    lines = [
        f"# Written by the hydrorig dashboard: the shipped scenario {built.base_file!r} with the page's settings.",
        f"# Re-run with:  hydrorig simulate {built.scenario.name}.toml --params {params_file}",
        "",
    ]
    for sec, items in _sections(raw, first=("scenario",)):
        lines.append(f"[{sec}]")
        lines += [f"{leaf} = {_toml(v)}" for leaf, v in items]
        lines.append("")
    return "\n".join(lines)


def params_toml(built: Built, name: str = "dashboard-params") -> str:
    """The run's parameter set: its base and the values the page changed (each with its source)."""
    _, par = split_overrides(built)
    lines = [
        f"# Written by the hydrorig dashboard: {built.base_ref!r} with {len(par)} value(s) changed on the page.",
        "[meta]",
        f"name = {_toml(name)}",
        f"base = {_toml(built.base_ref)}",
        f"description = {_toml('derived on the hydrorig dashboard from ' + built.base_ref)}",
        "",
    ]
    for sec, items in _sections(par):
        lines.append(f"[{sec}]")
        lines += [
            f"{leaf} = {{ value = {_toml(str(v) if not isinstance(v, bool) else v)}, source = {_toml(SOURCE)} }}"
            for leaf, v in items
        ]
        lines.append("")
    return "\n".join(lines)


def run_bytes(run: Run, fmt: str) -> bytes:
    """The run's data as ``csv``, ``parquet`` or ``mat`` (the writers of ``hydrorig simulate``)."""
    writers = {"csv": run.result.write_csv, "parquet": run.result.write_parquet, "mat": run.result.write_mat}
    with tempfile.TemporaryDirectory(prefix="hydrorig-dashboard-") as d:
        p = Path(d) / f"run.{fmt}"
        writers[fmt](p)
        return p.read_bytes()


def figure_png(run: Run, pinned: Run | None = None, window: tuple[float, float] | None = None, dpi: int = 110) -> bytes:
    """The page's time plots as one PNG (full resolution; the pinned run in grey; the zoom's window)."""
    import matplotlib  # lazy: matplotlib only for the PNG export

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9.0, 10.0), layout="constrained")
    axes = fig.subplots(len(PLOTS), 1, sharex=True)
    colors = ["#1f77b4", "#333333", "#2ca02c", "#d62728", "#9467bd"]
    for ax, (pid, ylabel, series) in zip(axes, PLOTS):
        if pinned is not None:
            for col, _, _ in series:
                ax.plot(pinned.t, pinned.series[col], color="#b0b0b0", lw=1.0)
        for n, (col, _, label) in enumerate(series):
            style = ":" if "cmd" in col and pid in ("speed", "angle") else "-"
            ax.plot(run.t, run.series[col], style, color=colors[n % len(colors)], lw=1.1, label=label)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=len(series))
    axes[-1].set_xlabel("t [s]")
    if window is not None:
        axes[-1].set_xlim(*window)
    sc = run.built.scenario
    title = f"{sc.name} ({sc.params.name}, circuit {sc.circuit})"
    if pinned is not None:
        title += "; grey: pinned run"
    fig.suptitle(title, fontsize=10)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()
