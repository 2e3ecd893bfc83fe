"""The dashboard's rig, without the page: the form's fields, how they become a scenario and a
parameter set, one run with its analysis, and the data the page draws.

Every run is a shipped scenario plus dotted-key overrides, built by the same loader as
``hydrorig simulate SCENARIO --set KEY=VALUE`` (:func:`hydrorig.load_scenario`), so that a bad
value gives the same error text as ``--set`` and an exported scenario file re-runs to the
same numbers.  Nothing here imports the web library.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time
import tomllib
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

import hydrorig as hr

from ..analysis import (
    efficiency_windows,
    one_sided_view,
    psd_e3,
    relative_efficiency_flow,
    relative_efficiency_pointwise,
    relative_efficiency_ratio_of_means,
)
from ..analysis.summary import summarize
from ..circuit import shipped_circuits
from ..scenarios.loader import BYPASS_KINDS as _BK
from ..schema import parse_assignments
from ..units import to_si
from .schematic import schematic_svg

#: the shipped circuits (circuit/data/*.toml)
CIRCUITS: tuple[str, ...] = tuple(shipped_circuits())

#: the bench circuits take their own commands; every other circuit is of the full circuit's family
BENCH = ("pump-relief", "valve-bench", "motor-needle")
BYPASS_KINDS: tuple[str, ...] = tuple(_BK)
COMMAND_KINDS = ("default", "speed", "source-speed", "angle", "fixed-angle")

#: the scenarios the page offers: label, the shipped scenario it overrides, its command form
TEMPLATES: dict[str, tuple[str, str, str]] = {
    "standard-step": ("standard step (Section 5.1.3)", "standard-step", "step"),
    "pump-step": ("pump step (Section 3.3.3)", "pump-step", "step"),
    "sine-disturbance": ("sine disturbance (Section 4.3.2)", "standard-step", "sine"),
    "profile": ("command profile (time, value points)", "standard-step", "profile"),
}

#: the schedule coefficients of Eqs 3.2-3.4 and the bypass controller's gains (parameter keys)
SCHEDULE_KEYS = (
    "swash_controller.kp_a",
    "swash_controller.kp_b",
    "swash_controller.ki_a",
    "swash_controller.ki_b",
    "swash_controller.kd_c2",
    "swash_controller.kd_c1",
    "swash_controller.kd_c0",
)
BYPASS_GAIN_KEYS = ("bypass_controller.kp", "bypass_controller.ki", "bypass_controller.kd")
PARAM_FIELDS = {
    k.replace("swash_controller.", "").replace("bypass_controller.", "bypass_"): k
    for k in SCHEDULE_KEYS + BYPASS_GAIN_KEYS
}

#: what the pressure slider sets, by circuit: (key, label)
PRESSURE = {
    "pump-relief": ("bench.relief_setting", "relief setting [MPa]"),
    "valve-bench": ("bench.relief_setting", "supply relief setting [MPa]"),
    "motor-needle": ("bench.supply_pressure", "supply pressure [MPa]"),
}
PRESSURE_FULL = ("load.backpressure", "backpressure, RV2 [MPa]")

#: the signal measured by Section 2.5 and shown in the PSD, by circuit: column, label, unit, scale
PRIMARY = {
    "pump-relief": ("swash_deg", "swashplate angle", "deg", 1.0),
    "valve-bench": ("bypass_flow_m3_s", "valve flow", "l/min", 6e4),
}
PRIMARY_FULL = ("motor_speed_rad_s", "motor speed", "rad/s", 1.0)

#: the time plots: id, y label, series (column, scale, legend)
PLOTS: tuple[tuple[str, str, tuple[tuple[str, float, str], ...]], ...] = (
    ("speed", "speed [rad/s]", (("motor_speed_rad_s", 1.0, "motor speed"), ("speed_cmd_rad_s", 1.0, "command"))),
    ("angle", "swashplate [deg]", (("swash_deg", 1.0, "angle"), ("swash_cmd_deg", 1.0, "command"))),
    ("pressure", "pressure [MPa]", (("pump_pressure_Pa", 1e-6, "pump pressure"),)),
    (
        "flow",
        "flow [l/min]",
        (
            ("pump_flow_m3_s", 6e4, "pump"),
            ("motor_flow_m3_s", 6e4, "motor"),
            ("bypass_flow_m3_s", 6e4, "bypass"),
            ("relief_flow_m3_s", 6e4, "relief RV1"),
            ("leak_flow_m3_s", 6e4, "leakage"),
        ),
    ),
    (
        "electric",
        "current [A] / command [V]",
        (("dc_current_A", 1.0, "DC current [A]"), ("valve_cmd", 1.0, "valve command [V]")),
    ),
)
SERIES = tuple(s for _, _, ss in PLOTS for s in ss)

#: points per series sent to the page for the whole record (min-max buckets: two per bucket)
BUCKETS = 300


class FieldError(ValueError):
    """Bad input in one field of the page: ``field`` (its id) and the message shown beside it."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field, self.message = field, message


