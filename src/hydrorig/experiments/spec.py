"""Experiment files: the thesis's test procedures as TOML data, validated on load.

An experiment file reads like the lab sheet of one test of the thesis::

    [experiment]                     # what it is and where the thesis describes it
    name = "pump-step"
    title = "Pump dynamic response"
    thesis = "Section 3.3.3, Figures 3.7-3.9"
    chapter = "3"
    procedure = "step-response"      # which runner procedure executes it
    description = "..."              # the thesis's procedure, in words

    [rig]                            # every run starts from these scenario keys
    scenario.circuit = "pump-relief" # (the syntax of a scenario file: hydrorig scenarios)
    command.times = ["0 s", "0.5 s"]
    command.values = ["2 deg", "14 deg"]

    [operating_points]               # the test is repeated at each value of one key
    key = "bench.relief_setting"
    values = ["0 MPa", "1.725 MPa"]
    unit = "MPa"                     # unit the report shows them in

    [repeats]                        # repeated tests, each with its own seed
    count = 3
    seeds = [1, 2, 3]

    [variants.bypass]                # optional: named configurations run at every point
    bypass.enabled = true

    [measure]                        # procedure-specific sections (see docs/experiments.md)
    ...

    [quick]                          # a shortened version (tests, --quick)
    values = ["0 MPa", "13.8 MPa"]
    repeats = 1

Every key is checked when the file is loaded: an unknown or missing key, a wrong unit or
a value out of range raises :class:`ExperimentError` naming the file, the key and what is
allowed, before anything runs or is written.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from importlib import resources
from pathlib import Path
from typing import Any

from ..params import ParameterError, load
from ..params.loader import flatten
from ..scenarios import make_scenario
from ..schema import Key, lookup, to_si
from ..units import from_si

__all__ = [
    "ExperimentError",
    "Field",
    "Experiment",
    "COMMON_FIELDS",
    "shipped_experiments",
    "experiment_path",
]

CHAPTERS = ("B", "3", "4", "5")


class ExperimentError(ParameterError):
    """An experiment file that cannot be used: (file, key, problem, allowed)."""


@dataclass(frozen=True)
class Field:
    """One key of an experiment file (read by the one converter, :func:`hydrorig.schema.to_si`).

    kind: ``text``, ``texts`` (list of text), ``int``, ``ints``, ``float``, ``bool``,
    ``choice``, ``quantity`` (a number with a unit, converted to SI ``unit``),
    ``quantities`` (a list of them), ``window`` (two times ``[t0, t1]``, t0 < t1).
    A bare number is taken as SI unless ``require_unit``.
    """

    kind: str
    unit: str = ""
    required: bool = False
    default: Any = None
    choices: tuple = ()
    lo: float = -math.inf
    hi: float = math.inf
    require_unit: bool = False
    doc: str = ""

    def key(self, name: str = "") -> Key:
        """This field as a :class:`hydrorig.schema.Key` named ``name``."""
        k = self.kind
        many = k in ("texts", "ints", "quantities", "window")
        return Key(
            name,
            self.unit if k in ("quantity", "quantities", "window") else "",
            meaning=self.doc,
            lo=self.lo,
            hi=self.hi,
            choices=tuple(self.choices) if k == "choice" else (),
            require_unit=self.require_unit,
            integer=k in ("int", "ints"),
            boolean=k == "bool",
            text=k in ("text", "texts"),
            is_list=many,
            min_items=1 if k in ("quantities", "window") else 0,
            example="2.2 s, 4 s" if k == "window" else "",
        )

    def allowed(self) -> str:
        return self.key().allowed()


#: Keys every experiment file may have (procedure modules add their own).
COMMON_FIELDS: dict[str, Field] = {
    "experiment.name": Field("text", required=True, doc="the name `hydrorig experiment run NAME` uses"),
    "experiment.title": Field("text", required=True),
    "experiment.thesis": Field("text", required=True, doc="thesis sections, tables and figures"),
    "experiment.chapter": Field("choice", required=True, choices=CHAPTERS, doc="report section"),
    "experiment.procedure": Field("choice", required=True, choices=(), doc="runner procedure"),
    "experiment.description": Field("text", default=""),
    "experiment.figures": Field("texts", default=()),
    "operating_points.key": Field("text"),
    "operating_points.values": Field("texts"),
    "operating_points.unit": Field("text", default=""),
    "repeats.count": Field("int", default=1, lo=1, hi=100),
    "repeats.seeds": Field("ints", lo=0, hi=2**31),
    "quick.values": Field("texts"),
    "quick.repeats": Field("int", lo=1, hi=100),
}


def _convert(where: str, key: str, f: Field, raw: Any) -> Any:
    if f.kind == "texts":  # a single text, and numbers written for labels, are texts
        if isinstance(raw, str):
            raw = [raw]
        elif isinstance(raw, list):
            raw = [x if isinstance(x, (str, bool)) or not isinstance(x, (int, float)) else repr(x) for x in raw]
    out = to_si(raw, f.key(key), where, error=ExperimentError)
    if f.kind == "window":
        if len(out) != 2 or not out[0] < out[1]:
            raise ExperimentError(
                where, key, f"expected two times [t0, t1] with t0 < t1, got {raw!r}", 'e.g. ["2.2 s", "4 s"]'
            )
        return (out[0], out[1])
    if f.kind == "float":
        return float(out)
    return out


def _flatten(d: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    return flatten(d, prefix, unwrap=True)


@lru_cache(maxsize=1)
def _thesis_set():
    return load("thesis")


def _placeholder_command(flat: Mapping[str, Any]) -> dict[str, Any]:
    extra: dict[str, Any] = {}
    if "scenario.name" not in flat:
        extra["scenario.name"] = "experiment-check"
    if "command.times" not in flat and "command.values" not in flat:
        extra["command.times"] = [0.0]
        circ = flat.get("scenario.circuit", "full")
        kind = flat.get("command.kind", "default")
        extra["command.values"] = ["2 deg"] if circ == "pump-relief" or kind in ("angle", "fixed-angle") else [0.0]
    return extra


def check_scenario_keys(where: str, section: str, keys: Mapping[str, Any], base: Mapping[str, Any] | None = None):
    """Build a trial scenario from ``base`` + ``keys``; a bad key is reported as ``section.key``."""
    flat = dict(base or {})
    flat.update(keys)
    flat.update(_placeholder_command(flat))
    try:
        return make_scenario(params=_thesis_set(), **flat)
    except ParameterError as exc:
        prefix = section if exc.key in keys else "rig"
        raise ExperimentError(where, f"{prefix}.{exc.key}", exc.problem, exc.allowed) from None


def point_unit(key: str) -> str:
    """The SI unit of an operating-point key (a scenario or parameter key)."""
    k = lookup(key)
    return k.unit if k is not None else ""


@dataclass(frozen=True)
class Experiment:
    """A validated experiment file.

    ``values``: every validated key (SI for quantities); ``rig``: the scenario keys every
    run starts from (raw, units allowed); ``variants``: name -> extra scenario keys;
    ``points``: operating-point values in SI, ``points_raw`` as written.
    """

    name: str
    title: str
    thesis: str
    chapter: str
    procedure: str
    description: str
    values: Mapping[str, Any]
    rig: Mapping[str, Any]
    variants: Mapping[str, Mapping[str, Any]]
    points_key: str | None
    points: tuple[float, ...]
    points_raw: tuple[str, ...]
    points_unit: str
    seeds: tuple[int, ...]
    origin: str
    quick: bool = False
    raw: Mapping[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def get(self, key: str, default: Any = None) -> Any:
        """The validated value of dotted ``key`` (SI for quantities), ``default`` where unset."""
        v = self.values.get(key)
        return default if v is None else v

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    @property
    def repeats(self) -> int:
        """Runs per operating point (one per seed)."""
        return len(self.seeds)

    @property
    def figures(self) -> tuple[str, ...]:
        """The figures the experiment draws (``experiment.figures``)."""
        return tuple(self.values.get("experiment.figures") or ())

    def point_label(self, i: int) -> str:
        """Operating point ``i`` as written in the file (with its unit)."""
        return self.points_raw[i]

    def display_point(self, v: float) -> float:
        """An operating-point value (SI) in the display unit (``operating_points.unit``)."""
        if not self.points_unit or not self.points_key:
            return v

        return from_si(v, self.points_unit, point_unit(self.points_key) or "dimensionless")

    def shortened(self) -> Experiment:
        """The ``[quick]`` version: fewer operating points and repeats (for tests, ``--quick``)."""
        vals = self.values.get("quick.values")
        reps = self.values.get("quick.repeats") or 1
        pts, raw = self.points, self.points_raw
        if vals:
            pts = tuple(
                _convert(
                    self.origin, "quick.values", Field("quantities", point_unit(self.points_key or "")), list(vals)
                )
            )
            raw = tuple(vals)
        seeds = self.seeds[:reps] if len(self.seeds) >= reps else tuple(range(1, reps + 1))

        return replace(self, points=pts, points_raw=raw, seeds=seeds, quick=True)


def _experiments_dir():
    return resources.files("hydrorig.experiments") / "data"


def shipped_experiments() -> list[str]:
    """Names of the experiment files shipped with hydrorig, in the thesis's order."""
    names = [p.name[:-5] for p in _experiments_dir().iterdir() if p.name.endswith(".toml")]
    order = {n: i for i, n in enumerate(THESIS_ORDER)}
    return sorted(names, key=lambda n: (order.get(n, 99), n))


#: the thesis's order of the shipped experiments (report order)
THESIS_ORDER = (
    "model-constants",
    "critical-gain-sweep",
    "pump-steady-ramp",
    "pump-step",
    "servo-valve-step",
    "bypass-controller-comparison",
    "proof-of-concept",
    "constant-load-campaign",
    "ripple-spectrum",
    "inertial-load-campaign",
)


def experiment_path(name_or_path: str | Path) -> tuple[Path, str]:
    text = str(name_or_path)
    if text in shipped_experiments():
        return Path(str(_experiments_dir() / f"{text}.toml")), f"{text}.toml"
    return Path(text), text
