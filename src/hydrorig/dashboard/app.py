"""The dashboard page (Panel widgets, Bokeh plots): one :class:`Dashboard` per browser session.

Every change of a field re-simulates off the event loop (one worker thread per session); a
change made while a run is under way supersedes it: the older run's result is dropped when a
newer one is due, and only the newest form is simulated next.  The page gets decimated data
(min-max buckets, :func:`hydrorig.dashboard.model.decimate`); a zoom sends the visible part at
full resolution; the exports are full resolution.  Bad input leaves the last good run on the
page and puts one message beside the field.
"""

from __future__ import annotations

import io
import multiprocessing
import os
import signal
import threading
import time
import webbrowser
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from contextlib import nullcontext
from functools import partial
from html import escape
from typing import Any

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate
from bokeh.layouts import gridplot
from bokeh.models import ColumnDataSource, CrosshairTool, HoverTool, Range1d
from bokeh.models.annotations import Span
from bokeh.plotting import figure

import hydrorig as hr

from . import export as X
from . import model as M
from .schematic import schematic_svg

#: Panel holds each change from the page for 50 ms to gather a burst of them; the dashboard
#: gathers bursts itself (a newer form supersedes an older one), so changes go through at once
try:
    from panel.reactive import Syncable as _Syncable

    _Syncable._debounce = 0
except Exception:  # pragma: no cover - a Panel without it
    pass

#: set once the warm-up has compiled the first page's kernels: a new page then runs at once
WARM = threading.Event()
_POOL: Any = None
_POOL_LOCK = threading.Lock()
_STOPPED = threading.Event()  # set when the server stops: no new rig process after it


def rig() -> Any:
    """The rig's process (one, shared by every page): the engine runs, and compiles its kernels
    on their first use, there, so that the server's event loop never waits on it."""
    global _POOL
    with _POOL_LOCK:
        if _STOPPED.is_set():
            raise RuntimeError("the dashboard is stopping")
        if _POOL is None:
            _POOL = ProcessPoolExecutor(
                max_workers=1,
                mp_context=multiprocessing.get_context("spawn"),
                initializer=M.follow_parent,
                initargs=(os.getpid(),),
            )
        return _POOL


def submit(fn, *args) -> Any:
    """``fn(*args)`` in the rig's process (a new process if the last one died)."""
    global _POOL

    try:
        return rig().submit(fn, *args)
    except BrokenProcessPool:
        with _POOL_LOCK:
            _POOL = None
        return rig().submit(fn, *args)


COLORS = ("#1f77b4", "#444444", "#2ca02c", "#d62728", "#9467bd")
PIN = "#b5b5b5"

#: the metrics table's style (inside the pane's own shadow root)
TABLE_CSS = """<style>
table { border-collapse: collapse; font-size: 12px; font-family: sans-serif; width: 100%; }
td, th { padding: 1px 6px; border-bottom: 1px solid #eee; text-align: right; white-space: nowrap; }
td:first-child, th:first-child { text-align: left; }
tr.hr-sec td { font-weight: bold; text-align: left; padding-top: 4px; background: #f3f5f8; }
</style>"""
ERR_STYLE = "color:#b03a2e;font-size:12px;font-family:sans-serif"


def _field_label(fid: str) -> str:
    return {
        "kp_a": "Kp = a exp(b P): a",
        "kp_b": "Kp: b",
        "ki_a": "Ki = a exp(b P): a",
        "ki_b": "Ki: b",
        "kd_c2": "Kd = c2 P² + c1 P + c0: c2",
        "kd_c1": "Kd: c1",
        "kd_c0": "Kd: c0",
        "bypass_kp": "Kp",
        "bypass_ki": "Ki",
        "bypass_kd": "Kd",
    }.get(fid, fid)