def family(circuit: str) -> str:
    return circuit if circuit in BENCH else "full"


# --------------------------------------------------------------------------- the form
def _scenario_file(name: str) -> Path:
    return Path(str(resources.files("hydrorig.scenarios") / "data" / f"{name}.toml"))


def _flat(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in d.items():
        if isinstance(v, Mapping) and "value" not in v:
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v["value"] if isinstance(v, Mapping) else v
    return out


def scenario_raw(name: str) -> dict[str, Any]:
    """The dotted keys of a shipped scenario file, as written."""
    with open(_scenario_file(name), "rb") as fh:
        return _flat(tomllib.load(fh))


_BASE: dict[tuple[str, float], dict[str, Any]] = {}


def _mpa(text: Any, default: float) -> float:
    try:
        return float(to_si(text, "Pa")) / 1e6 if isinstance(text, str) else float(text) / 1e6
    except Exception:
        return default


def circuit_defaults(circuit: str) -> dict[str, Any]:
    """The command fields that fit a circuit (set when the circuit changes family)."""
    fam = family(circuit)
    if fam == "pump-relief":
        raw = scenario_raw("pump-step")
        ts, vs = raw["command.times"], raw["command.values"]
        return {
            "cmd_from": vs[0],
            "cmd_to": vs[1],
            "cmd_at": ts[1],
            "cmd_base": vs[1],
            "duration": raw["scenario.duration"],
            "points": "0 s, 2 deg\n0.3 s, 2 deg\n0.5 s, 14 deg\n0.8 s, 8 deg",
            "pressure": _mpa(raw["bench.relief_setting"], 6.9),
            "sine_amplitude": "2 deg",
            "sine_frequency": "5 Hz",
            "sine_start": "0.2 s",
        }
    if fam == "valve-bench":
        return {
            "cmd_from": "0 l/min",
            "cmd_to": "15.1 l/min",
            "cmd_at": "0.1 s",
            "cmd_base": "10 l/min",
            "duration": "0.6 s",
            "points": "0 s, 0 l/min\n0.1 s, 0 l/min\n0.3 s, 15 l/min\n0.5 s, 5 l/min",
            "pressure": 6.9,
            "sine_amplitude": "3 l/min",
            "sine_frequency": "5 Hz",
            "sine_start": "0.1 s",
        }
    if fam == "motor-needle":
        return {
            "cmd_from": "0",
            "cmd_to": "0.05",
            "cmd_at": "0.1 s",
            "cmd_base": "0.05",
            "duration": "1 s",
            "points": "0 s, 0\n0.1 s, 0\n0.5 s, 0.05\n0.9 s, 0.02",
            "pressure": 13.8,
            "sine_amplitude": "0.01",
            "sine_frequency": "5 Hz",
            "sine_start": "0.2 s",
        }
    raw = scenario_raw("standard-step")
    ts, vs = raw["command.times"], raw["command.values"]
    return {
        "cmd_from": vs[0],
        "cmd_to": vs[1],
        "cmd_at": ts[1],
        "cmd_base": "102 rad/s",
        "duration": raw["scenario.duration"],
        "points": "0 s, 40 rad/s\n1 s, 60 rad/s\n1.5 s, 100 rad/s\n2.5 s, 100 rad/s\n3 s, 60 rad/s",
        "pressure": _mpa(raw["load.backpressure"], 5.18),
        "sine_amplitude": "-10 rad/s",
        "sine_frequency": "5 Hz",
        "sine_start": "0 s",
    }


#: keys a bench needs to do anything (the valve bench's flow loop; a plain PI that holds the command)
CIRCUIT_EXTRA = {"valve-bench": {"bench.flow_kp": "2e4 V/(m^3/s)", "bench.flow_ki": "1e6 V/m^3"}}


def base_defaults(base: str) -> dict[str, Any]:
    """The switch and solver fields as the shipped scenario ``base`` has them (its file, else
    the loader's defaults)."""
    key = (base, _scenario_file(base).stat().st_mtime)
    if key not in _BASE:
        sc = hr.load_scenario(base)
        _BASE[key] = {
            "flywheel": bool(sc.flywheel),
            "ripple": bool(sc.ripple),
            "seed": int(sc.seed),
            "bypass": bool(sc.bypass),
            "bypass_controller": sc.bypass_controller,
            "bypass_setpoint": f"{sc.bypass_setpoint:g} rad/s",
            "substeps": int(sc.substeps),
            "control_rate": f"{sc.control_rate:g} Hz",
        }
    return dict(_BASE[key])


def template_form(template: str, params: hr.ParameterSet | None = None) -> dict[str, Any]:
    """The form's values for one of :data:`TEMPLATES` (commands, load, switches, solver)."""
    _, base, _ = TEMPLATES[template]
    raw = scenario_raw(base)
    circuit = raw.get("scenario.circuit", "full")
    f: dict[str, Any] = {"scenario": template, "circuit": circuit, "cmd_kind": "default", "interpolation": "step"}
    f.update(circuit_defaults(circuit))
    f.update(base_defaults(base))
    if (
        template == "sine-disturbance"
    ):  # Section 4.3.2: the pump as a flow source, 4 MPa (docs/conventions.md, bypass input)
        f.update({"cmd_kind": "source-speed", "pressure": 4.0, "duration": "1 s", "bypass": True})
    if template == "profile":
        f.update({"interpolation": "linear"})
    return f


def param_form(pset: hr.ParameterSet) -> dict[str, str]:
    """The schedule and bypass-gain fields as the set has them (in their display units)."""
    return {fid: pset.display(key) for fid, key in PARAM_FIELDS.items()}


def _points(text: str) -> tuple[list[str], list[str]]:
    times, values = [], []
    for n, line in enumerate(str(text).replace(";", "\n").splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        parts = [p.strip() for p in line.split(",")]
        if len(parts) != 2 or not all(parts):
            raise FieldError("points", f"line {n} ({line!r}): expected TIME, VALUE, e.g. '1.5 s, 100 rad/s'")
        times.append(parts[0])
        values.append(parts[1])
    if not times:
        raise FieldError("points", "no points: one TIME, VALUE per line, e.g. '0 s, 40 rad/s'")
    return times, values


def parse_overrides(text: str) -> dict[str, str]:
    """``KEY=VALUE`` lines (the ``--set`` syntax and its error text) -> dict."""
    items = [ln.strip() for ln in str(text or "").splitlines() if ln.strip() and not ln.strip().startswith("#")]
    try:
        return parse_assignments(items)
    except ValueError as exc:  # the --set message
        raise FieldError("overrides", str(exc)) from None


@dataclass
class Built:
    """A form turned into a run: the scenario, the set it derives from and the overrides."""

    scenario: hr.Scenario
    base_ref: str  # the set's name or its file's absolute path
    base_file: str  # the shipped scenario the overrides apply to
    overrides: dict[str, Any]  # scenario and parameter keys, as the loader reads them
    form: dict[str, Any]


class Sets:
    """Loaded parameter sets, by name or file (a file is reloaded when it changes)."""

    def __init__(self) -> None:
        self._cache: dict[tuple[str, float], hr.ParameterSet] = {}

    def ref(self, form: Mapping[str, Any]) -> str:
        if form.get("params") == "file":
            text = str(form.get("params_file") or "").strip()
            if not text:
                raise FieldError("params_file", "type the path of a parameter-set TOML file")
            return str(Path(text).expanduser().resolve())
        return str(form.get("params") or "thesis-calibrated")

    def load(self, ref: str, field_id: str = "params") -> hr.ParameterSet:
        p = Path(ref)
        key = (ref, p.stat().st_mtime if p.is_file() else 0.0)
        if key not in self._cache:
            try:
                self._cache[key] = hr.load_params(ref)
            except hr.ParameterError as exc:
                raise FieldError(field_id, str(exc)) from None
        return self._cache[key]


def compose(form: Mapping[str, Any], pset: hr.ParameterSet) -> tuple[str, dict[str, Any], dict[str, str]]:
    """The shipped scenario, the overrides and which field each override came from."""
    template = form.get("scenario", "standard-step")
    if template not in TEMPLATES:
        raise FieldError("scenario", f"unknown scenario {template!r} (allowed: {', '.join(TEMPLATES)})")
    _, base, kind = TEMPLATES[template]
    circuit = form.get("circuit", "full")
    ov: dict[str, Any] = {}
    src: dict[str, str] = {}

    def put(key: str, value: Any, fid: str) -> None:
        ov[key] = value
        src[key] = fid

    put("scenario.name", f"dashboard-{template}", "scenario")
    put("scenario.description", f"hydrorig dashboard: {TEMPLATES[template][0]}", "scenario")
    put("scenario.circuit", circuit, "circuit")
    put("scenario.duration", str(form.get("duration", "4 s")).strip(), "duration")
    pkey = PRESSURE.get(circuit, PRESSURE_FULL)[0]
    put(pkey, f"{float(form.get('pressure', 0.0))!r} MPa", "pressure")
    for key, value in CIRCUIT_EXTRA.get(circuit, {}).items():
        put(key, value, "circuit")
    # the switches and the solver: only what differs from the shipped scenario (its own defaults stand)
    dflt = base_defaults(base)
    for key, fid in (
        ("load.flywheel", "flywheel"),
        ("ripple.enabled", "ripple"),
        ("bypass.enabled", "bypass"),
        ("bypass.controller", "bypass_controller"),
        ("bypass.setpoint", "bypass_setpoint"),
        ("scenario.seed", "seed"),
        ("solver.substeps", "substeps"),
        ("solver.control_rate", "control_rate"),
    ):
        v = form.get(fid, dflt[fid])
        v = v.strip() if isinstance(v, str) else v
        if v != dflt[fid]:
            put(key, v, fid)
    if circuit not in BENCH:
        put("command.kind", form.get("cmd_kind", "default"), "cmd_kind")
    if kind == "step":
        put("command.times", ["0 s", str(form.get("cmd_at", "")).strip()], "cmd_at")
        put("command.values", [str(form.get("cmd_from", "")).strip(), str(form.get("cmd_to", "")).strip()], "cmd_to")
        put("command.interpolation", "step", "scenario")
    elif kind == "sine":
        put("command.times", ["0 s"], "cmd_base")
        put("command.values", [str(form.get("cmd_base", "")).strip()], "cmd_base")
        put("command.interpolation", "step", "scenario")
        for k in ("sine_amplitude", "sine_frequency", "sine_start"):
            put(f"command.{k}", str(form.get(k, "")).strip(), k)
    else:
        ts, vs = _points(form.get("points", ""))
        put("command.times", ts, "points")
        put("command.values", vs, "points")
        put("command.interpolation", form.get("interpolation", "linear"), "interpolation")
    shown = param_form(pset)
    for fid, key in PARAM_FIELDS.items():
        text = str(form.get(fid, shown[fid])).strip()
        if text != shown[fid]:  # only what the user changed derives the set
            put(key, text, fid)
    for key, value in parse_overrides(form.get("overrides", "")).items():
        put(key, value, "overrides")
    return base, ov, src


def _field_of(exc: hr.ParameterError, ov: Mapping[str, Any], src: Mapping[str, str]) -> str:
    key = getattr(exc, "key", "")
    fid = src.get(key)
    if fid is None:  # a key no field sets (a file's, or one a consistency check names)
        return "overrides" if "overrides" in src.values() else "scenario"
    if key == "command.values" and fid == "cmd_to":
        first = ov[key][0] if ov.get(key) else None
        if first is not None and repr(first) in str(exc):
            return "cmd_from"
    return fid


def build(form: Mapping[str, Any], sets: Sets) -> Built:
    """The form as a scenario on its parameter set; a :class:`FieldError` names the bad field."""
    ref = sets.ref(form)
    pset = sets.load(ref, "params_file" if form.get("params") == "file" else "params")
    base, ov, src = compose(form, pset)
    try:
        sc = hr.load_scenario(base, overrides=ov, params=pset)
    except hr.ParameterError as exc:
        raise FieldError(_field_of(exc, ov, src), str(exc)) from None
    return Built(sc, ref, base, ov, dict(form))


# --------------------------------------------------------------------------- one run
@dataclass
class Run:
    """One run and what the page shows of it (display units: MPa, l/min)."""

    built: Built
    result: hr.Result
    paired: bool  # the same run without the bypass ran (the relative efficiency)
    metrics: dict[str, float]
    psd: tuple[np.ndarray, np.ndarray]
    end: dict[str, float]
    series: dict[str, np.ndarray]  # display-unit columns of SERIES
    primary: tuple[str, str, str, float]
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def t(self) -> np.ndarray:
        return self.result.t


def step_time(sc: hr.Scenario) -> float | None:
    """The first time the command changes (the step of Section 2.5), if it does inside the run."""
    ts, vs = sc.command_times, sc.command_values
    for i in range(1, len(ts)):
        if vs[i] != vs[i - 1] and ts[i] < sc.duration:
            return float(ts[i])
    return None


def _safe(f, *a, **k) -> float:
    try:
        v = float(f(*a, **k))
    except (ValueError, ZeroDivisionError, FloatingPointError, IndexError):
        return math.nan
    return v


def analyse(built: Built, r: hr.Result, paired: hr.Result | None) -> tuple[dict[str, float], tuple, dict[str, float]]:
    """Section 2.5 metrics of the primary signal, the efficiencies, the PSD and end-of-run values."""
    sc = built.scenario
    col, _, _, scale = PRIMARY.get(sc.circuit, PRIMARY_FULL)
    t = r.t
    x = r[col] * scale
    ts = step_time(sc)
    m: dict[str, float] = {}
    try:
        s = summarize(t, x, ts if ts is not None else float(t[0]))
        m.update(
            steady=s.steady_value,
            ripple=s.rms_ripple,
            rise_time=s.rise_time,
            overshoot=s.overshoot,
            percent_overshoot=s.percent_overshoot,
            undershoot=s.undershoot_percent,
            settling_time=s.settling_time,
            peak=s.peak,
            initial=s.initial,
            t_step=s.t_step,
        )
    except ValueError:
        m.update(
            {
                k: math.nan
                for k in (
                    "steady",
                    "ripple",
                    "rise_time",
                    "overshoot",
                    "percent_overshoot",
                    "undershoot",
                    "settling_time",
                    "peak",
                    "initial",
                    "t_step",
                )
            }
        )
    t0 = ts if ts is not None else float(t[0])
    if family(sc.circuit) == "full":
        win = efficiency_windows(t0)
        for name, (a, b) in win.items():
            m[f"eta_flow_{name}"] = _safe(relative_efficiency_flow, t, r["motor_flow_m3_s"], r["pump_flow_m3_s"], a, b)
            if paired is not None:
                m[f"eta_rel_{name}"] = _safe(
                    relative_efficiency_pointwise, t, r["motor_speed_rad_s"], paired["motor_speed_rad_s"], a, b
                )
        if paired is not None:
            a, b = win["whole"]
            m["eta_rel_means"] = _safe(
                relative_efficiency_ratio_of_means, t, r["motor_speed_rad_s"], paired["motor_speed_rad_s"], a, b
            )
    # PSD (Eq E.3) of the primary signal: the steady part after the step (docs/conventions.md, psd)
    fs = float(sc.control_rate)
    seg = x[t >= t0 + 0.2] if ts is not None else x[t >= t[0] + 0.5 * (t[-1] - t[0])]
    if seg.size < 64:
        seg = x
    n = int(min(4096, seg.size))
    try:
        f, p = psd_e3(seg, fs=fs, n=n, db=True)
        f, p = one_sided_view(f, p)
        f, p = f[1:], np.where(np.isfinite(p[1:]), p[1:], np.nan)  # the mean is removed: no DC bin
    except ValueError:
        f, p = np.zeros(0), np.zeros(0)
    if f.size > 2 and np.isfinite(p).any():
        k = int(np.nanargmax(p))
        m["psd_peak_hz"], m["psd_peak_db"] = float(f[k]), float(p[k])
    else:
        m["psd_peak_hz"] = m["psd_peak_db"] = math.nan
    end = {c: float(r[c][-1]) for c in r.columns if c != "t_s"}
    end["bypass_flow_max_m3_s"] = float(np.max(r["bypass_flow_m3_s"]))
    end["valve_cmd_max"] = float(np.max(r["valve_cmd"]))
    return m, (f, p), end


def series_of(r: hr.Result) -> dict[str, np.ndarray]:
    """The plotted columns in display units (MPa, l/min)."""
    return {c: r[c] * s for c, s, _ in SERIES}


def run(form: Mapping[str, Any], sets: Sets) -> Run:
    """Build, simulate (with the no-bypass twin for the relative efficiency) and analyse."""
    t0 = time.perf_counter()
    built = build(form, sets)
    t1 = time.perf_counter()
    r = hr.simulate(built.scenario)
    paired = None
    if built.scenario.bypass and family(built.scenario.circuit) == "full":
        paired = hr.simulate(built.scenario.with_(bypass=False))
    t2 = time.perf_counter()
    metrics, psd, end = analyse(built, r, paired)
    series = series_of(r)
    t3 = time.perf_counter()
    return Run(
        built,
        r,
        paired is not None,
        metrics,
        psd,
        end,
        series,
        PRIMARY.get(built.scenario.circuit, PRIMARY_FULL),
        {"build_ms": 1e3 * (t1 - t0), "simulate_ms": 1e3 * (t2 - t1), "analyse_ms": 1e3 * (t3 - t2)},
    )


# --------------------------------------------------------------------------- what the page draws
def _buckets(y: np.ndarray, a: int, b: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """For the buckets of ``k`` samples in ``[a, b)``: the index of each bucket's extreme that
    comes first and of the one that comes second (the minimum and the maximum, in time order)."""
    n = b - a
    m = n // k
    firsts, seconds = [], []
    if m:
        seg = y[a : a + m * k].reshape(m, k)
        off = a + np.arange(m, dtype=np.int64) * k
        i1, i2 = off + np.argmin(seg, axis=1), off + np.argmax(seg, axis=1)
        firsts.append(np.minimum(i1, i2))
        seconds.append(np.maximum(i1, i2))
    if n - m * k:
        c = a + m * k
        seg = y[c:b]
        i1, i2 = c + int(np.argmin(seg)), c + int(np.argmax(seg))
        firsts.append(np.array([min(i1, i2)], dtype=np.int64))
        seconds.append(np.array([max(i1, i2)], dtype=np.int64))
    return np.concatenate(firsts), np.concatenate(seconds)


def _edges(t: np.ndarray, a: int, b: int, k: int) -> np.ndarray:
    """The time pair of each bucket of ``k`` samples in ``[a, b)``: its first and its last sample."""
    starts = np.arange(a, b, k, dtype=np.int64)
    ends = np.minimum(starts + k, b) - 1
    return np.stack([t[starts], t[ends]], axis=1).ravel()


def decimate(
    t: np.ndarray, ys: Mapping[str, np.ndarray], window: tuple[float, float] | None = None, buckets: int = BUCKETS
) -> dict[str, np.ndarray]:
    """Min-max decimation of every series onto one shared time column ``t``.

    The record is cut into ``buckets`` buckets; each bucket gives two points, at its first and
    its last sample time, with the series' minimum and maximum in the bucket in the order they
    occur (so every peak is drawn at its true value, at most one bucket off in time).  Where
    ``window`` (a zoom) is given, the samples in it and half a window either side get
    ``buckets`` buckets of their own, and every sample once they are fewer than ``2 buckets``:
    a zoom shows full resolution.  The first and the last sample are always kept."""
    n = t.size
    if n <= 2 * buckets:
        return {"t": t.copy(), **{c: np.asarray(y, dtype=float).copy() for c, y in ys.items()}}
    k_all = max(1, int(math.ceil(n / buckets)))
    spans: list[tuple[int, int, int]] = [(0, n, k_all)]
    if window is not None:
        w0, w1 = window
        half = 0.5 * (w1 - w0)
        a = max(0, min(n, int(np.searchsorted(t, w0 - half, side="left"))))
        b = max(0, min(n, int(np.searchsorted(t, w1 + half, side="right"))))
        if b > a:
            k_in = max(1, int(math.ceil((b - a) / buckets)))
            spans = [(0, a, k_all), (a, b, k_in), (b, n, k_all)]
    xs: list[np.ndarray] = []
    parts: dict[str, list[np.ndarray]] = {c: [] for c in ys}
    for a, b, k in spans:
        if b <= a:
            continue
        if k <= 2:  # every sample
            xs.append(t[a:b])
            for c, y in ys.items():
                parts[c].append(np.asarray(y)[a:b])
            continue
        xs.append(_edges(t, a, b, k))
        for c, y in ys.items():
            y = np.asarray(y)
            i1, i2 = _buckets(y, a, b, k)
            parts[c].append(np.stack([y[i1], y[i2]], axis=1).ravel())
    out = {"t": np.concatenate([[t[0]], *xs, [t[-1]]])}
    for c, y in ys.items():
        out[c] = np.concatenate([[y[0]], *parts[c], [y[-1]]]).astype(float)
    return out


def plot_source(run_: Run | None, window: tuple[float, float] | None = None) -> dict[str, np.ndarray]:
    """The data of all the time plots (one source, one time column), decimated."""
    if run_ is None:
        return {"t": np.zeros(0), **{c: np.zeros(0) for c, _, _ in SERIES}}
    return decimate(run_.t, {c: run_.series[c] for c, _, _ in SERIES}, window)


def y_ranges(runs: list[Run | None], window: tuple[float, float] | None) -> dict[str, tuple[float, float]]:
    """Each time plot's y range: its series over the visible window (all runs shown), padded 5 %."""
    out = {}
    for pid, _, ss in PLOTS:
        lo, hi = math.inf, -math.inf
        for r in runs:
            if r is None:
                continue
            m = slice(None) if window is None else (r.t >= window[0]) & (r.t <= window[1])
            for c, _, _ in ss:
                y = r.series[c][m]
                y = y[np.isfinite(y)]
                if y.size:
                    lo, hi = min(lo, float(y.min())), max(hi, float(y.max()))
        if not math.isfinite(lo):
            lo, hi = 0.0, 1.0
        pad = 0.05 * (hi - lo) if hi > lo else max(1e-3, 0.05 * abs(hi) or 1.0)
        out[pid] = (lo - pad, hi + pad)
    return out


def fmt(v: float, unit: str = "", digits: int = 4) -> str:
    if v is None or not np.isfinite(v):
        return "—"
    s = f"{v:.{digits}g}"
    return f"{s} {unit}".strip()


# --------------------------------------------------------------------------- the rig process
_SETS: Sets | None = None


def draw(r: Run, window: tuple[float, float] | None) -> dict[str, Any]:
    """What the page shows of a run: the decimated plot data, the schematic, the PSD."""
    sc = r.built.scenario
    pkey = PRESSURE.get(sc.circuit, PRESSURE_FULL)[0]
    pval = {
        "load.backpressure": sc.backpressure,
        "bench.relief_setting": sc.relief_setting,
        "bench.supply_pressure": sc.supply_pressure,
    }[pkey] / 1e6
    return {
        "plot": plot_source(r, window),
        "svg": schematic_svg(sc.circuit, r.end, bypass=sc.bypass, flywheel=sc.flywheel, pressure_value=pval),
        "psd": {"f": r.psd[0], "p": r.psd[1]},
    }


def compute(form: Mapping[str, Any], window: tuple[float, float] | None = None) -> tuple[str, Any]:
    """One run for the page, in the rig's own process: ``("ok", (run, drawn, window))``, or
    ``("field", (field, message))``, ``("simulation", message)``, ``("internal", message)``.

    The run comes back without its compiled circuit and without the plotted columns (the page
    recomputes them), so that it pickles small."""
    global _SETS
    if _SETS is None:
        _SETS = Sets()
    t0 = time.perf_counter()
    try:
        r = run(form, _SETS)
    except FieldError as exc:
        return "field", (exc.field, exc.message)
    except hr.SimulationError as exc:
        return "simulation", str(exc)
    except Exception as exc:  # the server stays up whatever goes wrong in one run
        return "internal", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=4)}"
    if window is not None and not (r.t[0] <= window[0] < r.t[-1]):
        window = None
    prepared = draw(r, window)
    r.result = dataclasses.replace(r.result, circuit=None)
    r.series = {}
    r.timings["compute_ms"] = 1e3 * (time.perf_counter() - t0)
    return "ok", (r, prepared, window)


def follow_parent(parent: int) -> None:
    """In the rig's process: end it when the server that started it is gone (however it ended)."""

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=watch, name="hydrorig-rig-follows-server", daemon=True).start()


def warm_up() -> bool:
    """Compile the kernels a first page needs (the standard step with and without the bypass,
    the pump step) in the rig's process."""
    for tmpl, extra in (("standard-step", {}), ("standard-step", {"bypass": False}), ("pump-step", {})):
        form = template_form(tmpl)
        form.update(extra)
        compute(form)
    return True
