"""Loading an experiment file: the keys of its procedure checked, its variants and operating
points converted (:func:`load_experiment`).  Above the procedures (it asks each for its keys);
the experiment's types are in :mod:`hydrorig.experiments.spec`."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..params import SPECS as PARAM_SPECS
from ..params.loader import read_toml
from ..scenarios.loader import SCENARIO_KEYS
from ..schema import suggest
from ..units import UnitError
from ..units import to_si as _unit_factor_si
from .procedures import PROCEDURES
from .spec import (
    COMMON_FIELDS,
    Experiment,
    ExperimentError,
    Field,
    _convert,
    _flatten,
    check_scenario_keys,
    experiment_path,
    point_unit,
    shipped_experiments,
)

__all__ = ["load_experiment"]


def load_experiment(name_or_path: str | Path) -> Experiment:
    """Load and validate an experiment: ``name_or_path`` is a shipped experiment's name
    (``"pump-step"``) or the path of an experiment TOML file."""
    path, label = experiment_path(name_or_path)
    data = read_toml(
        path, label, "a shipped experiment (" + ", ".join(shipped_experiments()) + ") or a TOML file", ExperimentError
    )
    if not isinstance(data.get("experiment"), Mapping):
        raise ExperimentError(label, "experiment", "missing section", "every experiment file starts with [experiment]")
    rig = _flatten(data.pop("rig", {}) or {})
    variants_raw = data.pop("variants", {}) or {}
    if not isinstance(variants_raw, Mapping) or not all(isinstance(v, Mapping) for v in variants_raw.values()):
        raise ExperimentError(
            label,
            "variants",
            "expected tables [variants.NAME] of scenario keys",
            "e.g. [variants.bypass] bypass.enabled = true",
        )
    variants = {str(k): _flatten(v) for k, v in variants_raw.items()}
    flat = _flatten(data)
    proc_name = flat.get("experiment.procedure")
    fields = dict(COMMON_FIELDS)
    fields["experiment.procedure"] = Field("choice", required=True, choices=tuple(PROCEDURES))
    if proc_name in PROCEDURES:
        fields.update(PROCEDURES[proc_name].fields)
    values: dict[str, Any] = {}
    for key, raw in flat.items():
        f = fields.get(key)
        if f is None:
            raise ExperimentError(
                label,
                key,
                "unknown key",
                suggest(
                    key,
                    sorted(fields),
                    fallback="sections: " + ", ".join(sorted({k.split(".")[0] for k in fields} | {"rig", "variants"})),
                ),
            )
        values[key] = _convert(label, key, f, raw)
    for key, f in fields.items():
        if key not in values:
            if f.required:
                raise ExperimentError(label, key, "missing key", f"{f.allowed()} (required)")
            values[key] = f.default
    # rig and variants: real scenario keys, checked by building a trial scenario
    check_scenario_keys(label, "rig", rig)
    for vname, vkeys in variants.items():
        check_scenario_keys(label, f"variants.{vname}", vkeys, base=rig)
    # operating points
    pkey = values.get("operating_points.key")
    praw = values.get("operating_points.values")
    if (pkey is None) != (praw is None):
        missing = "operating_points.values" if praw is None else "operating_points.key"
        raise ExperimentError(label, missing, "missing key", "operating_points needs both key and values")
    points: tuple[float, ...] = ()
    if pkey is not None and praw is not None:  # (both or neither, checked above)
        if pkey not in SCENARIO_KEYS and pkey not in PARAM_SPECS:
            raise ExperimentError(
                label,
                "operating_points.key",
                f"{pkey!r} is not a scenario or parameter key",
                suggest(
                    pkey, list(SCENARIO_KEYS) + list(PARAM_SPECS), fallback="a scenario key, e.g. 'load.backpressure'"
                ),
            )
        f = Field("quantities", point_unit(pkey))
        points = _convert(label, "operating_points.values", f, list(praw))
        for raw_v in praw:
            try:
                check_scenario_keys(label, "operating_points", {pkey: raw_v}, base=rig)
            except ExperimentError as exc:
                if exc.key != f"operating_points.{pkey}":
                    raise
                raise ExperimentError(
                    label, "operating_points.values", f"{pkey} = {raw_v!r}: {exc.problem}", exc.allowed
                ) from None
        if values.get("quick.values"):
            _convert(label, "quick.values", f, list(values["quick.values"]))
        unit = values.get("operating_points.unit") or ""
        if unit:
            try:
                _unit_factor_si(f"1 {unit}", point_unit(pkey) or "dimensionless")
            except UnitError as exc:
                raise ExperimentError(
                    label, "operating_points.unit", str(exc), f"a unit convertible to {point_unit(pkey)}"
                ) from None
    count = values["repeats.count"]
    seeds = values.get("repeats.seeds")
    if seeds is None:
        seeds = tuple(range(1, count + 1))
    elif len(seeds) != count:
        raise ExperimentError(label, "repeats.seeds", f"{len(seeds)} seeds for {count} repeats", "one seed per repeat")
    proc = PROCEDURES[values["experiment.procedure"]]
    exp = Experiment(
        name=values["experiment.name"],
        title=values["experiment.title"],
        thesis=values["experiment.thesis"],
        chapter=values["experiment.chapter"],
        procedure=values["experiment.procedure"],
        description=values["experiment.description"] or "",
        values=values,
        rig=rig,
        variants=variants,
        points_key=pkey,
        points=tuple(points),
        points_raw=tuple(praw or ()),
        points_unit=values.get("operating_points.unit") or "",
        seeds=tuple(seeds),
        origin=label,
        raw=data,
    )
    if proc.validate is not None:
        proc.validate(exp)
    return exp
