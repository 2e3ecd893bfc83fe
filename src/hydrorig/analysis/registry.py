"""Named metrics: the one vocabulary of what a run is measured by.

Every metric the tools name -- a sweep file's ``[metrics]``, the batch runner's
``run_many(..., metrics=...)``, calibration's metric targets, the experiments' step
measure -- is an entry of :data:`METRICS`: a name, a unit, what it is (citing the thesis's
Section 2.5 definitions, Figure 2.8, Eqs 2.1-2.5) and its options.  :func:`measure` applies
a tuple of :class:`MetricSpec` (a metric with its options) to one run's result; the step
family is :func:`step_values` on plain arrays (the experiments measure filtered signals in
display units with it).

A *result* here is anything shaped like :class:`hydrorig.Result`: ``result.t`` (s),
``result[column]``, ``result.scenario`` (``command_times``, ``command_values``, ``circuit``,
``command_kind``) and ``result.volumes``; analysis imports nothing above itself.

Windows are half-open ``[t0, t1)`` (s, :func:`~hydrorig.analysis._checks.window_mask`),
written as two anchors ``(anchor, offset)`` with anchor ``abs`` (offset is the time),
``start``, ``step`` (the first change of the command, or ``t_step``) or ``end`` (the last
sample plus one period, so that the last sample is inside); :data:`NAMED_WINDOWS` are the
thesis's (``transient`` step to step + 0.2 s, ``steady`` step + 0.2 s to the end, ``whole``
step to the end; Section 5.2.2, :func:`~hydrorig.analysis.efficiency_windows`).

A metric that cannot be computed for a run (a window outside the record, no step) is NaN
with a note; :func:`measure` never raises for one.
"""

from __future__ import annotations

import difflib
import json
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from . import metrics as A
from ._checks import window_mask
from .efficiency import relative_efficiency_flow, relative_efficiency_pointwise, relative_efficiency_ratio_of_means
from .metrics import step_metrics

__all__ = [
    "Metric",
    "METRICS",
    "ALIASES",
    "MetricSpec",
    "NAMED_WINDOWS",
    "VOLUMES",
    "STEP_FIELDS",
    "column_unit",
    "metric",
    "value_as",
    "measure",
    "step_values",
    "step_time",
    "commanded_column",
    "default_column",
    "Evaluator",
    "specs_of",
    "metrics_fingerprint",
]


@dataclass(frozen=True)
class Metric:
    """One named metric: what it measures, its unit, its options and defaults.

    ``unit``: ``"s"``, ``"%"``, ``"Hz"``, ``"m^3"``, ``""`` (a number or flag) or ``"column"``
    (the unit of the measured column, :func:`column_unit`).  ``window``: the default window's
    name (window metrics); ``column``: a fixed default column (None: the circuit's commanded
    quantity, :func:`default_column`).
    """

    name: str
    family: str  # step | window | last | limit | flow_efficiency | relative_efficiency | volume
    unit: str
    doc: str
    options: frozenset
    window: str | None = None
    column: str | None = None

    def unit_for(self, column: str | None) -> str:
        """The metric's unit when measured on ``column`` (a pint-readable unit, "" for a pure number)."""
        return column_unit(column or "") if self.unit == "column" else self.unit


_STEP_OPTS = {"column", "t_step", "final", "initial", "band", "final_window"}
_WIN_OPTS = {"column", "window", "t_step"}


def _m(name, family, unit, doc, options, window=None, column=None) -> Metric:
    return Metric(name, family, unit, doc, frozenset(options), window, column)


