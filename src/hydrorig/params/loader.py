"""Load, validate, derive and write parameter sets (TOML, one source per value).

A parameter file is TOML with one table per component; each leaf is either a
value (``speed = "183.3 rad/s"``) or an inline table with its source
(``speed = { value = "183.3 rad/s", source = "Appendix C" }``).  A derived set
names its base in ``[meta] base = "thesis"`` and lists only what it changes.
Loading converts to SI and checks every key against :mod:`hydrorig.params.schema`;
any problem raises ONE :class:`ParameterError` naming the file, the key and what
is allowed.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..units import UnitError, from_si, to_si
from .schema import SPECS, Spec


class ParameterError(ValueError):
    """A parameter file or override that cannot be used, with file, key and what is allowed."""

    def __init__(self, source: str, key: str, problem: str, allowed: str = ""):
        self.source, self.key, self.problem, self.allowed = source, key, problem, allowed
        msg = f"{source}: key '{key}': {problem}"
        if allowed:
            msg += f" (allowed: {allowed})"
        super().__init__(msg)


#: the set every simulation runs with unless told otherwise (``simulate``, ``standard-test``,
#: ``experiment run``, sweeps, scenario files, :func:`hydrorig.simulate`): the calibrated set,
#: which settles after the Chapter 5 step as the rig did
DEFAULT_SET = "thesis-calibrated"
#: Appendix C as published (it limit-cycles after the Chapter 5 step); identification and
#: calibration start from it
LITERAL_SET = "thesis"


def shipped_sets() -> list[str]:
    """Names of the parameter sets shipped with hydrorig."""
    d = resources.files("hydrorig.params") / "data"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def flatten(d: Mapping[str, Any], prefix: str = "", *, unwrap: bool = False) -> dict[str, Any]:
    """Nested TOML tables -> dotted keys.  An inline table with a ``value`` is a leaf; with
    ``unwrap`` the leaf is replaced by its value (dropping its ``source``)."""
    out: dict[str, Any] = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and "value" not in v:
            out.update(flatten(v, key + ".", unwrap=unwrap))
        else:
            out[key] = v["value"] if unwrap and isinstance(v, Mapping) else v
    return out


_flatten = flatten


def _suggest(key: str) -> str:
    close = difflib.get_close_matches(key, SPECS.keys(), n=3, cutoff=0.6)
    if close:
        return "did you mean " + " or ".join(repr(c) for c in close) + "?"
    section = key.split(".")[0]
    same = [k for k in SPECS if k.startswith(section + ".")]
    if same:
        return "keys of [" + section + "]: " + ", ".join(same)
    return "sections: " + ", ".join(sorted({k.split('.')[0] for k in SPECS}))


def convert_value(sp: Spec, raw: Any, where: str) -> float | str:
    """Convert one raw value (file or ``--set``) for ``sp`` to SI and check its range."""
    if sp.choices:
        if isinstance(raw, bool):
            raw = "yes" if raw else "no"
        if not isinstance(raw, str) or raw not in sp.choices:
            raise ParameterError(where, sp.key, f"value {raw!r} is not a valid choice", sp.allowed())
        return raw
    try:
        if sp.unit == "" or sp.unit == "V/V":
            v = to_si(raw, sp.unit or "dimensionless") if isinstance(raw, str) else float(raw) if not isinstance(raw, bool) else math.nan
        else:
            v = to_si(raw, sp.unit, require_unit=sp.require_unit)
    except UnitError as exc:
        raise ParameterError(where, sp.key, str(exc), f"a quantity convertible to {sp.unit}" + (" written with its unit" if sp.require_unit else "")) from None
    except (TypeError, ValueError) as exc:
        raise ParameterError(where, sp.key, f"cannot read {raw!r}: {exc}", sp.allowed()) from None
    if not math.isfinite(v):
        raise ParameterError(where, sp.key, f"value {raw!r} is not finite", sp.allowed())
    if v < sp.lo or v > sp.hi or (sp.lo_open and v <= sp.lo):
        shown = f"{raw!r}" + (f" = {v:g} {sp.unit}" if isinstance(raw, str) else "")
        raise ParameterError(where, sp.key, f"value {shown} is out of range", sp.allowed())
    return v


@dataclass(frozen=True)
class ParameterSet:
    """A validated parameter set: SI values, their sources, and where it came from.

    Use :func:`load` to read one; :meth:`derive` to override a few values.
    """

    name: str
    values: Mapping[str, float | str]
    sources: Mapping[str, str] = field(default_factory=dict)
    origin: str = ""
    description: str = ""

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    def get(self, key: str, default: Any = None) -> Any:
        return self.values.get(key, default)

    def derive(self, overrides: Mapping[str, Any] | None = None, *, name: str | None = None,
               source: str = "override", where: str = "override") -> "ParameterSet":
        """A new set with ``overrides`` (dotted keys; numbers SI or strings with units)."""
        vals = dict(self.values)
        srcs = dict(self.sources)
        for key, raw in (overrides or {}).items():
            sp = SPECS.get(key)
            if sp is None:
                raise ParameterError(where, key, "unknown key", _suggest(key))
            src = source
            if isinstance(raw, Mapping):
                src = str(raw.get("source", source))
                raw = raw.get("value")
            vals[key] = convert_value(sp, raw, where)
            srcs[key] = src
        _check_consistency(vals, where)
        return ParameterSet(name or self.name, vals, srcs, self.origin, self.description)

    def differences(self, base: "ParameterSet") -> list[tuple[str, str, str, str]]:
        """(key, value in ``base``, value here, source here) of every value that differs from ``base``."""
        out = []
        for k, v in self.values.items():
            b = base.values.get(k)
            same = (v == b) if isinstance(v, str) or isinstance(b, str) else \
                math.isclose(float(v), float(b), rel_tol=1e-12, abs_tol=0.0)
            if not same:
                out.append((k, base.display(k), self.display(k), self.sources.get(k, "")))
        return out

    def display(self, key: str) -> str:
        """The value of ``key`` in its edge unit, e.g. ``'20 deg'``."""
        sp = SPECS[key]
        v = self.values[key]
        if isinstance(v, str):
            return v
        if sp.edge_unit:
            return f"{from_si(float(v), sp.edge_unit, sp.unit):.6g} {sp.edge_unit}"
        return f"{float(v):.6g} {sp.unit}".strip()

    def to_toml(self, only: Iterable[str] | None = None, base: str | None = None) -> str:
        """TOML text of this set (or of the keys ``only``), each value with its source."""
        keys = list(only) if only is not None else list(SPECS)
        lines = ["[meta]", f'name = "{self.name}"']
        if base:
            lines.append(f'base = "{base}"')
        if self.description:
            lines.append(f"description = {_q(self.description)}")
        section = ""
        for key in keys:
            sec, leaf = key.split(".", 1)
            if sec != section:
                lines += ["", f"[{sec}]"]
                section = sec
            v = self.values[key]
            sp = SPECS[key]
            text = _q(v) if isinstance(v, str) else _q(f"{float(v):.10g} {sp.unit}".strip()) if sp.unit else f"{float(v):.10g}"
            lines.append(f"{leaf} = {{ value = {text}, source = {_q(self.sources.get(key, ''))} }}")
        return "\n".join(lines) + "\n"


def _q(s: Any) -> str:
    return '"' + str(s).replace("\\", "\\\\").replace('"', '\\"') + '"'


def _check_consistency(vals: Mapping[str, Any], where: str) -> None:
    if vals.get("swashplate.min_angle", 0.0) >= vals.get("swashplate.max_angle", 1.0):
        raise ParameterError(where, "swashplate.max_angle", "the maximum stop must exceed the minimum stop",
                             "max_angle > min_angle")
    if vals.get("servo_valve.pilot_min_pressure", 0.0) >= vals.get("servo_valve.pilot_full_pressure", 1.0):
        raise ParameterError(where, "servo_valve.pilot_full_pressure", "must exceed pilot_min_pressure",
                             "pilot_full_pressure > pilot_min_pressure")


def read_toml(path: str | Path, label: str, allowed: str, error: type[ParameterError] = ParameterError) -> dict[str, Any]:
    """Parse a TOML file; a missing or malformed file raises ONE ``error`` naming ``label``.

    ``allowed`` says what the caller accepts instead (e.g. the shipped names).  Shared by the
    parameter, scenario, experiment, calibration-target and fragment loaders.
    """
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise error(label, "-", "file not found", allowed) from None
    except tomllib.TOMLDecodeError as exc:
        raise error(label, "-", f"not valid TOML: {exc}") from None


def _read_toml(path: Path, label: str) -> dict[str, Any]:
    return read_toml(path, label, "a shipped set name (" + ", ".join(shipped_sets()) + ") or a TOML file path")


def load(name_or_path: str | Path = "thesis", overrides: Mapping[str, Any] | None = None) -> ParameterSet:
    """Load a shipped set by name (``"thesis"``) or a TOML file, then apply ``overrides``.

    Raises
    ------
    ParameterError
        Naming the file, the key and what is allowed, for an unknown or missing
        key, an unparseable or wrong unit, or a non-physical / non-finite value.
    """
    text = str(name_or_path)
    if text in shipped_sets():
        path = Path(str(resources.files("hydrorig.params") / "data" / f"{text}.toml"))
        label = f"{text}.toml"
    else:
        path = Path(text)
        label = str(path)
    data = _read_toml(path, label)
    meta = data.pop("meta", {})
    flat = _flatten(data)
    base_name = meta.get("base")
    if base_name:
        if base_name == text or Path(str(base_name)).resolve() == path.resolve():
            raise ParameterError(label, "meta.base", "a set cannot be its own base")
        base = load(base_name if base_name in shipped_sets() else str((path.parent / base_name)) if not Path(base_name).is_absolute() else base_name)
        pset = base.derive(flat, name=meta.get("name", path.stem), source=f"{label}", where=label)
        pset = ParameterSet(pset.name, pset.values, pset.sources, label, meta.get("description", base.description))
    else:
        vals: dict[str, Any] = {}
        srcs: dict[str, str] = {}
        for key, raw in flat.items():
            sp = SPECS.get(key)
            if sp is None:
                raise ParameterError(label, key, "unknown key", _suggest(key))
            if isinstance(raw, Mapping):
                srcs[key] = str(raw.get("source", ""))
                if "value" not in raw:
                    raise ParameterError(label, key, "inline table without 'value'")
                raw = raw["value"]
            vals[key] = convert_value(sp, raw, label)
        missing = [k for k in SPECS if k not in vals]
        if missing:
            raise ParameterError(label, missing[0], "missing key" + (f" (and {len(missing) - 1} more: {', '.join(missing[1:4])}...)" if len(missing) > 1 else ""),
                                 "a complete set, or '[meta] base = \"thesis\"' to derive from a shipped set")
        _check_consistency(vals, label)
        pset = ParameterSet(meta.get("name", path.stem), vals, srcs, label, meta.get("description", ""))
    if overrides:
        pset = pset.derive(overrides, where="override")
    return pset
