"""``hydrorig analyze``: the thesis's Section 2.5 metrics of one signal of a measured or simulated log.

Reads a CSV or NI TDMS file with :func:`hydrorig.io.read_log` (units to SI with pint), optionally
low-passes the signal with the thesis's zero-phase filter (:func:`hydrorig.analysis.lowpass`,
Section 5.2.1), measures it with :func:`hydrorig.analysis.summary.summarize` (Eqs 2.1, 2.2 and
the step specifications of Section 2.5) and prints a table, or one JSON object with
``--json``.  ``--out DIR`` adds the PSD (Eq E.3) and the step response as PNG figures.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import replace
from pathlib import Path
from typing import Optional

import numpy as np
import typer
from rich.markup import escape
from rich.table import Table

from ..io import DataError, atomic_path
from ..io.readers import parse_mapping, read_log
from .common import cli_command, console, err_console, user_errors

#: the keys of ``--json`` (SI; ``percent_overshoot`` in percent; null where undefined)
JSON_KEYS = (
    "steady_value",
    "rms_ripple",
    "rise_time_s",
    "overshoot",
    "percent_overshoot",
    "undershoot",
    "settling_time_s",
)

STEP_HELP = (
    "step time in s.  Default: detected from the signal: the last sample at its initial level "
    "(within the band its pre-step noise and ripple fill) before it moves towards its final value "
    "(the mean of the last 25 % of the log); the start of the log when the signal is already moving "
    "there.  Detection lands at or just after the true step; give the command's time when known "
    "(--step-at 2 for the Chapter 5 standard step)"
)


def end_effect_samples(fs: float, fc: float) -> int:
    """Samples at the end of a zero-phase filtered record that the filter's end effect spoils:
    three periods of the cut-off, ``ceil(3 fs / fc)`` (12 at 250 Hz and 1 kHz; the error of the
    forward-backward Butterworth is below 1 % of the noise there)."""
    return int(math.ceil(3.0 * fs / fc))


def _parse_window(text: str | None) -> tuple[float, float] | None:
    if text is None:
        return None
    parts = [p for p in re.split(r"[,:\s]+", text.strip()) if p]
    try:
        t0, t1 = (float(p) for p in parts)
    except ValueError:
        raise typer.BadParameter(
            f"{text!r}: expected two times in s, T0,T1 (e.g. 2.2,4)", param_hint="--steady"
        ) from None
    if not t0 < t1:
        raise typer.BadParameter(f"{text!r}: need T0 < T1", param_hint="--steady")
    return t0, t1


def _json_value(v: float) -> float | None:
    v = float(v)
    return v if math.isfinite(v) else None


def _fmt(v: float, digits: int = 5) -> str:
    return "-" if not math.isfinite(v) else f"{v:.{digits}g}"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "signal"


def read_signal(file: Path, signal: str, time: str | None = None, units: str | None = None):
    """(DataLog, ColumnSpec of the signal): ``signal`` and ``time`` as ``COLUMN`` or
    ``COLUMN[unit]`` (TDMS: ``group/channel``, or the channel alone when unique); ``units``
    overrides the signal's unit (from the header or the brackets)."""
    spec = parse_mapping({"signal": signal})["signal"]
    if units:
        spec = replace(spec, unit=units.strip())
    mapping = {"signal": spec}
    if time:
        mapping["t"] = parse_mapping({"t": time})["t"]
    log = read_log(file, {"t": "s", "signal": None}, mapping, min_rows=4, options={"t": "--time", "signal": "--signal"})
    return log, spec