METRICS: dict[str, Metric] = {
    m.name: m
    for m in [
        _m(
            "rise_time",
            "step",
            "s",
            "time from the step to the first crossing of the final value (Section 2.5, Figure 2.8)",
            _STEP_OPTS,
        ),
        _m("rise_time_10_90", "step", "s", "time from 10 % to 90 % of the increment (first crossings)", _STEP_OPTS),
        _m("overshoot", "step", "column", "peak minus final value (Section 2.5)", _STEP_OPTS),
        _m(
            "percent_overshoot",
            "step",
            "%",
            "overshoot in % of the increment final - initial (Section 2.5)",
            _STEP_OPTS,
        ),
        _m(
            "undershoot_percent",
            "step",
            "%",
            "final value minus the lowest value after the first peak, % of the increment "
            "(docs/conventions.md, undershoot; Figure 3.9)",
            _STEP_OPTS,
        ),
        _m(
            "settling_time",
            "step",
            "s",
            "last exit from the +/- band (default 2 %) of the increment around the final value (Section 2.5)",
            _STEP_OPTS,
        ),
        _m("peak", "step", "column", "extreme value after the step, in the step's direction", _STEP_OPTS),
        _m("peak_time", "step", "s", "time of the peak after the step", _STEP_OPTS),
        _m(
            "final",
            "step",
            "column",
            "final (steady) value of the step: Eq 2.1 mean over the last 25 % of the post-step "
            "record, or over final_window",
            _STEP_OPTS,
        ),
        _m(
            "initial",
            "step",
            "column",
            "initial value of the step: Eq 2.1 mean over the last 25 % of the pre-step record",
            _STEP_OPTS,
        ),
        _m("steady_mean", "window", "column", "Eq 2.1 mean over the window", _WIN_OPTS, "steady"),
        _m(
            "steady_speed",
            "window",
            "rad/s",
            "Eq 2.1 mean motor speed over the steady window",
            _WIN_OPTS,
            "steady",
            "motor_speed_rad_s",
        ),
        _m("ripple_rms", "window", "column", "Eq 2.2 RMS ripple over the window", _WIN_OPTS, "steady"),
        _m("mean", "window", "column", "mean over the window", _WIN_OPTS, "all"),
        _m("min", "window", "column", "minimum over the window", _WIN_OPTS, "all"),
        _m("max", "window", "column", "maximum over the window", _WIN_OPTS, "all"),
        _m("std", "window", "column", "standard deviation over the window", _WIN_OPTS, "all"),
        _m("last", "last", "column", "last sample of the column", {"column"}),
        _m(
            "limit_cycle",
            "limit",
            "",
            "1 if a sustained oscillation (has_limit_cycle, Sections 2.5, 5.3) is found in the window, else 0",
            _WIN_OPTS | {"rel_amplitude"},
            "steady",
        ),
        _m(
            "limit_cycle_amplitude",
            "limit",
            "column",
            "sine-equivalent amplitude of the oscillation in the window",
            _WIN_OPTS | {"rel_amplitude"},
            "steady",
        ),
        _m(
            "limit_cycle_frequency",
            "limit",
            "Hz",
            "oscillation frequency in the window",
            _WIN_OPTS | {"rel_amplitude"},
            "steady",
        ),
        _m(
            "flow_efficiency",
            "flow_efficiency",
            "",
            "Eq 2.3: mean motor flow / mean pump flow over the window",
            {"window", "t_step"},
            "whole",
        ),
        _m(
            "relative_efficiency",
            "relative_efficiency",
            "",
            "Section 5.2.2: mean of speed(run) / speed(reference run) over the window; the reference is the same "
            "run with `reference` overrides (default bypass.enabled = false), same seed; method pointwise or "
            "ratio_of_means (Eq 2.4)",
            _WIN_OPTS | {"reference", "method"},
            "whole",
        ),
        _m(
            "volume",
            "volume",
            "m^3",
            "integrated volume over the run: which = pump, motor, bypass, leak, relief, cavitation",
            {"which"},
        ),
    ]
}

# the experiments' metrics.csv names: (registry metric, scale, unit shown)
ALIASES: dict[str, tuple[str, float, str]] = {
    "rise_time_ms": ("rise_time", 1e3, "ms"),
    "rise_time_10_90_ms": ("rise_time_10_90", 1e3, "ms"),
    "settling_time_ms": ("settling_time", 1e3, "ms"),
    "peak_time_ms": ("peak_time", 1e3, "ms"),
    "rms_ripple": ("ripple_rms", 1.0, "column"),
    "lc_frequency_Hz": ("limit_cycle_frequency", 1.0, "Hz"),
    "lc_amplitude": ("limit_cycle_amplitude", 1.0, "column"),
}

