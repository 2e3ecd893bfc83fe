"""Scenarios as TOML data: circuit, parameter set, load, command profile, bypass, solver.

A scenario file reads like the test sheet of the rig::

    [scenario]
    name = "standard-step"
    params = "thesis-calibrated"   # a shipped set or a TOML file (default: thesis-calibrated;
                                   # "thesis" is Appendix C literally)
    circuit = "full"           # full | pump-relief | valve-bench | motor-needle
    duration = "4 s"
    [load]
    backpressure = "5.18 MPa"
    [command]                  # speed (full), angle (pump-relief), valve flow (valve-bench),
    times = ["0 s", "2 s"]     # needle opening 0-1 (motor-needle)
    values = ["40 rad/s", "100 rad/s"]
    [bypass]
    enabled = true

Any parameter-set key (``fluid.bulk_modulus``) may also appear in a scenario or in ``--set``:
it overrides the set for this scenario.  Errors name the file, the key and what is allowed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from ..params import DEFAULT_SET, ParameterError, ParameterSet, SPECS as PARAM_SPECS
from ..params import load as load_params
from ..params.loader import flatten, read_toml
from ..units import UnitError, to_si

#: the shipped circuit definitions (data files in hydrorig/circuit/data); the bench circuits take
#: their own commands, every other circuit (full, full-accumulator, ...) the full circuit's
CIRCUITS = tuple(sorted(p.name[:-5] for p in resources.files("hydrorig.circuit").joinpath("data").iterdir()
                        if p.name.endswith(".toml")))
_BENCH_UNIT = {"pump-relief": "rad", "valve-bench": "m^3/s", "motor-needle": ""}
COMMAND_UNIT = {c: _BENCH_UNIT.get(c, "rad/s") for c in CIRCUITS}
COMMAND_MEANING = {"full": "motor speed command", "pump-relief": "swashplate angle command",
                   "valve-bench": "valve flow command", "motor-needle": "needle valve opening (0-1)"}
BYPASS_KINDS = ("default", "resettable-pid", "resettable-pi", "pid", "pi", "p")

# key: (kind, unit or choices, lo, hi)   kind in {"text", "num", "int", "bool", "choice", "list"}
_KEYS: dict[str, tuple[str, Any, float, float]] = {
    "scenario.name": ("text", None, 0, 0),
    "scenario.description": ("text", None, 0, 0),
    "scenario.params": ("text", None, 0, 0),
    "scenario.circuit": ("choice", CIRCUITS, 0, 0),
    "scenario.duration": ("num", "s", 1e-3, 600.0),
    "scenario.seed": ("int", None, 0, 2**31),
    "load.backpressure": ("num", "Pa", 0.0, 20.7e6),
    "load.flywheel": ("bool", None, 0, 0),
    "command.times": ("list", "s", 0.0, 600.0),
    "command.values": ("list", None, -math.inf, math.inf),
    "command.interpolation": ("choice", ("step", "linear"), 0, 0),
    "command.kind": ("choice", ("default", "speed", "angle", "fixed-angle", "source-speed"), 0, 0),
    "command.sine_amplitude": ("num", None, -math.inf, math.inf),
    "command.sine_frequency": ("num", "Hz", 0.0, 500.0),
    "command.sine_start": ("num", "s", 0.0, 600.0),
    "bypass.setpoint": ("num", "rad/s", 0.0, 1000.0),
    "ripple.enabled": ("bool", None, 0, 0),
    "bypass.enabled": ("bool", None, 0, 0),
    "bypass.controller": ("choice", BYPASS_KINDS, 0, 0),
    "bench.relief_setting": ("num", "Pa", 0.0, 20.7e6),
    "bench.supply_pressure": ("num", "Pa", 0.0, 20.7e6),
    "bench.flow_kp": ("num", "V/(m^3/s)", 0.0, math.inf),
    "bench.flow_ki": ("num", "V/m^3", 0.0, math.inf),
    "bench.flow_kd": ("num", "V*s^2/m^3", 0.0, math.inf),
    "bench.flow_derivative_filter": ("num", "s", 0.0, 1.0),
    "solver.control_rate": ("num", "Hz", 10.0, 1e5),
    "solver.substeps": ("int", None, 1, 10000),
    "solver.delay_samples": ("int", None, 0, 100),
    "solver.friction": ("choice", ("exact", "tanh"), 0, 0),
    "solver.friction_smoothing": ("num", "rad/s", 1e-6, 10.0),
}
_DEFAULTS: dict[str, Any] = {
    "scenario.description": "", "scenario.params": DEFAULT_SET, "scenario.circuit": "full",
    "scenario.duration": 4.0, "scenario.seed": 0, "load.backpressure": 0.0, "load.flywheel": False,
    "command.interpolation": "step", "command.kind": "default", "command.sine_amplitude": 0.0,
    "command.sine_frequency": 0.0, "command.sine_start": 0.0, "bypass.setpoint": 100.0, "ripple.enabled": False,
    "bypass.enabled": False, "bypass.controller": "default",
    "bench.relief_setting": 0.0, "bench.supply_pressure": 13.8e6,
    "bench.flow_kp": 0.0, "bench.flow_ki": 0.0, "bench.flow_kd": 0.0,
    "bench.flow_derivative_filter": math.nan,   # nan: the set's bypass_controller.derivative_filter
    "solver.control_rate": 1000.0, "solver.substeps": 3, "solver.delay_samples": 0,
    "solver.friction": "exact", "solver.friction_smoothing": 0.01,
}


class ScenarioError(ParameterError):
    """A scenario file or override that cannot be used (file, key, what is allowed)."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario (SI values).  Build one with :func:`load_scenario` or :func:`make_scenario`."""

    name: str
    params: ParameterSet
    circuit: str
    duration: float
    command_times: tuple[float, ...]
    command_values: tuple[float, ...]
    interpolation: str = "step"
    command_kind: str = "speed"
    sine: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bypass_setpoint: float = 100.0
    ripple: bool = False
    backpressure: float = 0.0
    flywheel: bool = False
    bypass: bool = False
    bypass_controller: str = "default"
    relief_setting: float = 0.0
    supply_pressure: float = 13.8e6
    flow_gains: tuple[float, float, float] = (0.0, 0.0, 0.0)
    flow_filter: float = math.nan
    control_rate: float = 1000.0
    substeps: int = 3
    delay_samples: int = 0
    friction: str = "exact"
    friction_smoothing: float = 0.01
    seed: int = 0
    description: str = ""
    origin: str = ""
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def with_(self, **changes: Any) -> "Scenario":
        """A copy with dataclass fields changed (already SI)."""
        return replace(self, **changes)

    def set(self, overrides: Mapping[str, Any]) -> "Scenario":
        """A copy with dotted-key overrides, units allowed (``{"load.backpressure": "6.9 MPa"}``)."""
        raw = dict(self.raw)
        raw.update(overrides)
        # keep this scenario's parameter set (re-applying its own overrides is idempotent)
        # unless the overrides name another set
        base = None if "scenario.params" in overrides else self.params
        return _build(raw, f"{self.origin or self.name} (with overrides)", base_params=base)

    def command_at(self, t: float) -> float:
        """The command value at time t (step or linear interpolation)."""
        import math

        import numpy as np

        ts, vs = self.command_times, self.command_values
        if self.interpolation == "linear":
            r = float(np.interp(t, ts, vs))
        else:
            r = vs[max(i for i, t0 in enumerate(ts) if t0 <= t) if t >= ts[0] else 0]
        a, f, t0 = self.sine
        if a != 0.0 and t >= t0:
            r += a * math.sin(2 * math.pi * f * (t - t0))
        return r