class Dashboard:
    """The page of one session: fields, views, runs."""

    def __init__(self, params: str | None = None) -> None:
        self.sets = M.Sets()
        self.doc = pn.state.curdoc
        self.current: M.Run | None = None
        self.pinned: M.Run | None = None
        self.window: tuple[float, float] | None = None
        self.runs = 0
        self._want = 0  # the newest form's number
        self._busy = False
        self._quiet = False
        self._last_apply = 0.0
        self.shipped = hr.shipped_sets()
        ref = params or "thesis-calibrated"
        is_file = ref not in self.shipped
        try:
            pset = self.sets.load(self.sets.ref({"params": "file", "params_file": ref}) if is_file else ref)
        except M.FieldError:
            pset = self.sets.load("thesis-calibrated")
        form = M.template_form("standard-step")
        form.update(M.param_form(pset))
        self._build_widgets(form, ref if is_file else None, ref if not is_file else "thesis-calibrated")
        self._build_views()
        self._sync_visibility()
        self.layout = self._layout()
        self._want += 1
        fut = submit(M.compute, self.form(), None)
        try:  # the page comes up with its first run drawn ...
            fut.result(timeout=1.5 if WARM.is_set() else 0.05)
            self._done(self._want, fut)
        except Exception:  # ... or, while the engine compiles, the page first
            self.status.object = "compiling the engine's kernels for the first run (once per installation)…"
            self._busy = True
            n = self._want
            if self.doc is not None and self.doc.session_context is not None:
                # the result is drawn once the page is up (a callback added while the session is
                # still being set up would be lost)
                pn.state.onload(lambda: self._when_done(n, fut))
            else:
                self._when_done(n, fut)

    # ------------------------------------------------------------------ widgets
    def _w(self, fid: str, widget: Any) -> Any:
        widget.css_classes = [f"hr-f-{fid}"]
        self.fields[fid] = widget
        self.errors[fid] = pn.pane.HTML(
            "", css_classes=["hr-err", f"hr-err-{fid}"], visible=False, sizing_mode="stretch_width", margin=(0, 10)
        )
        widget.param.watch(partial(self._changed, fid), "value")
        return widget

    def _row(self, fid: str) -> pn.Column:
        return pn.Column(self.fields[fid], self.errors[fid], margin=0, sizing_mode="stretch_width")

    def _build_widgets(self, form: dict[str, Any], params_file: str | None, params_name: str) -> None:
        self.fields: dict[str, Any] = {}
        self.errors: dict[str, pn.pane.HTML] = {}
        w = pn.widgets
        sets = {s: s for s in self.shipped}
        sets["TOML file…"] = "file"
        self._w("params", w.Select(name="parameter set", options=sets, value="file" if params_file else params_name))
        self._w(
            "params_file",
            w.TextInput(name="parameter-set file (TOML)", value=params_file or "", placeholder="/path/to/set.toml"),
        )
        self._w("circuit", w.Select(name="circuit", options=list(M.CIRCUITS), value=form["circuit"]))
        self._w(
            "scenario",
            w.Select(name="scenario", options={v[0]: k for k, v in M.TEMPLATES.items()}, value=form["scenario"]),
        )
        self._w(
            "cmd_kind",
            w.Select(
                name="what the command drives (command.kind)", options=list(M.COMMAND_KINDS), value=form["cmd_kind"]
            ),
        )
        self._w("cmd_from", w.TextInput(name="step from", value=str(form["cmd_from"])))
        self._w("cmd_to", w.TextInput(name="step to", value=str(form["cmd_to"])))
        self._w("cmd_at", w.TextInput(name="step at", value=str(form["cmd_at"])))
        self._w("cmd_base", w.TextInput(name="command (constant)", value=str(form["cmd_base"])))
        self._w("sine_amplitude", w.TextInput(name="sine amplitude", value=str(form["sine_amplitude"])))
        self._w("sine_frequency", w.TextInput(name="sine frequency", value=str(form["sine_frequency"])))
        self._w("sine_start", w.TextInput(name="sine start", value=str(form["sine_start"])))
        self._w(
            "points",
            w.TextAreaInput(name="command points: TIME, VALUE per line", value=str(form["points"]), height=120),
        )
        self._w(
            "interpolation", w.Select(name="between points", options=["linear", "step"], value=form["interpolation"])
        )
        self._w("duration", w.TextInput(name="duration", value=str(form["duration"])))
        key, label = M.PRESSURE.get(form["circuit"], M.PRESSURE_FULL)
        self._w(
            "pressure",
            w.EditableFloatSlider(
                name=label,
                start=0.0,
                end=20.7,
                step=0.01,
                value=float(form["pressure"]),
                fixed_start=0.0,
                fixed_end=20.7,
                format="0.00",
            ),
        )
        self._w("flywheel", w.Checkbox(name="flywheel on the motor shaft", value=bool(form["flywheel"])))
        self._w("ripple", w.Checkbox(name="ripple and noise sources", value=bool(form["ripple"])))
        self._w("seed", w.IntInput(name="ripple seed", value=int(form["seed"]), start=0))
        for fid in M.PARAM_FIELDS:
            self._w(fid, w.TextInput(name=_field_label(fid), value=str(form[fid])))
        self._w("bypass", w.Checkbox(name="bypass flow control on", value=bool(form["bypass"])))
        self._w(
            "bypass_controller",
            w.Select(
                name="bypass controller (default: the set's kind)",
                options=list(M.BYPASS_KINDS),
                value=form["bypass_controller"],
            ),
        )
        self._w(
            "bypass_setpoint",
            w.TextInput(name="set-point (flow-source and angle protocols)", value=str(form["bypass_setpoint"])),
        )
        self._w(
            "overrides",
            w.TextAreaInput(
                name="any key: KEY=VALUE per line (as --set)",
                value="",
                height=90,
                placeholder="fluid.bulk_modulus=1.2 GPa\nhydraulic_motor.coulomb=0.5 N*m",
            ),
        )
        self._w(
            "substeps",
            w.IntInput(name="plant steps per control period", value=int(form["substeps"]), start=1, end=10000),
        )
        self._w("control_rate", w.TextInput(name="control rate", value=str(form["control_rate"])))
        self.pin_button = w.Button(name="Pin this run", button_type="primary", css_classes=["hr-pin"], width=130)
        self.unpin_button = w.Button(name="Clear pin", css_classes=["hr-unpin"], width=100)
        self.pin_button.on_click(self._pin)
        self.unpin_button.on_click(self._unpin)
        dl = dict(button_type="light", width=150, margin=(4, 6))
        self.downloads = {
            "csv": w.FileDownload(
                callback=partial(self._export_run, "csv"),
                filename="dashboard-run.csv",
                label="Data: CSV",
                css_classes=["hr-dl-csv"],
                **dl,
            ),
            "parquet": w.FileDownload(
                callback=partial(self._export_run, "parquet"),
                filename="dashboard-run.parquet",
                label="Data: Parquet",
                css_classes=["hr-dl-parquet"],
                **dl,
            ),
            "mat": w.FileDownload(
                callback=partial(self._export_run, "mat"),
                filename="dashboard-run.mat",
                label="Data: MAT",
                css_classes=["hr-dl-mat"],
                **dl,
            ),
            "png": w.FileDownload(
                callback=self._export_png,
                filename="dashboard-figure.png",
                label="Figure: PNG",
                css_classes=["hr-dl-png"],
                **dl,
            ),
            "params": w.FileDownload(
                callback=self._export_params,
                filename=X.PARAMS_FILE,
                label="Parameter set: TOML",
                css_classes=["hr-dl-params"],
                **dl,
            ),
            "scenario": w.FileDownload(
                callback=self._export_scenario,
                filename="dashboard-standard-step.toml",
                label="Scenario: TOML",
                css_classes=["hr-dl-scenario"],
                **dl,
            ),
        }
        # fixed heights: a new run changes their text, never the page's layout
        self.status = pn.pane.HTML(
            "starting…",
            css_classes=["hr-status"],
            sizing_mode="stretch_width",
            height=24,
            styles={"font-size": "12px", "color": "#555"},
        )
        self.problem = pn.pane.HTML(
            "", css_classes=["hr-problem"], visible=False, sizing_mode="stretch_width", styles={"color": "#b03a2e"}
        )

    # ------------------------------------------------------------------ views
    def _build_views(self) -> None:
        # explicit ranges, set by the server: the page computes none of its own and sends none back
        self.x_range = Range1d(start=0.0, end=4.0, reset_start=0.0, reset_end=4.0, name="hr-x-range")
        self.y_ranges: dict[str, Range1d] = {}
        cursor = Span(dimension="height", line_color="#888", line_dash="dashed", line_width=1)
        empty = M.plot_source(None)
        self.source = ColumnDataSource(dict(empty), name="hr-src")  # every time plot's data, one time column
        self.pin_source = ColumnDataSource(dict(empty), name="hr-pin")  # the pinned run, drawn grey
        figs = []
        for pid, ylabel, series in M.PLOTS:
            yr = Range1d(start=0.0, end=1.0, name=f"hr-y-{pid}")
            f = figure(
                height=165,
                sizing_mode="stretch_width",
                x_range=self.x_range,
                y_range=yr,
                tools="xpan,xwheel_zoom,box_zoom,reset,save",
                active_scroll="xwheel_zoom",
                y_axis_label=ylabel,
                toolbar_location="right",
                output_backend="canvas",
            )
            f.add_tools(CrosshairTool(overlay=cursor))
            for col, _, _ in series:
                f.line("t", col, source=self.pin_source, color=PIN, line_width=1.6, name=f"hr-pinline-{pid}-{col}")
            for n, (col, _, label) in enumerate(series):
                dash = "dashed" if col.endswith("cmd_rad_s") or col.endswith("cmd_deg") else "solid"
                f.line(
                    "t",
                    col,
                    source=self.source,
                    color=COLORS[n % len(COLORS)],
                    line_width=1.5,
                    line_dash=dash,
                    legend_label=label,
                    name=f"hr-line-{pid}-{col}",
                )
            f.legend.location = "top_right"
            f.legend.click_policy = "hide"
            f.legend.label_text_font_size = "9pt"
            f.legend.spacing = 0
            f.legend.padding = 3  # type: ignore[assignment]
            f.legend.orientation = "horizontal"
            f.legend.background_fill_alpha = 0.6
            f.add_tools(HoverTool(tooltips=[("t", "$x{0.000} s"), ("value", "$y{0.000}")], mode="mouse"))
            self.y_ranges[pid] = yr
            figs.append(f)
        figs[-1].xaxis.axis_label = "t [s]"
        figs[0].on_event(RangesUpdate, self._on_range)  # type: ignore[arg-type]
        self.grid = gridplot(
            [[f] for f in figs], merge_tools=True, toolbar_location="right", sizing_mode="stretch_width"
        )
        pf = figure(
            height=230,
            sizing_mode="stretch_width",
            x_axis_label="f [Hz]",
            y_axis_label="PSD [dB/Hz]",
            tools="pan,wheel_zoom,box_zoom,reset,save",
            title="PSD (Eq E.3, mean removed, dB/Hz) of the measured signal: the steady part after the step "
            "(without a step, the record's second half); grey: the pinned run",
            x_range=Range1d(start=0.0, end=500.0, name="hr-psd-x"),
            y_range=Range1d(start=-120.0, end=0.0, name="hr-psd-y"),
        )
        self.psd_src = ColumnDataSource({"f": [], "p": []}, name="hr-src-psd")
        self.psd_pin = ColumnDataSource({"f": [], "p": []}, name="hr-pin-psd")
        pf.line("f", "p", source=self.psd_pin, color=PIN, line_width=1.4)
        pf.line("f", "p", source=self.psd_src, color=COLORS[0], line_width=1.4)
        pf.add_tools(HoverTool(tooltips=[("f", "$x{0.0} Hz"), ("PSD", "$y{0.0} dB/Hz")]))
        self.psd_fig = pf
        self.schematic = pn.pane.HTML(
            schematic_svg("full", None), css_classes=["hr-schematic-pane"], width=610, height=292, margin=(0, 5)
        )
        self.metrics = pn.pane.HTML(
            "",
            css_classes=["hr-metrics"],
            sizing_mode="stretch_width",
            min_width=380,
            height=425,
            styles={"overflow-y": "auto"},
        )

    def _layout(self) -> pn.viewable.Viewable:
        r = self._row
        card = dict(sizing_mode="stretch_width", margin=(4, 4), header_background="#eef2f7")
        side = pn.Column(
            pn.pane.HTML("<b style='font-size:17px'>hydrorig virtual rig</b>", margin=(6, 10, 0, 10)),
            pn.Card(r("params"), r("params_file"), r("circuit"), r("scenario"), title="Run", **card),
            pn.Card(
                r("cmd_kind"),
                r("cmd_from"),
                r("cmd_to"),
                r("cmd_at"),
                r("cmd_base"),
                r("sine_amplitude"),
                r("sine_frequency"),
                r("sine_start"),
                r("points"),
                r("interpolation"),
                r("duration"),
                title="Command",
                **card,
            ),
            pn.Card(r("pressure"), r("flywheel"), r("ripple"), r("seed"), title="Load and switches", **card),
            pn.Card(
                *[r(f) for f in ("kp_a", "kp_b", "ki_a", "ki_b", "kd_c2", "kd_c1", "kd_c0")],
                title="Swashplate schedule (Eqs 3.2-3.4)",
                **card,
            ),
            pn.Card(
                r("bypass"),
                r("bypass_controller"),
                r("bypass_kp"),
                r("bypass_ki"),
                r("bypass_kd"),
                r("bypass_setpoint"),
                title="Bypass valve controller",
                **card,
            ),
            pn.Card(r("overrides"), title="Any parameter or scenario key", **card),
            pn.Card(r("substeps"), r("control_rate"), title="Solver", collapsed=True, **card),
            width=350,
            margin=(0, 6, 0, 0),
            scroll=False,
        )
        exports = pn.Row(*self.downloads.values(), sizing_mode="stretch_width", margin=(0, 0))
        main = pn.Column(
            pn.Row(
                pn.Column(
                    self.schematic,
                    pn.Row(self.pin_button, self.unpin_button),
                    self.status,
                    self.problem,
                    width=620,
                    margin=0,
                ),
                self.metrics,
                sizing_mode="stretch_width",
            ),
            pn.pane.Bokeh(self.grid, sizing_mode="stretch_width"),
            pn.pane.Bokeh(self.psd_fig, sizing_mode="stretch_width"),
            pn.pane.HTML(
                "<b>Export</b> (full resolution; the TOML files re-run with "
                "<code>hydrorig simulate SCENARIO.toml --params dashboard-params.toml</code>)",
                margin=(4, 10, 0, 10),
            ),
            exports,
            sizing_mode="stretch_width",
        )
        return pn.Row(side, main, sizing_mode="stretch_width")

    # ------------------------------------------------------------------ form
    def form(self) -> dict[str, Any]:
        return {fid: w.value for fid, w in self.fields.items()}

    def _set(self, values: dict[str, Any]) -> None:
        self._quiet = True
        try:
            for fid, v in values.items():
                if fid in self.fields and fid != "scenario":
                    self.fields[fid].value = float(v) if fid == "pressure" else v
        finally:
            self._quiet = False

    def _sync_visibility(self) -> None:
        kind = M.TEMPLATES.get(self.fields["scenario"].value, M.TEMPLATES["standard-step"])[2]
        for fid in ("cmd_from", "cmd_to", "cmd_at"):
            self.fields[fid].visible = kind == "step"
        for fid in ("cmd_base", "sine_amplitude", "sine_frequency", "sine_start"):
            self.fields[fid].visible = kind == "sine"
        for fid in ("points", "interpolation"):
            self.fields[fid].visible = kind == "profile"
        circuit = self.fields["circuit"].value
        self.fields["cmd_kind"].visible = circuit not in M.BENCH
        self.fields["params_file"].visible = self.fields["params"].value == "file"
        self.fields["pressure"].name = M.PRESSURE.get(circuit, M.PRESSURE_FULL)[1]
        for fid, e in self.errors.items():
            if not self.fields[fid].visible:
                e.visible, e.object = False, ""

    def _changed(self, fid: str, event: Any) -> None:
        if self._quiet:
            return
        if fid == "scenario":
            f = M.template_form(event.new)
            self._set({k: v for k, v in f.items() if k not in M.PARAM_FIELDS})
        elif fid == "circuit":
            old, new = M.family(event.old), M.family(event.new)
            if old != new:
                self._set(M.circuit_defaults(event.new))
                tmpl = self.fields["scenario"].value
                want = "pump-step" if new == "pump-relief" else ("standard-step" if tmpl == "pump-step" else tmpl)
                if want != tmpl:
                    self._quiet = True
                    try:
                        self.fields["scenario"].value = want
                    finally:
                        self._quiet = False
        elif fid in ("params", "params_file"):
            try:
                pset = self.sets.load(
                    self.sets.ref(self.form()), "params_file" if self.fields["params"].value == "file" else "params"
                )
                self._set(M.param_form(pset))
            except M.FieldError:
                pass  # the run reports it beside the field
        self._sync_visibility()
        self.request()

    # ------------------------------------------------------------------ runs
    def request(self) -> None:
        """A newer form: simulate it when the worker is free (an older result is then dropped)."""
        self._want += 1
        if not self._busy:
            self._start()

    def _start(self) -> None:
        self._busy = True
        try:
            fut = submit(M.compute, self.form(), self.window)
        except Exception as exc:  # no rig process could be had: say so, keep the page
            self._busy = False
            self._show_error(None, f"the rig's process could not run: {type(exc).__name__}: {exc}")
            return
        self._when_done(self._want, fut)

    def _when_done(self, n: int, fut) -> None:
        doc = self.doc

        def done(f):
            if doc is not None:
                doc.add_next_tick_callback(partial(self._done, n, f))
            else:
                self._done(n, f)

        fut.add_done_callback(done)

    def _done(self, n: int, fut) -> None:
        self._busy = False
        try:
            kind, payload = fut.result()
        except Exception as exc:  # the rig's process died: the next run starts a new one
            kind, payload = "internal", f"{type(exc).__name__}: {exc}"
        superseded = n < self._want
        if superseded:
            self._start()  # the newest form next; this result is dropped ...
            if time.perf_counter() - self._last_apply < 0.25 or kind != "ok":
                return  # ... unless the page has shown nothing for a while (a long drag)
        with self._hold():  # every change of the page in one message
            if kind == "ok":
                self._apply(*payload)
            elif kind == "field":
                self._show_error(*payload)
            else:
                self._show_error(
                    None, f"{'simulation failed' if kind == 'simulation' else 'internal error'}: {payload}"
                )

    def _hold(self):
        if self.doc is None:
            return nullcontext()
        return pn.io.hold(self.doc)

    def _show_error(self, fid: str | None, message: str) -> None:
        for f, e in self.errors.items():
            if f != fid and e.visible:
                e.visible, e.object = False, ""
        if fid is not None and fid in self.errors:
            if not self.fields[fid].visible:  # a hidden field's key: say it where it can be seen
                fid = "overrides"
            e = self.errors[fid]
            e.object = f"<span class='msg' data-field='{fid}' style='{ERR_STYLE}'>{_esc(message)}</span>"
            e.visible = True
            self.problem.visible = False
        else:
            self.problem.object = f"<span class='msg' style='{ERR_STYLE}'>{_esc(message)}</span>"
            self.problem.visible = True
        self.status.object = (
            f"<span data-run='{self.runs}'>not run: the last good run (#{self.runs}) stays on the page</span>"
        )

    def _apply(self, run: M.Run, prepared: dict[str, Any], window) -> None:
        t0 = time.perf_counter()
        run.series = M.series_of(run.result)
        self.runs += 1
        old = self.current
        self.current = run
        for e in self.errors.values():
            if e.visible:
                e.visible, e.object = False, ""
        if self.problem.visible:
            self.problem.visible, self.problem.object = False, ""
        t = run.t
        if old is not None and (old.t[0], old.t[-1]) != (t[0], t[-1]):
            self.window = None  # another duration: the zoom goes
        if self.window is None:
            self._set_range(self.x_range, float(t[0]), float(t[-1]))
        self.source.data = prepared["plot"] if window == self.window else M.plot_source(run, self.window)
        self.source.tags = [self.runs]
        if self.pinned is not None and window != self.window:
            self._draw_pin()
        self._fit_y()
        self.psd_src.data = prepared["psd"]
        self._fit_psd()
        self.schematic.object = prepared["svg"]
        self.metrics.object = metrics_table(run, self.pinned)
        sc = run.built.scenario
        self.downloads["scenario"].filename = f"{sc.name}.toml"
        tm = run.timings
        self.status.object = (
            f"<span data-run='{self.runs}'>run #{self.runs} · {_esc(sc.params.name)} · "
            f"{_esc(sc.circuit)} · simulate {tm['simulate_ms']:.1f} ms · "
            f"server {tm['compute_ms'] + 1e3 * (time.perf_counter() - t0):.1f} ms</span>"
        )
        self._last_apply = time.perf_counter()

    @staticmethod
    def _set_range(r: Any, lo: float, hi: float) -> None:
        if (r.start, r.end) != (lo, hi):
            r.update(start=lo, end=hi, reset_start=lo, reset_end=hi)

    def _fit_y(self) -> None:
        for pid, (lo, hi) in M.y_ranges([self.current, self.pinned], self.window).items():
            self._set_range(self.y_ranges[pid], lo, hi)

    def _fit_psd(self) -> None:
        f = [r.psd[0] for r in (self.current, self.pinned) if r is not None and r.psd[0].size]
        p = [r.psd[1][np.isfinite(r.psd[1])] for r in (self.current, self.pinned) if r is not None and r.psd[1].size]
        p = [x for x in p if x.size]
        if f and p:
            self._set_range(self.psd_fig.x_range, 0.0, float(max(x[-1] for x in f)))
            lo, hi = float(min(x.min() for x in p)), float(max(x.max() for x in p))
            self._set_range(self.psd_fig.y_range, lo - 5.0, hi + 5.0)

    def _on_range(self, event: RangesUpdate) -> None:
        if self.current is None or event.x0 is None or event.x1 is None:
            return
        t = self.current.t
        x0, x1 = float(event.x0), float(event.x1)
        window = None if (x0 <= t[0] and x1 >= t[-1]) else (x0, x1)
        if window == self.window:
            return
        self.window = window  # the visible part again at full resolution
        with self._hold():
            self.source.data = M.plot_source(self.current, window)
            if self.pinned is not None:
                self._draw_pin()

    # ------------------------------------------------------------------ pin
    def _draw_pin(self) -> None:
        self.pin_source.data = M.plot_source(self.pinned, self.window)
        if self.pinned is not None:
            self.psd_pin.data = {"f": self.pinned.psd[0], "p": self.pinned.psd[1]}
        else:
            self.psd_pin.data = {"f": [], "p": []}

    def _pin(self, _event=None) -> None:
        if self.current is None:
            return
        self.pinned = self.current
        with self._hold():
            self._draw_pin()
            self._fit_y()
            self._fit_psd()
            self.metrics.object = metrics_table(self.current, self.pinned)

    def _unpin(self, _event=None) -> None:
        self.pinned = None
        with self._hold():
            self._draw_pin()
            self._fit_y()
            self._fit_psd()
            if self.current is not None:
                self.metrics.object = metrics_table(self.current, None)

    # ------------------------------------------------------------------ exports
    def _need_run(self) -> M.Run:
        if self.current is None:
            raise RuntimeError("no run yet")
        return self.current

    def _export_run(self, fmt: str) -> io.BytesIO:
        run = self._need_run()
        self.downloads[fmt].filename = f"{run.built.scenario.name}.{fmt}"
        return io.BytesIO(X.run_bytes(run, fmt))

    def _export_png(self) -> io.BytesIO:
        return io.BytesIO(X.figure_png(self._need_run(), self.pinned, self.window))

    def _export_params(self) -> io.BytesIO:
        return io.BytesIO(X.params_toml(self._need_run().built).encode())

    def _export_scenario(self) -> io.BytesIO:
        return io.BytesIO(X.scenario_toml(self._need_run().built).encode())