STEP_FIELDS = {n: n for n, m in METRICS.items() if m.family == "step"}

NAMED_WINDOWS = {
    "transient": (("step", 0.0), ("step", 0.2)),
    "steady": (("step", 0.2), ("end", 0.0)),
    "whole": (("step", 0.0), ("end", 0.0)),
    "post": (("step", 0.0), ("end", 0.0)),
    "pre": (("start", 0.0), ("step", 0.0)),
    "all": (("start", 0.0), ("end", 0.0)),
}
VOLUMES = ("pump", "motor", "bypass", "leak", "relief", "cavitation")


def value_as(name: str, values) -> float:
    """The value of ``name`` -- a metric or an alias such as ``rise_time_ms`` (:data:`ALIASES`) --
    from ``values``: a mapping of metric names or an object with them as attributes
    (:class:`~hydrorig.analysis.StepMetrics`)."""
    base, scale, _ = ALIASES.get(name, (name, 1.0, ""))
    v = values[base] if isinstance(values, Mapping) else getattr(values, base)
    return v * scale if scale != 1.0 else v


def metric(name: str) -> Metric:
    """The registry entry ``name`` (an experiments' alias such as ``rise_time_ms`` gives its metric)."""
    if name in METRICS:
        return METRICS[name]
    if name in ALIASES:
        return METRICS[ALIASES[name][0]]

    close = difflib.get_close_matches(str(name), list(METRICS), n=3, cutoff=0.6)
    raise KeyError(
        f"unknown metric {name!r}"
        + (f" (did you mean {' or '.join(map(repr, close))}?)" if close else "")
        + "; metrics: "
        + ", ".join(METRICS)
    )


def column_unit(column: str) -> str:
    """The unit of a result column, from its name's suffix (docs/conventions.md, columns)."""
    for suffix, unit in (
        ("_rad_s", "rad/s"),
        ("_deg", "deg"),
        ("_Pa", "Pa"),
        ("_m3_s", "m^3/s"),
        ("_A", "A"),
        ("_V", "V"),
        ("_rad", "rad"),
        ("_s", "s"),
    ):
        if column.endswith(suffix):
            return unit
    return ""


@dataclass(frozen=True)
class MetricSpec:
    """A metric of :data:`METRICS` (``recipe``) with its options, measured under ``name``.

    ``window``: two anchors (module docstring) or None for the metric's default;
    ``final``/``initial``: ``"measured"`` (Eq 2.1 means, :func:`~hydrorig.analysis.step_metrics`'s
    defaults), ``"command"`` (the commanded value) or a number in the column's unit;
    ``final_window``: (t0, t1) s for the measured final value; ``reference``: the overrides
    ((key, value), ...) that make the paired run of ``relative_efficiency``.
    """

    name: str
    recipe: str
    column: str | None = None
    window: tuple | None = None
    t_step: float | None = None
    final: Any = "measured"
    initial: Any = "measured"
    band: float = 0.02
    method: str = "pointwise"
    which: str = "bypass"
    rel_amplitude: float = 0.05
    reference: tuple = ()  # ((key, worker value), ...)
    reference_written: tuple = field(default=(), compare=False)
    final_window: tuple | None = None

    def fingerprint(self) -> dict:
        """The fields that define the metric (what a run id hashes), as a dict."""
        d = asdict(self)
        d.pop("reference_written")
        if d["final_window"] is None:  # absent from older definitions: same ids
            d.pop("final_window")
        return d


