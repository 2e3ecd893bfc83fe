"""A sweep file's ``[metrics]``: each entry a metric of the one registry
(:mod:`hydrorig.analysis.registry`: name, unit, Section 2.5 definition, options) applied to a
named result column over a named window, one float per run.  This module validates the
entries (units, keys, windows) into :class:`~hydrorig.analysis.registry.MetricSpec`; the
registry measures them.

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

import difflib
import re
from collections.abc import Callable, Mapping
from typing import Any

from ..analysis import registry as _registry
from ..analysis.registry import (
    ALIASES,
    METRICS,
    NAMED_WINDOWS,
    STEP_FIELDS,
    VOLUMES,
    Evaluator,
    Metric,
    MetricSpec,
    column_unit,
    commanded_column,
    default_column,
    metrics_fingerprint,
    step_time,
)
from ..engine.result import COLUMNS
from ..units import UnitError, to_si
from .errors import SweepError

__all__ = [
    "RECIPES",
    "Recipe",
    "MetricSpec",
    "parse_metric",
    "default_metrics",
    "metrics_fingerprint",
    "column_unit",
    "NAMED_WINDOWS",
    "VOLUMES",
    "STEP_FIELDS",
    "ALIASES",
    "Evaluator",
    "commanded_column",
    "default_column",
    "step_time",
    "RESERVED",
]

# the recipes of a sweep file are the registry's metrics (hydrorig.analysis.registry)
RECIPES = METRICS
Recipe = Metric
_resolve = _registry._resolve

RESERVED = {"run_index", "run_id", "status", "error", "warning"}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")


def _time(where: str, label: str, x: Any) -> tuple[str, float]:
    if isinstance(x, bool):
        raise SweepError(where, label, f"cannot read time {x!r}", 'a time such as "2.2 s", "step+0.2 s" or "end"')
    if isinstance(x, (int, float)):
        return ("abs", float(x))
    if not isinstance(x, str):
        raise SweepError(where, label, f"cannot read time {x!r}", 'a time such as "2.2 s", "step+0.2 s" or "end"')
    s = x.strip()
    for anchor in ("start", "step", "end"):
        if s.startswith(anchor):
            rest = s[len(anchor) :].strip()
            if not rest:
                return (anchor, 0.0)
            if rest[0] not in "+-":
                break
            try:
                off = to_si(rest[1:].strip(), "s")
            except UnitError as exc:
                raise SweepError(
                    where, label, f"time {x!r}: {exc}", 'an offset in time units, e.g. "step+0.2 s"'
                ) from None
            return (anchor, off if rest[0] == "+" else -off)
    try:
        return ("abs", to_si(s, "s"))
    except UnitError as exc:
        raise SweepError(where, label, f"time {x!r}: {exc}", 'a time such as "2.2 s", "step+0.2 s" or "end"') from None


def _window(where: str, label: str, w: Any) -> tuple:
    if isinstance(w, str):
        if w not in NAMED_WINDOWS:
            raise SweepError(
                where,
                label,
                f"unknown window {w!r}",
                "one of " + ", ".join(NAMED_WINDOWS) + ', or [t0, t1] with times like "2.2 s", "step+0.2 s", "end"',
            )
        return NAMED_WINDOWS[w]
    if not isinstance(w, (list, tuple)) or len(w) != 2:
        raise SweepError(
            where, label, f"cannot read window {w!r}", "a name (" + ", ".join(NAMED_WINDOWS) + ") or two times [t0, t1]"
        )
    return (_time(where, label, w[0]), _time(where, label, w[1]))


def _level(where: str, label: str, x: Any, column: str | None) -> Any:
    if x in ("measured", "command"):
        return x
    unit = column_unit(column or "")
    try:
        return to_si(x, unit or "dimensionless")
    except UnitError as exc:
        raise SweepError(
            where, label, f"{exc}", f"'measured', 'command' or a quantity in {unit or 'the column unit'}"
        ) from None


def parse_metric(where: str, name: str, raw: Any, reference_parser: Callable[[str, Any], tuple]) -> MetricSpec:
    """Validate one entry of ``[metrics]`` (``name = "recipe"`` or ``name = {recipe = ..., ...}``)."""
    label = f"metrics.{name}"
    if not _NAME.match(name) or name in RESERVED:
        raise SweepError(
            where,
            label,
            "invalid metric name",
            "a plain identifier (letters, digits, _) other than " + ", ".join(sorted(RESERVED)),
        )
    if isinstance(raw, str):
        raw = {"recipe": raw}
    if not isinstance(raw, Mapping):
        raise SweepError(
            where, label, f"cannot read {raw!r}", "a recipe name or a table {recipe = ..., column = ..., window = ...}"
        )
    opts = dict(raw)
    recipe = opts.pop("recipe", name)
    if recipe not in RECIPES:
        close = difflib.get_close_matches(str(recipe), RECIPES, n=3, cutoff=0.6)
        raise SweepError(
            where,
            label,
            f"unknown metric recipe {recipe!r}",
            ("did you mean " + " or ".join(map(repr, close)) + "? " if close else "")
            + "recipes: "
            + ", ".join(RECIPES),
        )
    rc = RECIPES[recipe]
    bad = sorted(set(opts) - rc.options)
    if bad:
        raise SweepError(
            where,
            f"{label}.{bad[0]}",
            f"option not used by recipe {recipe!r}",
            "options: " + (", ".join(sorted(rc.options)) or "none"),
        )
    kw: dict[str, Any] = {}
    col = opts.get("column", rc.column)
    if col is not None:
        if col not in COLUMNS:
            raise SweepError(where, f"{label}.column", f"unknown column {col!r}", "one of " + ", ".join(COLUMNS))
        kw["column"] = col
    if "window" in rc.options:
        kw["window"] = _window(where, f"{label}.window", opts.get("window", rc.window))
    if "final_window" in opts:
        w = _window(where, f"{label}.final_window", opts["final_window"])
        if any(a != "abs" for a, _ in w):
            raise SweepError(
                where,
                f"{label}.final_window",
                f"cannot read {opts['final_window']!r}",
                'two times such as ["3 s", "4 s"]',
            )
        kw["final_window"] = (w[0][1], w[1][1])
    if "t_step" in opts:
        anchor, ts = _time(where, f"{label}.t_step", opts["t_step"])
        if anchor != "abs":
            raise SweepError(where, f"{label}.t_step", f"cannot read {opts['t_step']!r}", 'a time such as "2 s"')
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
            raise SweepError(
                where, f"{label}.method", f"unknown method {opts['method']!r}", "'pointwise' or 'ratio_of_means'"
            )
        kw["method"] = opts["method"]
    if "which" in opts or rc.family == "volume":
        w = opts.get("which", "bypass")
        if w not in VOLUMES:
            raise SweepError(where, f"{label}.which", f"unknown volume {w!r}", "one of " + ", ".join(VOLUMES))
        kw["which"] = w
    if rc.family == "relative_efficiency":
        ref, ref_w = reference_parser(f"{label}.reference", opts.get("reference", {"bypass.enabled": False}))
        if not ref:
            raise SweepError(
                where,
                f"{label}.reference",
                "empty reference",
                'overrides that make the reference run, e.g. {"bypass.enabled" = false}',
            )
        kw["reference"], kw["reference_written"] = ref, ref_w
    return MetricSpec(name=name, recipe=recipe, **kw)


def default_metrics(circuit: str, command_kind: str) -> dict[str, Any]:
    """The metrics used when a sweep file has no ``[metrics]``."""
    if circuit == "full" and command_kind == "speed":
        return {
            "rise_time": "rise_time",
            "percent_overshoot": "percent_overshoot",
            "settling_time": "settling_time",
            "steady_speed": "steady_speed",
            "ripple_rms": {"recipe": "ripple_rms", "column": "motor_speed_rad_s"},
            "limit_cycle": "limit_cycle",
        }
    return {
        "rise_time": "rise_time",
        "percent_overshoot": "percent_overshoot",
        "undershoot_percent": "undershoot_percent",
        "settling_time": "settling_time",
    }