def _esc(s: Any) -> str:
    return escape(str(s))


def metrics_table(run: M.Run, pinned: M.Run | None = None) -> str:
    """The Section 2.5 metrics of the primary signal and the efficiencies, as an HTML table."""
    col, label, unit, _ = run.primary
    runs = [("this run", run)] + ([("pinned", pinned)] if pinned is not None else [])
    head = "".join(f"<th>{n}</th>" for n, _ in runs)
    rows = [f"<tr><th>quantity</th>{head}</tr>"]

    def sec(title: str) -> None:
        rows.append(f"<tr class='hr-sec'><td colspan='{1 + len(runs)}'>{_esc(title)}</td></tr>")

    def row(key: str, name: str, scale: float = 1.0, u: str = "", digits: int = 4) -> None:
        cells = []
        for n, r in runs:
            raw = r.metrics.get(key, float("nan"))  # data-value: the number in SI (fractions, %)
            v = raw * scale
            attr = f" data-metric='{key}' data-value='{raw!r}'" if n == "this run" else f" data-pinned='{key}'"
            cells.append(f"<td{attr}>{M.fmt(v, u, digits)}</td>")
        rows.append(f"<tr><td>{_esc(name)}</td>{''.join(cells)}</tr>")

    sc = run.built.scenario
    sec(f"{label} ({unit}), Section 2.5; step at {M.fmt(run.metrics.get('t_step', float('nan')), 's')}")
    row("steady", "steady value (Eq 2.1)", 1, unit)
    row("ripple", "RMS ripple (Eq 2.2)", 1, unit, 3)
    row("rise_time", "rise time", 1e3, "ms", 3)
    row("percent_overshoot", "overshoot", 1, "%", 3)
    row("overshoot", "overshoot (peak − final)", 1, unit, 3)
    row("undershoot", "undershoot", 1, "%", 3)
    row("settling_time", "settling time (2 %)", 1e3, "ms", 3)
    row("peak", "peak", 1, unit)
    if M.family(sc.circuit) == "full":
        sec("efficiency (Section 5.2.2): transient / steady / whole window")
        for w in ("transient", "steady", "whole"):
            row(f"eta_flow_{w}", f"Eq 2.3 flow Qm/Qp, {w}", 100, "%", 4)
        if any(r.paired for _, r in runs):
            for w in ("transient", "steady", "whole"):
                row(f"eta_rel_{w}", f"relative ω/ω no bypass, {w}", 100, "%", 4)
            row("eta_rel_means", "Eq 2.4 ratio of means, whole", 100, "%", 4)
    sec("spectrum")
    row("psd_peak_hz", "strongest PSD peak", 1, "Hz", 4)
    row("psd_peak_db", "its level", 1, "dB/Hz", 3)
    caption = (
        f"<div style='font-size:11px;color:#666'>parameter set {_esc(sc.params.name)}; "
        f"circuit {_esc(sc.circuit)}; bypass {'on' if sc.bypass else 'off'}"
        + (f"; pinned: {_esc(pinned.built.scenario.params.name)}" if pinned is not None else "")
        + "</div>"
    )
    return f"{TABLE_CSS}<table>{''.join(rows)}</table>{caption}"