def shipped_scenarios() -> list[str]:
    d = resources.files("hydrorig.scenarios") / "data"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def _err(where: str, key: str, problem: str, allowed: str = "") -> ScenarioError:
    return ScenarioError(where, key, problem, allowed)


def _conv(where: str, key: str, raw: Any, circuit: str) -> Any:
    kind, unit, lo, hi = _KEYS[key]
    if kind == "text":
        if not isinstance(raw, str):
            raise _err(where, key, f"expected text, got {raw!r}")
        return raw
    if kind == "choice":
        if raw not in unit:
            raise _err(where, key, f"value {raw!r} is not a valid choice", "one of " + ", ".join(map(repr, unit)))
        return raw
    if kind == "bool":
        if isinstance(raw, str) and raw.lower() in ("true", "yes", "on", "1", "false", "no", "off", "0"):
            return raw.lower() in ("true", "yes", "on", "1")
        if not isinstance(raw, bool):
            raise _err(where, key, f"expected true or false, got {raw!r}", "true, false")
        return raw
    if kind == "int":
        try:
            v = int(str(raw))
        except ValueError:
            raise _err(where, key, f"expected a whole number, got {raw!r}") from None
        if v < lo or v > hi:
            raise _err(where, key, f"value {v} is out of range", f"an integer in [{lo:g}, {hi:g}]")
        return v
    if kind == "list":
        if isinstance(raw, str):
            raw = [s for s in raw.replace(";", ",").split(",") if s.strip()]
        if not isinstance(raw, (list, tuple)) or len(raw) == 0:
            raise _err(where, key, "expected a non-empty list", "e.g. [\"0 s\", \"2 s\"]")
        u = unit if unit is not None else COMMAND_UNIT[circuit]
        out = []
        for item in raw:
            try:
                v = to_si(item, u or "dimensionless") if isinstance(item, str) else float(item)
            except UnitError as exc:
                raise _err(where, key, f"{exc}", f"quantities convertible to {u or 'a plain number'} ({COMMAND_MEANING.get(circuit, '')})" if unit is None else f"quantities in {u}") from None
            if not math.isfinite(v) or v < lo or v > hi:
                raise _err(where, key, f"value {item!r} is out of range or not finite", f"finite values in [{lo:g}, {hi:g}] {u}")
            out.append(v)
        return tuple(out)
    if unit is None:
        unit = COMMAND_UNIT[circuit] or "dimensionless"
    try:
        v = to_si(raw, unit)
    except UnitError as exc:
        raise _err(where, key, str(exc), f"a quantity convertible to {unit}") from None
    if not math.isfinite(v) or v < lo or v > hi:
        raise _err(where, key, f"value {raw!r} is out of range or not finite", f"a finite value in [{lo:g}, {hi:g}] {unit}")
    return v


