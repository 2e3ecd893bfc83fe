"""Quantities with units at the edges (files, command line) converted to SI.

Inside hydrorig every number is SI (Pa, m^3/s, rad, rad/s, A, V, s).  Users may
write ``"13.8 MPa"``, ``"19 l/min"``, ``"5 gpm"``, ``"20 deg"``, ``"0.0777 V/deg"``
in parameter, scenario and sweep files and in ``--set`` options; :func:`to_si`
converts them.  Parsing is done by `pint <https://pint.readthedocs.io>`_.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any, TypeVar

import numpy as np
import pint

_UREG: pint.UnitRegistry[Any] = pint.UnitRegistry()
_UREG.define("gpm = gallon / minute")
_UREG.define("lpm = liter / minute")

# Display units used at the edges (tables, plots, reports).
MPA = 1e6
LPM = 1e-3 / 60.0
DEG = math.pi / 180.0


class UnitError(ValueError):
    """A value whose unit is missing, unknown or of the wrong dimension."""


@lru_cache(maxsize=512)
def _unit(unit: str) -> pint.Unit:
    return _UREG.Unit(unit)


def parse_quantity(text: str) -> tuple[float, str]:
    """Split ``"13.8 MPa"`` into (13.8, "MPa"); a bare number gives (x, "")."""
    s = text.strip()
    try:
        return float(s), ""
    except ValueError:
        pass
    i = 0
    while i < len(s) and (s[i].isdigit() or s[i] in "+-.eE"):
        # stop at an 'e' that does not continue an exponent (e.g. "5 events")
        if s[i] in "eE" and not (i + 1 < len(s) and (s[i + 1].isdigit() or s[i + 1] in "+-")):
            break
        i += 1
    num, unit = s[:i].strip(), s[i:].strip()
    try:
        return float(num), unit
    except ValueError as exc:
        raise UnitError(f"cannot read a number in {text!r}") from exc


@lru_cache(maxsize=2048)
def _factor(unit: str, si_unit: str) -> float:
    try:
        src = _unit(unit)
    except Exception as exc:  # pint raises several error types
        raise UnitError(f"unknown unit {unit!r}") from exc
    dst = _unit(si_unit)
    try:
        return float(_UREG.Quantity(1.0, src).to(dst).magnitude)
    except pint.DimensionalityError as exc:
        raise UnitError(f"unit {unit!r} cannot be converted to {si_unit!r}") from exc


def to_si(value: Any, si_unit: str, *, require_unit: bool = False) -> float:
    """Convert ``value`` (number or ``"<number> <unit>"`` string) to ``si_unit``.

    Parameters
    ----------
    value : float | int | str
        A bare number is taken as already SI (unless ``require_unit``).
    si_unit : str
        The SI unit of the key, e.g. ``"Pa"``, ``"m^3/s"``, ``"V/rad"``.
    require_unit : bool
        Reject bare numbers (used for controller gains, docs/conventions.md, units).
    """
    if isinstance(value, bool):
        raise UnitError(f"expected a number or a quantity string, got {value!r}")
    if isinstance(value, (int, float)):
        if require_unit:
            raise UnitError(
                f'a bare number ({value!r}) is not allowed here: write it with its unit, e.g. "{value} {_edge_hint(si_unit)}"'
            )
        return float(value)
    if not isinstance(value, str):
        raise UnitError(f"expected a number or a quantity string, got {type(value).__name__}")
    num, unit = parse_quantity(value)
    if not unit:
        if require_unit:
            raise UnitError(
                f'a bare number ({value!r}) is not allowed here: write it with its unit, e.g. "{num} {_edge_hint(si_unit)}"'
            )
        return num
    return num * _factor(unit, si_unit)


_Value = TypeVar("_Value", float, np.ndarray)


def from_si(value: _Value, unit: str, si_unit: str) -> _Value:
    """Convert an SI ``value`` (a number or an array) in ``si_unit`` to a display ``unit``."""
    return value / _factor(unit, si_unit)


def _edge_hint(si_unit: str) -> str:
    return {"V/rad": "V/deg", "V/(rad*s)": "V/(deg*s)", "V*s/rad": "V*s/deg"}.get(si_unit, si_unit)


# SI units hydrorig names quantities in, tried in this order by :func:`si_unit_for`
_SI_NAMES = (
    "rad/s",
    "rad",
    "Pa",
    "m^3/s",
    "N*m",
    "A",
    "V",
    "s",
    "Hz",
    "m",
    "m/s",
    "m^2",
    "m^3",
    "N",
    "W",
    "kg",
    "kg*m^2",
    "N*m*s/rad",
    "K",
)


@lru_cache(maxsize=512)
def si_unit_for(unit: str) -> str:
    """The SI unit a quantity logged in ``unit`` is converted to: ``"rpm"`` -> ``"rad/s"``,
    ``"deg"`` -> ``"rad"``, ``"MPa"`` or ``"psi"`` -> ``"Pa"``, ``"l/min"`` or ``"gpm"`` -> ``"m^3/s"``,
    ``"ms"`` -> ``"s"``, ``"mA"`` -> ``"A"``; ``""`` (a plain number) for ``""`` and dimensionless units.

    Raises
    ------
    UnitError
        ``unit`` is not a unit pint knows.
    """
    if not unit.strip():
        return ""
    try:
        base = _UREG.Quantity(1.0, _unit(unit)).to_base_units()
    except Exception as exc:  # pint raises several error types
        raise UnitError(f"unknown unit {unit!r}") from exc
    if base.dimensionless and "radian" not in str(base.units):
        return ""
    for name in _SI_NAMES:
        if _UREG.Quantity(1.0, _unit(name)).to_base_units().units == base.units:
            return name
    return f"{base.units:~}".replace(" ", "")


def check_unit(unit: str, si_unit: str) -> None:
    """Raise :class:`UnitError` unless ``unit`` converts to ``si_unit``."""
    _factor(unit, si_unit)