@cli_command({"out": "dir"})
def analyze_cmd(
    file: Path = typer.Argument(
        ..., help="log to analyse: CSV (header row; units in brackets allowed, 'speed \\[rpm]') or NI TDMS"
    ),
    signal: str = typer.Option(
        ...,
        "--signal",
        "-s",
        help="column to analyse: COLUMN or COLUMN\\[unit]; TDMS: "
        "'Group/Channel', or the channel name alone when unique",
    ),
    time: Optional[str] = typer.Option(
        None,
        "--time",
        "-t",
        help="time column, COLUMN or COLUMN\\[unit] (default: a "
        "column t, t_s, time, time_s or Time; in TDMS the channel's waveform timing, "
        "wf_increment and wf_start_offset)",
    ),
    step_at: Optional[float] = typer.Option(None, "--step-at", help=STEP_HELP),
    units: Optional[str] = typer.Option(
        None,
        "--units",
        "-u",
        help="unit the signal was logged in (rpm, deg, MPa, bar, "
        "l/min, gpm, V, ...), converted to SI (rad/s, rad, Pa, m^3/s, ...); default: the "
        "header's or the channel's unit_string, else SI",
    ),
    json_: bool = typer.Option(
        False,
        "--json",
        help="print one JSON object (SI; percent_overshoot in percent; null where undefined) instead of the table",
    ),
    out: Optional[Path] = typer.Option(
        None,
        "--out",
        "-o",
        help="folder for the PSD and step-response figures (two PNG files; created if missing; an existing file is refused)",
    ),
    lowpass_hz: Optional[float] = typer.Option(
        None,
        "--lowpass",
        help="zero-phase low-pass the signal at this cut-off "
        "(Hz) before the metrics (4th-order Butterworth, forward and backward; "
        "the thesis filtered the speed at 250 Hz, Section 5.2.1); the last "
        "3/HZ seconds of the filtered log, spoilt by the filter's end effect, "
        "are left out",
    ),
    band: float = typer.Option(
        0.02,
        "--band",
        help="settling band, fraction of the increment (widened to 3 RMS ripples where the ripple is larger)",
    ),
    steady: Optional[str] = typer.Option(
        None,
        "--steady",
        help="window T0,T1 (s) of the steady value and ripple (default: the last 25 % of the log after the step)",
    ),
) -> None:
    """Section 2.5 metrics of one signal of a measured or simulated log (CSV or NI TDMS).

    Steady value (Eq 2.1) and RMS ripple (Eq 2.2) over the steady window; rise time (first
    crossing of the final value), overshoot, percent overshoot, undershoot and settling time of
    the step (Section 2.5, Figures 2.8 and 3.9), in SI.  A log without a step (its increment
    within 3 RMS ripples) gets the steady value and ripple only.
    """
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..analysis import lowpass
    from ..analysis.summary import detect_step, summarize

    window = _parse_window(steady)
    if not 0 < band < 1:
        raise typer.BadParameter(f"{band}: a fraction 0 < band < 1 (e.g. 0.02)", param_hint="--band")
    label = str(file)
    with user_errors():
        log, spec = read_signal(file, signal, time, units)
        column = spec.column
        t, x_raw = np.asarray(log["t"], float), np.asarray(log["signal"], float)
        si = log.units.get("signal", "")
        dts = np.diff(t)
        fs = 1.0 / float(np.median(dts))
        x = x_raw
        if lowpass_hz is not None:
            if float(dts.max()) > 1.01 * float(dts.min()):
                raise DataError(
                    label,
                    log.sources["t"],
                    f"--lowpass needs uniformly sampled data; the sample period "
                    f"varies from {dts.min():.6g} s to {dts.max():.6g} s",
                    "a constant sample period",
                )
            try:
                x = lowpass(x_raw, fs, lowpass_hz)
            except ValueError as exc:
                raise DataError(label, column, f"--lowpass {lowpass_hz:g}: {exc}") from None
            edge = end_effect_samples(fs, lowpass_hz)
            if 4 * edge < t.size:
                t, x_raw, x = t[:-edge], x_raw[:-edge], x[:-edge]
        try:
            ts = float(step_at) if step_at is not None else detect_step(t, x)
            s = summarize(t, x, ts, steady_window=window, band=band)
        except ValueError as exc:
            raise DataError(label, column, str(exc)) from None
        figures: list[Path] = []
        if out is not None:
            figures = write_figures(out, file, column, si, t, x_raw, x, s, fs, lowpass_hz)

    values = {
        "steady_value": s.steady_value,
        "rms_ripple": s.rms_ripple,
        "rise_time_s": s.rise_time,
        "overshoot": s.overshoot,
        "percent_overshoot": s.percent_overshoot,
        "undershoot": s.undershoot,
        "settling_time_s": s.settling_time,
    }
    if json_:
        typer.echo(json.dumps({k: _json_value(values[k]) for k in JSON_KEYS}))
        for p in figures:
            err_console.print(f"wrote {escape(str(p))}", soft_wrap=True)
        return
    how = (
        "given with --step-at"
        if step_at is not None
        else ("detected" if s.t_step > t[0] else "start of the log (detected)")
    )
    unit_note = (f"logged in {spec.unit}, " if spec.unit else "") + f"in {si or 'plain numbers'}"
    console.print(f"file: {escape(str(file))}", soft_wrap=True)
    console.print(
        f"signal: {escape(column)} ({escape(unit_note)}); time: {escape(log.sources['t'])}; "
        f"{log.n} samples at {fs:.6g} Hz "
        f"({log['t'][0]:.6g} to {log['t'][-1]:.6g} s)",
        soft_wrap=True,
    )
    console.print(
        "low-pass: "
        + (
            f"zero-phase 4th-order Butterworth at {lowpass_hz:g} Hz (Section 5.2.1); the "
            f"last {end_effect_samples(fs, lowpass_hz)} samples (the filter's end effect) left "
            "out"
            if lowpass_hz is not None
            else "none"
        ),
        soft_wrap=True,
    )
    console.print(
        f"step at {s.t_step:.6g} s ({how}); initial value {_fmt(s.initial, 6)} {si}; steady window "
        f"[{s.steady_window[0]:.6g}, {s.steady_window[1]:.6g}) s",
        soft_wrap=True,
    )
    u = si or "-"
    tab = Table(title=f"{escape(file.name)}: {escape(column)} (the thesis's Section 2.5 definitions, SI)")
    for c in ("metric", "value", "unit", "definition"):
        tab.add_column(c)
    pct = 100.0 * s.band
    tab.add_row("steady value", _fmt(s.steady_value, 6), u, "Eq 2.1: mean over the steady window")
    tab.add_row("RMS ripple", _fmt(s.rms_ripple), u, "Eq 2.2: RMS about the steady value")
    tab.add_row("rise time", _fmt(s.rise_time), "s", "Section 2.5: step to the first crossing of the final value")
    tab.add_row("overshoot", _fmt(s.overshoot), u, "Section 2.5: peak minus final value")
    tab.add_row("percent overshoot", _fmt(s.percent_overshoot), "%", "Section 2.5: overshoot / increment")
    tab.add_row(
        "undershoot",
        _fmt(s.undershoot),
        u,
        f"Figure 3.9: final minus lowest after the first peak ({_fmt(s.undershoot_percent, 4)} % of the increment)",
    )
    tab.add_row(
        "settling time",
        _fmt(s.settling_time),
        "s",
        f"Section 2.5: last exit from final +/- {pct:.3g} % of the increment",
    )
    console.print(tab)
    if not s.has_step:
        console.print(
            f"no step: the increment {_fmt(s.increment, 4)} {si} is within 3 RMS ripples; the step "
            "metrics are undefined",
            soft_wrap=True,
        )
    for p in figures:
        console.print(f"wrote {escape(str(p))}", soft_wrap=True)