def _build(raw: Mapping[str, Any], where: str, base_params: ParameterSet | None, base_dir: Path | None = None) -> Scenario:
    flat = dict(raw)
    param_over: dict[str, Any] = {}
    for key in list(flat):
        if key in PARAM_SPECS:
            param_over[key] = flat.pop(key)
        elif key not in _KEYS:
            import difflib

            close = difflib.get_close_matches(key, list(_KEYS) + list(PARAM_SPECS), n=3, cutoff=0.6)
            raise _err(where, key, "unknown key", ("did you mean " + " or ".join(map(repr, close)) + "?") if close
                       else "scenario keys: " + ", ".join(_KEYS))
    circuit = flat.get("scenario.circuit", _DEFAULTS["scenario.circuit"])
    if circuit not in CIRCUITS:
        raise _err(where, "scenario.circuit", f"value {circuit!r} is not a valid choice", "one of " + ", ".join(map(repr, CIRCUITS)))
    v: dict[str, Any] = dict(_DEFAULTS)
    kind = _conv(where, "command.kind", flat.get("command.kind", "default"), circuit)
    unit_key = "pump-relief" if kind in ("angle", "fixed-angle") else circuit
    if kind != "default" and circuit in _BENCH_UNIT:
        raise _err(where, "command.kind", f"{kind!r} applies to the full circuit only", "'default' for " + circuit)
    for key, val in flat.items():
        v[key] = _conv(where, key, val, unit_key)
    for req in ("scenario.name", "command.times", "command.values"):
        if req not in flat:
            raise _err(where, req, "missing key", "every scenario needs scenario.name, command.times and command.values")
    ts, vs = v["command.times"], v["command.values"]
    if len(ts) != len(vs):
        raise _err(where, "command.values", f"{len(vs)} values for {len(ts)} times", "one value per time")
    if any(b < a for a, b in zip(ts, ts[1:])):
        raise _err(where, "command.times", "times must not decrease", "non-decreasing times")
    if base_params is None:
        ref = v["scenario.params"]
        if base_dir is not None and not Path(ref).is_absolute() and (base_dir / ref).exists():
            ref = str(base_dir / ref)
        try:
            base_params = load_params(ref)
        except ParameterError as exc:
            if exc.key == "-":
                raise _err(where, "scenario.params", f"{exc.source}: {exc.problem}", exc.allowed) from None
            raise
    pset = base_params.derive(param_over, where=where, source=f"scenario {where}") if param_over else base_params
    if unit_key == "pump-relief":
        lo, hi = pset["swashplate.min_angle"], pset["swashplate.max_angle"]
        for x in vs:
            if x < lo - 1e-12 or x > hi + 1e-12:
                raise _err(where, "command.values", f"angle {math.degrees(x):.3g} deg is outside the stops",
                           f"angles in [{math.degrees(lo):g}, {math.degrees(hi):g}] deg")
    if unit_key == "full" and any(x < 0 for x in vs):
        raise _err(where, "command.values", "negative speed command", "speeds >= 0 rad/s (the circuit is one-directional)")
    if circuit == "motor-needle" and any(x < 0 or x > 1 for x in vs):
        raise _err(where, "command.values", "needle opening outside 0-1", "fractions in [0, 1]")
    return Scenario(
        name=v["scenario.name"], params=pset, circuit=circuit, duration=v["scenario.duration"],
        command_times=ts, command_values=vs, interpolation=v["command.interpolation"],
        command_kind=("speed" if circuit not in _BENCH_UNIT else "source") if kind == "default" else kind,
        sine=(v["command.sine_amplitude"], v["command.sine_frequency"], v["command.sine_start"]),
        bypass_setpoint=v["bypass.setpoint"], ripple=v["ripple.enabled"],
        backpressure=v["load.backpressure"], flywheel=v["load.flywheel"], bypass=v["bypass.enabled"],
        bypass_controller=v["bypass.controller"], relief_setting=v["bench.relief_setting"],
        supply_pressure=v["bench.supply_pressure"],
        flow_gains=(v["bench.flow_kp"], v["bench.flow_ki"], v["bench.flow_kd"]),
        flow_filter=v["bench.flow_derivative_filter"],
        control_rate=v["solver.control_rate"], substeps=v["solver.substeps"],
        delay_samples=v["solver.delay_samples"], friction=v["solver.friction"],
        friction_smoothing=v["solver.friction_smoothing"], seed=v["scenario.seed"],
        description=v["scenario.description"], origin=where, raw=dict(raw),
    )


