"""The dotted keys a sweep may vary: scenario keys (``load.backpressure``) and parameter-set
keys (``fluid.bulk_modulus``), one syntax, with their kind, SI unit and allowed choices.

Values are converted to SI when the sweep file is read (unit and choice errors are errors of
the file); range and combination checks happen when a run is built, so an out-of-range
value is a failed run that is recorded, not a failed sweep.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass
from typing import Any

from ..params import SPECS
from ..scenarios.loader import COMMAND_UNIT, Scenario
from ..scenarios.loader import SCENARIO_KEYS as _KEYS
from ..units import UnitError, to_si
from .errors import SweepError

_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


@dataclass(frozen=True)
class KeyInfo:
    """What a dotted key holds.

    kind: ``num`` (float, SI ``unit``), ``int``, ``bool``, ``choice`` (one of ``choices``),
    ``text`` or ``list`` (a list of floats in ``unit``, e.g. ``command.times``).
    """

    key: str
    kind: str
    unit: str = ""
    choices: tuple[str, ...] = ()
    require_unit: bool = False
    is_param: bool = False

    def allowed(self) -> str:
        if self.kind == "choice":
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "bool":
            return "true or false"
        if self.kind == "int":
            return "whole numbers"
        if self.kind == "text":
            return "text"
        if self.kind == "list":
            return f"lists of quantities in {self.unit or 'plain numbers'}"
        return f"quantities convertible to {self.unit or 'a plain number'}" + (
            " written with their unit" if self.require_unit else "")


def command_unit(base: Scenario) -> str:
    if base.circuit == "full" and base.command_kind in ("angle", "fixed-angle"):
        return "rad"
    return COMMAND_UNIT.get(base.circuit, "")


def suggest(key: str) -> str:
    names = list(_KEYS) + list(SPECS)
    close = difflib.get_close_matches(key, names, n=3, cutoff=0.6)
    if close:
        return "did you mean " + " or ".join(repr(c) for c in close) + "? (any scenario key or parameter-set key)"
    section = key.split(".")[0]
    same = [k for k in names if k.startswith(section + ".")]
    if same:
        return f"keys of [{section}]: " + ", ".join(same)
    return "scenario keys (" + ", ".join(sorted({k.split('.')[0] for k in _KEYS})) + ") or parameter keys (" + \
        ", ".join(sorted({k.split('.')[0] for k in SPECS})) + "), dotted, e.g. 'load.backpressure'"


def key_info(where: str, key: str, base: Scenario, label: str | None = None) -> KeyInfo:
    """The :class:`KeyInfo` of ``key``; a :class:`SweepError` for an unknown key."""
    if key in SPECS:
        sp = SPECS[key]
        if sp.choices:
            return KeyInfo(key, "choice", "", tuple(sp.choices), is_param=True)
        return KeyInfo(key, "num", sp.unit, require_unit=sp.require_unit, is_param=True)
    if key in _KEYS:
        kind, unit, _lo, _hi = _KEYS[key]
        if kind == "choice":
            return KeyInfo(key, "choice", "", tuple(unit))
        if kind == "list":
            return KeyInfo(key, "list", unit if unit is not None else command_unit(base))
        if kind == "num":
            return KeyInfo(key, "num", unit)
        return KeyInfo(key, kind)
    raise SweepError(where, label or key, "unknown key", suggest(key))


def _num(where: str, label: str, info: KeyInfo, raw: Any, unit: str | None = None) -> float:
    u = unit if unit is not None else info.unit
    if isinstance(raw, bool) or not isinstance(raw, (int, float, str)):
        raise SweepError(where, label, f"expected a number or a quantity, got {raw!r}", info.allowed())
    try:
        v = to_si(raw, u or "dimensionless", require_unit=info.require_unit)
    except UnitError as exc:
        raise SweepError(where, label, f"value {raw!r}: {exc}", info.allowed()) from None
    if not math.isfinite(v):
        raise SweepError(where, label, f"value {raw!r} is not finite", info.allowed())
    return float(v)


def written(raw: Any) -> str:
    """A value as the user wrote it, as text (TOML spelling for booleans)."""
    if isinstance(raw, bool):
        return "true" if raw else "false"
    if isinstance(raw, (list, tuple)):
        return "[" + ", ".join(written(x) for x in raw) + "]"
    return str(raw)


def convert(where: str, label: str, info: KeyInfo, raw: Any) -> Any:
    """``raw`` (as written) -> the SI value stored in the table (float, int, bool, str, tuple)."""
    if info.kind == "num":
        return _num(where, label, info, raw)
    if info.kind == "int":
        if isinstance(raw, bool):
            raise SweepError(where, label, f"expected a whole number, got {raw!r}", info.allowed())
        try:
            f = float(raw)
            if not f.is_integer():
                raise ValueError
            return int(f)
        except (TypeError, ValueError):
            raise SweepError(where, label, f"expected a whole number, got {raw!r}", info.allowed()) from None
    if info.kind == "bool":
        if isinstance(raw, bool):
            return raw
        if isinstance(raw, str) and raw.lower() in _TRUE + _FALSE:
            return raw.lower() in _TRUE
        raise SweepError(where, label, f"expected true or false, got {raw!r}", info.allowed())
    if info.kind == "choice":
        if isinstance(raw, bool) and info.is_param and set(info.choices) >= {"yes", "no"}:
            raw = "yes" if raw else "no"
        if not isinstance(raw, str) or raw not in info.choices:
            raise SweepError(where, label, f"value {raw!r} is not a valid choice", info.allowed())
        return raw
    if info.kind == "text":
        if not isinstance(raw, str):
            raise SweepError(where, label, f"expected text, got {raw!r}", "text")
        return raw
    if info.kind == "list":
        if not isinstance(raw, (list, tuple)) or len(raw) == 0:
            raise SweepError(where, label, f"expected a non-empty list, got {raw!r}",
                             'a list such as ["0 s", "2 s"] for each axis value')
        return tuple(_num(where, label, KeyInfo(info.key, "num", info.unit), x) for x in raw)
    raise AssertionError(info.kind)


def for_worker(info: KeyInfo, si: Any) -> Any:
    """The value handed to the scenario builder: SI numbers, except keys that require a unit."""
    if info.kind == "num" and info.require_unit:
        return f"{si!r} {info.unit}"
    if info.kind == "list":
        return list(si)
    return si