def write_figures(
    out: Path, file: Path, column: str, unit: str, t, x_raw, x, s, fs: float, lowpass_hz: float | None
) -> list[Path]:
    """The PSD (Eq E.3 over the steady window) and the step response, PNG, written atomically;
    titled with the file and the column."""
    from matplotlib.figure import Figure  # lazy: matplotlib only when a figure is drawn (the CLI's start)

    from ..analysis import find_peaks_psd, one_sided_view, psd_e3

    out = Path(out)
    stem = f"{_safe(file.stem)}_{_safe(column)}"
    u = unit or "1"
    filt = f", low-passed at {lowpass_hz:g} Hz" if lowpass_hz is not None else ""
    paths = []

    # step response (Section 2.5, Figure 2.8): the whole log, and the step zoomed
    fig = Figure(figsize=(7.0, 6.0), dpi=120)
    axes = fig.subplots(2, 1)
    t_end = float(t[-1])
    after = t_end - s.t_step
    span = max(2.0 * s.settling_time, 4.0 * s.rise_time) if math.isfinite(s.settling_time) else 0.5 * after
    if not math.isfinite(span) or span <= 0:
        span = 0.5 * after
    zoom = (max(float(t[0]), s.t_step - 0.1 * span), min(t_end, s.t_step + span))
    for k, ax in enumerate(axes):
        if lowpass_hz is not None:
            ax.plot(t, x_raw, color="0.75", lw=0.7, label="as logged")
        ax.plot(t, x, lw=1.0, label="signal" + filt)
        ax.axvline(s.t_step, color="k", ls=":", lw=0.8, label=f"step at {s.t_step:.4g} s")
        ax.axhline(s.steady_value, color="C2", ls="--", lw=0.8, label="steady value (Eq 2.1)")
        if s.has_step:
            half = s.band * abs(s.increment)
            ax.axhspan(
                s.steady_value - half,
                s.steady_value + half,
                color="C2",
                alpha=0.12,
                label=f"settling band +/- {100 * s.band:.3g} %",
            )
            if math.isfinite(s.rise_time):
                ax.plot(
                    [s.t_step + s.rise_time],
                    [s.steady_value],
                    "o",
                    color="C3",
                    ms=4,
                    label=f"rise time {s.rise_time * 1e3:.4g} ms",
                )
            if s.percent_overshoot > 0:
                ax.plot(
                    [s.t_step + s.peak_time],
                    [s.peak],
                    "v",
                    color="C1",
                    ms=5,
                    label=f"overshoot {s.percent_overshoot:.3g} %",
                )
            if math.isfinite(s.settling_time):
                ax.axvline(
                    s.t_step + s.settling_time,
                    color="C2",
                    ls=":",
                    lw=0.8,
                    label=f"settled at {s.settling_time * 1e3:.4g} ms",
                )
        ax.set_ylabel(f"{column} ({u})")
        ax.grid(alpha=0.3)
        if k == 1:
            if s.has_step and zoom[1] > zoom[0]:
                ax.set_xlim(*zoom)
            ax.set_title("around the step", fontsize=8)
            ax.legend(fontsize=7, loc="best")
    axes[1].set_xlabel("time (s)")
    axes[0].set_title(f"{file.name}: {column}\nstep response, the thesis's Section 2.5 metrics{filt}", fontsize=9)
    fig.tight_layout()
    p = out / f"{stem}_step.png"
    out.mkdir(parents=True, exist_ok=True)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format="png")
    paths.append(p)

    # PSD, Eq E.3 (N = L samples of the steady window, mean removed, 4096 as the thesis where there are enough)
    m = (t >= s.steady_window[0]) & (t < s.steady_window[1])
    seg = x[m]
    fig = Figure(figsize=(7.0, 4.2), dpi=120)
    ax = fig.subplots()
    if seg.size >= 8:
        n = min(4096, int(seg.size))
        f, pxx = psd_e3(seg, fs=fs, n=n)
        f1, p1 = one_sided_view(f, pxx)
        with np.errstate(divide="ignore"):
            pdb = 10.0 * np.log10(p1)
        ax.plot(f1[1:], pdb[1:], lw=0.8)
        fp, pp = find_peaks_psd(f, pxx, n=6)
        for fk, pk in zip(fp, pp):
            ax.annotate(
                f"{fk:.3g} Hz", (fk, 10.0 * math.log10(pk)), fontsize=7, xytext=(3, 3), textcoords="offset points"
            )
        sub = f"PSD (Eq E.3), N = L = {n} samples of [{s.steady_window[0]:.4g}, {s.steady_window[1]:.4g}) s at {fs:.4g} Hz"
    else:
        sub = "PSD (Eq E.3): too few steady samples"
    ax.set_xlabel("frequency (Hz)")
    ax.set_ylabel(f"PSD (dB/Hz, re 1 ({u})^2/Hz)")
    ax.grid(alpha=0.3)
    ax.set_title(f"{file.name}: {column}\n{sub}{filt}", fontsize=9)
    fig.tight_layout()
    p = out / f"{stem}_psd.png"
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format="png")
    paths.append(p)
    return paths