#: public names: the scenario schema and the builder from flat dotted keys (used by sweeps)
SCENARIO_KEYS = _KEYS


def build_scenario(raw: Mapping[str, Any], where: str, params: ParameterSet | None = None) -> Scenario:
    """A scenario from flat dotted keys (file keys and overrides), on ``params`` if given
    (else the set named by ``scenario.params``); errors name ``where`` and the key."""
    return _build(raw, where, base_params=params)


def load_scenario(name_or_path: str | Path, overrides: Mapping[str, Any] | None = None,
                  params: ParameterSet | str | None = None) -> Scenario:
    """Load a shipped scenario (``"standard-step"``) or a TOML file; apply dotted ``overrides``.

    ``params`` replaces the scenario's parameter set (a loaded set or a name/path).
    """
    text = str(name_or_path)
    if text in shipped_scenarios():
        path = Path(str(resources.files("hydrorig.scenarios") / "data" / f"{text}.toml"))
        label = f"{text}.toml"
    else:
        path, label = Path(text), text
    data = read_toml(path, label, "a shipped scenario (" + ", ".join(shipped_scenarios()) + ") or a TOML file",
                     ScenarioError)
    raw = flatten(data, unwrap=True)
    if overrides:
        raw.update(overrides)
    where = label if not overrides else f"{label} (with --set)"
    pset = load_params(params) if isinstance(params, (str, Path)) else params
    return _build(raw, where, pset, base_dir=path.parent)


def make_scenario(**fields: Any) -> Scenario:
    """Build a scenario from dotted keys in Python, e.g.
    ``make_scenario(**{"scenario.name": "x", "command.times": [0, 1], "command.values": [40, 100]})``."""
    params = fields.pop("params", None)
    pset = load_params(params) if isinstance(params, (str, Path)) else params
    return _build(fields, "python", pset)
