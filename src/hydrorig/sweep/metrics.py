"""Named metric recipes: a toolkit function (:mod:`hydrorig.analysis`) applied to a named
result column over a named window, one float per run.

In a sweep file::

    [metrics]
    rise_time = "rise_time"                                   # a recipe with its defaults
    overshoot = { recipe = "percent_overshoot" }
    steady = { recipe = "steady_mean", column = "motor_speed_rad_s", window = ["step+0.2 s", "end"] }
    peak_pressure = { recipe = "max", column = "pump_pressure_Pa", window = "whole" }
    eta_transient = { recipe = "relative_efficiency", window = "transient",
                      reference = { "bypass.enabled" = false } }

Windows are half-open ``[t0, t1)`` in seconds: a name (``transient`` = step to step + 0.2 s,
``steady`` = step + 0.2 s to the end, ``whole`` = step to the end, ``pre`` = start to the step,
``all``), or two times, each a quantity (``"2.2 s"``) or ``start``, ``step``, ``end`` with an
optional offset (``"step+0.2 s"``, ``"end-1 s"``). ``step`` is the first change of the
command (or ``t_step``). The column defaults to the commanded quantity of the circuit
(motor speed for the full circuit, swashplate angle in degrees for the pump bench).

A metric that cannot be computed for a run (a window outside the record, no step) gives
NaN and a note in the run's ``warning`` column; the run still counts as ``ok``.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Mapping

import numpy as np

from ..analysis._checks import window_mask
from ..engine.result import COLUMNS
from ..units import UnitError, to_si
from .errors import SweepError

STEP_FIELDS = {"rise_time": "rise_time", "rise_time_10_90": "rise_time_10_90", "overshoot": "overshoot",
               "percent_overshoot": "percent_overshoot", "undershoot_percent": "undershoot_percent",
               "settling_time": "settling_time", "peak": "peak", "peak_time": "peak_time"}

_STEP_OPTS = {"column", "t_step", "final", "initial", "band"}
_WIN_OPTS = {"column", "window", "t_step"}


@dataclass(frozen=True)
class Recipe:
    name: str
    family: str            # step | window | last | limit | flow_efficiency | relative_efficiency | volume
    doc: str
    options: frozenset
    window: str | None = None
    column: str | None = None   # fixed default column (None: the circuit's commanded quantity)


def _r(name, family, doc, options, window=None, column=None) -> Recipe:
    return Recipe(name, family, doc, frozenset(options), window, column)


RECIPES: dict[str, Recipe] = {r.name: r for r in [
    _r("rise_time", "step", "time from the step to the first crossing of the final value [s] (Section 2.5)", _STEP_OPTS),
    _r("rise_time_10_90", "step", "10 % to 90 % rise time [s]", _STEP_OPTS),
    _r("overshoot", "step", "peak minus final value [column unit]", _STEP_OPTS),
    _r("percent_overshoot", "step", "overshoot in % of the increment (Section 2.5)", _STEP_OPTS),
    _r("undershoot_percent", "step", "undershoot after the first peak, % of the increment", _STEP_OPTS),
    _r("settling_time", "step", "last exit from the +/- band (default 2 %) around the final value [s]", _STEP_OPTS),
    _r("peak", "step", "extreme value after the step [column unit]", _STEP_OPTS),
    _r("peak_time", "step", "time of the peak after the step [s]", _STEP_OPTS),
    _r("steady_mean", "window", "Eq 2.1 mean over the window [column unit]", _WIN_OPTS, "steady"),
    _r("steady_speed", "window", "Eq 2.1 mean motor speed over the steady window [rad/s]", _WIN_OPTS, "steady",
       "motor_speed_rad_s"),
    _r("ripple_rms", "window", "Eq 2.2 RMS ripple over the window [column unit]", _WIN_OPTS, "steady"),
    _r("mean", "window", "mean over the window", _WIN_OPTS, "all"),
    _r("min", "window", "minimum over the window", _WIN_OPTS, "all"),
    _r("max", "window", "maximum over the window", _WIN_OPTS, "all"),
    _r("std", "window", "standard deviation over the window", _WIN_OPTS, "all"),
    _r("last", "last", "last sample of the column", {"column"}),
    _r("limit_cycle", "limit", "1 if a sustained oscillation (has_limit_cycle) is found in the window, else 0",
       _WIN_OPTS | {"rel_amplitude"}, "steady"),
    _r("limit_cycle_amplitude", "limit", "sine-equivalent amplitude of the oscillation in the window",
       _WIN_OPTS | {"rel_amplitude"}, "steady"),
    _r("limit_cycle_frequency", "limit", "oscillation frequency in the window [Hz]", _WIN_OPTS | {"rel_amplitude"}, "steady"),
    _r("flow_efficiency", "flow_efficiency", "Eq 2.3: mean motor flow / mean pump flow over the window",
       {"window", "t_step"}, "whole"),
    _r("relative_efficiency", "relative_efficiency",
       "Section 5.2.2: mean of speed(run) / speed(reference run) over the window; the reference is the same "
       "run with `reference` overrides (default bypass.enabled = false), same seed",
       _WIN_OPTS | {"reference", "method"}, "whole"),
    _r("volume", "volume", "integrated volume over the run [m^3]: which = pump, motor, bypass, leak, relief, cavitation",
       {"which"}),
]}

NAMED_WINDOWS = {
    "transient": (("step", 0.0), ("step", 0.2)),
    "steady": (("step", 0.2), ("end", 0.0)),
    "whole": (("step", 0.0), ("end", 0.0)),
    "post": (("step", 0.0), ("end", 0.0)),
    "pre": (("start", 0.0), ("step", 0.0)),
    "all": (("start", 0.0), ("end", 0.0)),
}
VOLUMES = ("pump", "motor", "bypass", "leak", "relief", "cavitation")
RESERVED = {"run_index", "run_id", "status", "error", "warning"}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def column_unit(column: str) -> str:
    for suffix, unit in (("_rad_s", "rad/s"), ("_deg", "deg"), ("_Pa", "Pa"), ("_m3_s", "m^3/s"), ("_A", "A"),
                         ("_V", "V"), ("_rad", "rad"), ("_s", "s")):
        if column.endswith(suffix):
            return unit
    return ""


@dataclass(frozen=True)
class MetricSpec:
    """One validated metric of a sweep (see the module docstring)."""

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
    reference: tuple = ()                       # ((key, worker value), ...)
    reference_written: tuple = field(default=(), compare=False)

    def fingerprint(self) -> dict:
        d = asdict(self)
        d.pop("reference_written")
        return d


def _time(where: str, label: str, x: Any) -> tuple[str, float]:
    if isinstance(x, bool):
        raise SweepError(where, label, f"cannot read time {x!r}", "a time such as \"2.2 s\", \"step+0.2 s\" or \"end\"")
    if isinstance(x, (int, float)):
        return ("abs", float(x))
    if not isinstance(x, str):
        raise SweepError(where, label, f"cannot read time {x!r}", "a time such as \"2.2 s\", \"step+0.2 s\" or \"end\"")
    s = x.strip()
    for anchor in ("start", "step", "end"):
        if s.startswith(anchor):
            rest = s[len(anchor):].strip()
            if not rest:
                return (anchor, 0.0)
            if rest[0] not in "+-":
                break
            try:
                off = to_si(rest[1:].strip(), "s")
            except UnitError as exc:
                raise SweepError(where, label, f"time {x!r}: {exc}", "an offset in time units, e.g. \"step+0.2 s\"") from None
            return (anchor, off if rest[0] == "+" else -off)
    try:
        return ("abs", to_si(s, "s"))
    except UnitError as exc:
        raise SweepError(where, label, f"time {x!r}: {exc}", "a time such as \"2.2 s\", \"step+0.2 s\" or \"end\"") from None


def _window(where: str, label: str, w: Any) -> tuple:
    if isinstance(w, str):
        if w not in NAMED_WINDOWS:
            raise SweepError(where, label, f"unknown window {w!r}", "one of " + ", ".join(NAMED_WINDOWS) +
                             ", or [t0, t1] with times like \"2.2 s\", \"step+0.2 s\", \"end\"")
        return NAMED_WINDOWS[w]
    if not isinstance(w, (list, tuple)) or len(w) != 2:
        raise SweepError(where, label, f"cannot read window {w!r}", "a name (" + ", ".join(NAMED_WINDOWS) + ") or two times [t0, t1]")
    return (_time(where, label, w[0]), _time(where, label, w[1]))


def _level(where: str, label: str, x: Any, column: str | None) -> Any:
    if x in ("measured", "command"):
        return x
    unit = column_unit(column or "")
    try:
        return to_si(x, unit or "dimensionless")
    except UnitError as exc:
        raise SweepError(where, label, f"{exc}", f"'measured', 'command' or a quantity in {unit or 'the column unit'}") from None


def parse_metric(where: str, name: str, raw: Any, reference_parser: Callable[[str, Any], tuple]) -> MetricSpec:
    """Validate one entry of ``[metrics]`` (``name = "recipe"`` or ``name = {recipe = ..., ...}``)."""
    label = f"metrics.{name}"
    if not _NAME.match(name) or name in RESERVED:
        raise SweepError(where, label, "invalid metric name", "a plain identifier (letters, digits, _) other than "
                         + ", ".join(sorted(RESERVED)))
    if isinstance(raw, str):
        raw = {"recipe": raw}
    if not isinstance(raw, Mapping):
        raise SweepError(where, label, f"cannot read {raw!r}", "a recipe name or a table {recipe = ..., column = ..., window = ...}")
    opts = dict(raw)
    recipe = opts.pop("recipe", name)
    if recipe not in RECIPES:
        import difflib

        close = difflib.get_close_matches(str(recipe), RECIPES, n=3, cutoff=0.6)
        raise SweepError(where, label, f"unknown metric recipe {recipe!r}",
                         ("did you mean " + " or ".join(map(repr, close)) + "? " if close else "") + "recipes: " + ", ".join(RECIPES))
    rc = RECIPES[recipe]
    bad = sorted(set(opts) - rc.options)
    if bad:
        raise SweepError(where, f"{label}.{bad[0]}", f"option not used by recipe {recipe!r}",
                         "options: " + (", ".join(sorted(rc.options)) or "none"))
    kw: dict[str, Any] = {}
    col = opts.get("column", rc.column)
    if col is not None:
        if col not in COLUMNS:
            raise SweepError(where, f"{label}.column", f"unknown column {col!r}", "one of " + ", ".join(COLUMNS))
        kw["column"] = col
    if "window" in rc.options:
        kw["window"] = _window(where, f"{label}.window", opts.get("window", rc.window))
    if "t_step" in opts:
        anchor, ts = _time(where, f"{label}.t_step", opts["t_step"])
        if anchor != "abs":
            raise SweepError(where, f"{label}.t_step", f"cannot read {opts['t_step']!r}", "a time such as \"2 s\"")
        kw["t_step"] = ts
    for lv in ("final", "initial"):
        if lv in opts:
            kw[lv] = _level(where, f"{label}.{lv}", opts[lv], col)
    if "band" in opts:
        b = opts["band"]
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not 0 < b < 1:
            raise SweepError(where, f"{label}.band", f"band {b!r} is invalid", "a fraction 0 < band < 1, e.g. 0.02")
        kw["band"] = float(b)
    if "rel_amplitude" in opts:
        b = opts["rel_amplitude"]
        if isinstance(b, bool) or not isinstance(b, (int, float)) or not b > 0:
            raise SweepError(where, f"{label}.rel_amplitude", f"{b!r} is invalid", "a positive fraction, e.g. 0.05")
        kw["rel_amplitude"] = float(b)
    if "method" in opts:
        if opts["method"] not in ("pointwise", "ratio_of_means"):
            raise SweepError(where, f"{label}.method", f"unknown method {opts['method']!r}", "'pointwise' or 'ratio_of_means'")
        kw["method"] = opts["method"]
    if "which" in opts or rc.family == "volume":
        w = opts.get("which", "bypass")
        if w not in VOLUMES:
            raise SweepError(where, f"{label}.which", f"unknown volume {w!r}", "one of " + ", ".join(VOLUMES))
        kw["which"] = w
    if rc.family == "relative_efficiency":
        ref, ref_w = reference_parser(f"{label}.reference", opts.get("reference", {"bypass.enabled": False}))
        if not ref:
            raise SweepError(where, f"{label}.reference", "empty reference", 'overrides that make the reference run, e.g. {"bypass.enabled" = false}')
        kw["reference"], kw["reference_written"] = ref, ref_w
    return MetricSpec(name=name, recipe=recipe, **kw)


def default_metrics(circuit: str, command_kind: str) -> dict[str, Any]:
    """The metrics used when a sweep file has no ``[metrics]``."""
    if circuit == "full" and command_kind == "speed":
        return {"rise_time": "rise_time", "percent_overshoot": "percent_overshoot", "settling_time": "settling_time",
                "steady_speed": "steady_speed", "ripple_rms": {"recipe": "ripple_rms", "column": "motor_speed_rad_s"},
                "limit_cycle": "limit_cycle"}
    return {"rise_time": "rise_time", "percent_overshoot": "percent_overshoot",
            "undershoot_percent": "undershoot_percent", "settling_time": "settling_time"}


def metrics_fingerprint(specs: tuple[MetricSpec, ...]) -> str:
    return json.dumps([m.fingerprint() for m in specs], sort_keys=True, default=repr)


# --------------------------------------------------------------------- evaluation (in workers)
def commanded_column(sc) -> str | None:
    if sc.circuit == "full":
        return "motor_speed_rad_s" if sc.command_kind == "speed" else "swash_deg"
    return {"pump-relief": "swash_deg", "valve-bench": "bypass_flow_m3_s"}.get(sc.circuit)


def default_column(sc) -> str:
    return commanded_column(sc) or "motor_speed_rad_s"


def step_time(sc, m: MetricSpec) -> tuple[float, int]:
    """(time of the step, index of the new command value)."""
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


class Evaluator:
    """Compute a run's metrics; ``reference(overrides) -> Result`` supplies paired runs."""

    def __init__(self, specs: tuple[MetricSpec, ...], reference: Callable[[tuple], Any] | None = None):
        self.specs = specs
        self.reference = reference

    def __call__(self, result, sc) -> tuple[dict[str, float], list[str]]:
        from .. import analysis as A

        out: dict[str, float] = {}
        notes: list[str] = []
        cache: dict[tuple, Any] = {}
        t = result.t
        for m in self.specs:
            try:
                out[m.name] = float(self._one(A, m, result, sc, t, cache))
            except Exception as exc:  # noqa: BLE001 - a metric that cannot be computed is NaN plus a note
                out[m.name] = math.nan
                notes.append(f"{m.name}: {exc}")
        return out, notes

    def _window(self, m, t, sc):
        ts = step_time(sc, m)[0] if _needs_step(m) else None
        return _resolve(m.window[0], t, ts), _resolve(m.window[1], t, ts)

    def _one(self, A, m: MetricSpec, r, sc, t, cache):
        rc = RECIPES[m.recipe]
        col = m.column or default_column(sc)
        if rc.family == "step":
            ts, k = step_time(sc, m)
            levels = []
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
            key = ("step", col, ts, levels[0], levels[1], m.band)
            if key not in cache:
                cache[key] = A.step_metrics(t, r[col], ts, final=levels[0], initial=levels[1], band=m.band)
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
            return {"mean": np.mean, "min": np.min, "max": np.max, "std": np.std}[m.recipe](x)
        if rc.family == "limit":
            key = ("lc", col, t0, t1, m.rel_amplitude)
            if key not in cache:
                cache[key] = A.has_limit_cycle(t, r[col], t0, t1, rel_amplitude=m.rel_amplitude)
            lc = cache[key]
            if m.recipe == "limit_cycle":
                return 1.0 if lc.flag else 0.0
            return lc.amplitude if m.recipe == "limit_cycle_amplitude" else lc.frequency
        if rc.family == "flow_efficiency":
            return A.relative_efficiency_flow(t, r["motor_flow_m3_s"], r["pump_flow_m3_s"], t0, t1)
        if rc.family == "relative_efficiency":
            if self.reference is None:
                raise ValueError("no reference runner")
            ref = self.reference(m.reference)
            if ref.t.shape != t.shape or not np.array_equal(ref.t, t):
                raise ValueError("the reference run has other sample times")
            f = A.relative_efficiency_pointwise if m.method == "pointwise" else A.relative_efficiency_ratio_of_means
            return f(t, r[col], ref[col], t0, t1)
        raise AssertionError(rc.family)