def make_app(params: str | None = None) -> pn.viewable.Viewable:
    """A new page (Panel calls this once per browser session)."""
    return Dashboard(params).layout


def serve(
    port: int = 5006,
    params: str | None = None,
    open_browser: bool = True,
    address: str = "127.0.0.1",
    warm: bool = True,
) -> None:
    """Serve the dashboard on ``address:port`` until interrupted; open it in the browser."""
    if warm:
        submit(M.warm_up).add_done_callback(lambda f: WARM.set())
    origins = [f"{address}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"]

    def page() -> pn.viewable.Viewable:
        return make_app(params)

    server = pn.serve(
        {"/": page},
        port=port,
        address=address,
        websocket_origin=origins,
        show=False,
        start=False,
        title="hydrorig dashboard",
        verbose=False,
        liveness=True,
    )
    url = f"http://{address}:{port}/"
    print(f"hydrorig dashboard at {url} (Ctrl+C stops it; {url}liveness answers once it serves)", flush=True)
    if open_browser:
        server.io_loop.add_callback(lambda: webbrowser.open(url))
    server.start()

    def stop(*_):  # SIGTERM stops the loop as Ctrl+C does, and the rig with it
        server.io_loop.add_callback_from_signal(server.io_loop.stop)

    try:
        signal.signal(signal.SIGTERM, stop)
    except ValueError:  # not the main thread
        pass
    try:
        server.io_loop.start()
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
        stop_rig()


def stop_rig() -> None:
    """End the rig's process now (a run under way, a kernel being compiled, is abandoned)."""
    global _POOL
    with _POOL_LOCK:
        _STOPPED.set()
        pool, _POOL = _POOL, None
    if pool is None:
        return
    for proc in list(getattr(pool, "_processes", {}).values()):
        proc.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