def specs_of(metrics: Mapping[str, Any] | Iterable[str | MetricSpec] | None) -> tuple[MetricSpec, ...]:
    """Plain metric specs: names (``["rise_time", ...]``), ``MetricSpec`` objects, or a mapping
    name -> metric name or a dict of options (``{"recipe": "max", "column": "pump_pressure_Pa",
    "window": "whole"}``; a window by name or as anchors).  No unit parsing here: sweep files
    go through :func:`hydrorig.sweep.metrics.parse_metric`, which validates units and keys."""
    if metrics is None:
        return ()
    items = (
        metrics.items()
        if isinstance(metrics, Mapping)
        else [(m.name, m) if isinstance(m, MetricSpec) else (m, m) for m in metrics]
    )
    out = []
    for name, raw in items:
        if isinstance(raw, MetricSpec):
            out.append(raw)
            continue
        opts: dict[str, Any] = {"recipe": raw} if isinstance(raw, str) else dict(raw)
        recipe = opts.pop("recipe", name)
        metric(recipe)
        if isinstance(opts.get("window"), str):
            opts["window"] = NAMED_WINDOWS[opts["window"]]
        m = METRICS[recipe]
        if "window" in m.options and opts.get("window") is None:
            assert m.window is not None, recipe  # a recipe with a window option names its default
            opts["window"] = NAMED_WINDOWS[m.window]
        if m.column is not None:
            opts.setdefault("column", m.column)
        out.append(MetricSpec(name=name, recipe=recipe, **opts))
    return tuple(out)


def metrics_fingerprint(specs: tuple[MetricSpec, ...]) -> str:
    return json.dumps([m.fingerprint() for m in specs], sort_keys=True, default=repr)


# --------------------------------------------------------------------------- evaluation
def commanded_column(sc) -> str | None:
    """The column of the commanded quantity of the scenario's circuit (None if there is none)."""
    if sc.circuit == "full":
        return "motor_speed_rad_s" if sc.command_kind == "speed" else "swash_deg"
    return {"pump-relief": "swash_deg", "valve-bench": "bypass_flow_m3_s"}.get(sc.circuit)


def default_column(sc) -> str:
    return commanded_column(sc) or "motor_speed_rad_s"


def step_time(sc, m: MetricSpec) -> tuple[float, int]:
    """(time of the step, index of the new command value): ``t_step``, else the command's first change."""
    vs, ts = sc.command_values, sc.command_times
    if m.t_step is not None:
        k = max([i for i, t in enumerate(ts) if t <= m.t_step] or [0])
        return m.t_step, k
    for i in range(1, len(vs)):
        if vs[i] != vs[i - 1]:
            return ts[i], i
    raise ValueError("the command has no step; give t_step")


def _resolve(ref: tuple[str, float], t: np.ndarray, ts: float | None) -> float:
    anchor, off = ref
    if anchor == "abs":
        return off
    if anchor == "start":
        return float(t[0]) + off
    if anchor == "end":
        return float(t[-1] + (t[-1] - t[-2])) + off
    if ts is None:
        raise ValueError("window refers to the step, but the command has no step")
    return ts + off


def _needs_step(m: MetricSpec) -> bool:
    return m.window is not None and any(r[0] == "step" for r in m.window)


def step_values(t, x, t_step: float, final=None, initial=None, band: float = 0.02, final_window=None):
    """The step family on plain arrays: :func:`~hydrorig.analysis.step_metrics` (Section 2.5,
    Figure 2.8), whose fields are the step metrics' names (``rise_time``, ``percent_overshoot``,
    ``settling_time``, ``peak``, ``final``, ...)."""
    return step_metrics(t, x, t_step, final=final, initial=initial, band=band, final_window=final_window)


