"""Figures drawn like the thesis's: time histories of a run (Figure 5.2 layout)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..units import LPM, MPA
from . import published as pub
from .backend import pyplot
from .plots import save, wrap_title


class Run(Protocol):
    """What :func:`plot_run` draws: a :class:`hydrorig.Result` (its columns by name, its sample
    times, its scenario); named by shape, as the engine sits above the drawing."""

    @property
    def scenario(self) -> Any: ...

    @property
    def t(self) -> np.ndarray: ...

    def __getitem__(self, name: str) -> np.ndarray: ...


def plot_run(
    runs: Sequence[tuple[str, Run]],
    path: str | Path | None = None,
    *,
    title: str | None = None,
    overlays: Mapping[int, Sequence] | None = None,
    caption: str = "",
    xlim: tuple[float, float] | None = None,
):
    """Four stacked panels: motor speed (with command), swashplate angle, pump pressure, bypass flow.

    ``runs`` is a list of (label, Result); ``overlays`` maps a panel index (0: speed, 1: angle,
    2: pressure, 3: bypass flow) to published values (:mod:`hydrorig.plotting.published`).
    Written atomically as a palette PNG when ``path`` is given (the figure is then closed).
    ``title``: default the scenario and set names; ``caption``: the file's description;
    ``xlim``: the time range shown [s].
    """
    plt = pyplot()
    fig, ax = plt.subplots(4, 1, figsize=(7.0, 7.8), sharex=True, layout="constrained")
    styles = ["-", "--", "-.", ":"]
    for n, (label, r) in enumerate(runs):
        ls = styles[n % len(styles)]
        t = r.t
        ax[0].plot(t, r["motor_speed_rad_s"], ls, label=label)
        ax[1].plot(t, r["swash_deg"], ls, label=label)
        ax[2].plot(t, r["pump_pressure_Pa"] / MPA, ls, label=label)
        ax[3].plot(t, r["bypass_flow_m3_s"] / LPM, ls, label=label)
    r0 = runs[0][1]
    cmd = r0["speed_cmd_rad_s"]
    if np.isfinite(cmd).any():
        ax[0].plot(r0.t, cmd, "k:", lw=0.8, label="command")
    thc = r0["swash_cmd_deg"]
    if np.isfinite(thc).any():
        ax[1].plot(r0.t, thc, "k:", lw=0.8, label="command")
    if xlim:
        ax[0].set_xlim(*xlim)
    for k, ovs in (overlays or {}).items():
        notes: list[str] = []
        for ov in ovs:
            pub.draw(ax[k], ov, notes)
        pub.write_notes(ax[k], notes)
    if xlim:
        ax[0].set_xlim(*xlim)
    ax[0].set_ylabel("motor speed (rad/s)")
    ax[1].set_ylabel("swashplate (deg)")
    ax[2].set_ylabel("pump pressure (MPa)")
    ax[3].set_ylabel("bypass flow (l/min)")
    ax[3].set_xlabel("time (s)")
    ax[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0.0)
    sc = r0.scenario
    fig.suptitle(wrap_title(title or f"{sc.name} ({sc.params.name})", 70), fontsize=10)
    if path is not None:
        save(fig, path, caption=caption)
    return fig