class Evaluator:
    """Measure a run by a tuple of :class:`MetricSpec`; ``reference(overrides) -> result``
    supplies the paired runs of ``relative_efficiency``."""

    def __init__(self, specs: tuple[MetricSpec, ...], reference: Callable[[tuple], Any] | None = None):
        self.specs = tuple(specs)
        self.reference = reference

    def __call__(self, result, sc=None) -> tuple[dict[str, float], list[str]]:
        sc = sc if sc is not None else result.scenario
        out: dict[str, float] = {}
        notes: list[str] = []
        cache: dict[tuple, Any] = {}
        t = result.t
        for m in self.specs:
            try:
                out[m.name] = float(self._one(m, result, sc, t, cache))
            except Exception as exc:  # noqa: BLE001 - a metric that cannot be computed is NaN plus a note
                out[m.name] = math.nan
                notes.append(f"{m.name}: {exc}")
        return out, notes

    def _window(self, m, t, sc):
        ts = step_time(sc, m)[0] if _needs_step(m) else None
        return _resolve(m.window[0], t, ts), _resolve(m.window[1], t, ts)

    def _one(self, m: MetricSpec, r, sc, t, cache):
        rc = METRICS[m.recipe]
        col = m.column or default_column(sc)
        if rc.family == "step":
            ts, k = step_time(sc, m)
            levels: list[float | None] = []
            for lv, idx in ((m.final, k), (m.initial, k - 1)):
                if lv == "measured":
                    levels.append(None)
                elif lv == "command":
                    cc = commanded_column(sc)
                    if col != cc or idx < 0:
                        raise ValueError(f"'command' level needs the commanded column {cc!r}")
                    v = sc.command_values[idx]
                    levels.append(math.degrees(v) if col.endswith("_deg") else v)
                else:
                    levels.append(float(lv))
            key: tuple = ("step", col, ts, levels[0], levels[1], m.band, m.final_window)
            if key not in cache:
                cache[key] = step_values(
                    t, r[col], ts, final=levels[0], initial=levels[1], band=m.band, final_window=m.final_window
                )
            return getattr(cache[key], STEP_FIELDS[m.recipe])
        if rc.family == "last":
            return r[col][-1]
        if rc.family == "volume":
            return r.volumes[m.which]
        t0, t1 = self._window(m, t, sc)
        if rc.family == "window":
            x = r[col][window_mask(t, t0, t1)]
            if m.recipe in ("steady_mean", "steady_speed"):
                return A.steady_state(x)
            if m.recipe == "ripple_rms":
                return A.rms_ripple(x)
            stats: dict[str, Callable[[np.ndarray], Any]] = {
                "mean": np.mean,
                "min": np.min,
                "max": np.max,
                "std": np.std,
            }
            return stats[m.recipe](x)
        if rc.family == "limit":
            key = ("lc", col, t0, t1, m.rel_amplitude)
            if key not in cache:
                cache[key] = A.has_limit_cycle(t, r[col], t0, t1, rel_amplitude=m.rel_amplitude)
            lc = cache[key]
            if m.recipe == "limit_cycle":
                return 1.0 if lc.flag else 0.0
            return lc.amplitude if m.recipe == "limit_cycle_amplitude" else lc.frequency
        if rc.family == "flow_efficiency":
            return relative_efficiency_flow(t, r["motor_flow_m3_s"], r["pump_flow_m3_s"], t0, t1)
        if rc.family == "relative_efficiency":
            if self.reference is None:
                raise ValueError("no reference runner")
            ref = self.reference(m.reference)
            if ref.t.shape != t.shape or not np.array_equal(ref.t, t):
                raise ValueError("the reference run has other sample times")
            f = relative_efficiency_pointwise if m.method == "pointwise" else relative_efficiency_ratio_of_means
            return f(t, r[col], ref[col], t0, t1)
        raise AssertionError(rc.family)


def measure(
    result, metrics, reference: Callable[[tuple], Any] | None = None, scenario=None
) -> tuple[dict[str, float], list[str]]:
    """Measure ``result`` by ``metrics`` (names, a mapping or :class:`MetricSpec` objects, see
    :func:`specs_of`): ``({name: value}, notes)``; a metric that cannot be computed is NaN with a note."""
    specs = (
        metrics if isinstance(metrics, tuple) and all(isinstance(m, MetricSpec) for m in metrics) else specs_of(metrics)
    )
    return Evaluator(specs, reference)(result, scenario)
