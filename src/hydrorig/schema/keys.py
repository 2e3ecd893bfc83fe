"""The one key schema: what a dotted key holds, how a written value becomes SI, how a bad one is refused.

Every key of hydrorig (parameter sets, scenarios, experiments, sweep axes, calibration bounds,
``--set``) is a :class:`Key`; every written value goes through :func:`to_si`; every refusal is a
:class:`ParameterError` (or a subclass) naming the file, the key and what is allowed.  The rules
(docs/keys.md):

- numbers: a quantity string (``"13.8 MPa"``) is converted with pint (:mod:`hydrorig.units`);
  a bare number is SI; a bare number written as text (``--set load.backpressure=5.18``) is SI
  too, with a :class:`BareNumberWarning` saying which unit it was read in; keys that
  ``require_unit`` (controller gains) refuse bare numbers;
- booleans: TOML ``true``/``false`` or the text ``yes``/``no``, ``true``/``false``,
  ``on``/``off`` in any case (:func:`read_bool`);
- lists: a TOML list, or text: ``"[a, b]"`` (a TOML list as text) or ``"a,b"``;
- ranges: ``lo``/``hi``, closed unless ``lo_open``/``hi_open``, shown in the key's display unit.

This module imports nothing of hydrorig but :mod:`hydrorig.units`.
"""

from __future__ import annotations

import difflib
import math
import re
import tomllib
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from ..units import UnitError, from_si, parse_quantity
from ..units import to_si as _units_to_si

__all__ = [
    "Key",
    "ParameterError",
    "BareNumberWarning",
    "to_si",
    "read_bool",
    "TRUE_WORDS",
    "FALSE_WORDS",
    "suggest",
    "register",
    "lookup",
    "registered",
    "range_text",
    "shown",
    "read_toml",
    "flatten_keys",
]

#: the words read as true and as false (any case), besides TOML's ``true`` and ``false``
TRUE_WORDS = ("true", "yes", "on")
FALSE_WORDS = ("false", "no", "off")


class ParameterError(ValueError):
    """A file, key or value that cannot be used: ``(source, key, problem, allowed)``.

    The base of every input error of hydrorig (``ScenarioError``, ``ExperimentError``,
    ``SweepError``, ``CalibrationError``): the CLI reports any of them as one line.  ``key`` is
    ``"-"`` for a problem of the whole file (not found, not TOML); the message then names no key.
    """

    def __init__(self, source: str, key: str, problem: str, allowed: str = ""):
        self.source, self.key, self.problem, self.allowed = source, key, problem, allowed
        msg = f"{source}: key '{key}': {problem}" if key and key != "-" else f"{source}: {problem}"
        if allowed:
            msg += f" (allowed: {allowed})"
        super().__init__(msg)

    def __reduce__(self) -> tuple[type, tuple[str, str, str, str]]:
        return type(self), (self.source, self.key, self.problem, self.allowed)


class BareNumberWarning(UserWarning):
    """A bare number written as text for a key with a unit: read as SI (docs/keys.md)."""


@dataclass(frozen=True)
class Key:
    """What one dotted key holds.

    ``unit``: the SI unit values are converted to (``""``: a plain number); ``edge_unit``: the
    unit shown to users (tables, errors; :attr:`display_unit`).  ``lo``/``hi``: bounds, closed
    unless ``lo_open``/``hi_open``.  ``integer``: whole numbers only.  ``choices``: one of these
    texts.  ``boolean``: true/false by :func:`read_bool`, stored as ``bool`` or, with
    ``bool_text``, as the text ``bool_text[0]`` (true) / ``bool_text[1]`` (false).
    ``require_unit``: bare numbers refused (controller gains, docs/conventions.md, units).
    ``is_list``: a list of such values (at least ``min_items``); ``text``: free text.
    ``example``: a written value shown in hints (lists: items separated by commas).
    """

    key: str
    unit: str = ""
    symbol: str = "-"
    meaning: str = ""
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    choices: tuple[str, ...] = ()
    require_unit: bool = False
    edge_unit: str = ""
    hi_open: bool = False
    integer: bool = False
    boolean: bool = False
    bool_text: tuple[str, ...] = ()
    is_list: bool = False
    text: bool = False
    min_items: int = 1
    example: str = ""

    @property
    def display_unit(self) -> str:
        """The unit shown to users: ``edge_unit``, else the SI ``unit``."""
        return self.edge_unit or self.unit

    @property
    def kind(self) -> str:
        """``text``, ``bool``, ``choice``, ``int`` or ``num`` (of one item, for a list)."""
        if self.text:
            return "text"
        if self.boolean:
            return "bool"
        if self.choices:
            return "choice"
        if self.integer:
            return "int"
        return "num"

    @property
    def numeric(self) -> bool:
        """Whether the key holds a number (a whole one or not)."""
        return self.kind in ("int", "num")

    def contains(self, x: float) -> bool:
        """Whether the SI value ``x`` lies in the key's range."""
        lo_ok = x > self.lo if self.lo_open else x >= self.lo
        hi_ok = x < self.hi if self.hi_open else x <= self.hi
        return lo_ok and hi_ok

    def allowed(self) -> str:
        """What the key accepts, in words (the ``allowed`` part of its errors)."""
        k = self.kind
        if k == "text":
            one = "text"
        elif k == "choice":
            one = "one of " + ", ".join(repr(c) for c in self.choices)
        elif k == "bool":
            one = "true or false (or yes/no, on/off, any case)"
        else:
            one = range_text(self) + (" written with its unit" if self.require_unit else "")
        if not self.is_list:
            return one
        return f"a list, each item {one}: {self.list_syntax()}"

    def list_syntax(self) -> str:
        """How a list is written: in a file (TOML) and with ``--set`` (comma-separated)."""
        ex = self.example or (f"1 {self.display_unit}, 2 {self.display_unit}" if self.display_unit else "1, 2")
        items = [x.strip() for x in ex.split(",")]
        toml = "[" + ", ".join(f'"{x}"' for x in items) + "]"
        return f'{toml} in a file, --set {self.key}="{",".join(items)}" on the command line'


def range_text(key: Key) -> str:
    """The range of a numeric key in its display unit: ``a value in [5, 25] deg``,
    ``a finite value > 0 GPa``, ``a whole number in [1, 99]``."""
    u = key.display_unit

    def f(v: float) -> str:
        if key.integer and float(v).is_integer():
            return str(int(v))
        if u and key.unit and u != key.unit:
            v = from_si(v, u, key.unit)
        return f"{v:.6g}"

    lo_f, hi_f = math.isfinite(key.lo), math.isfinite(key.hi)
    noun = "a whole number" if key.integer else ("a value" if lo_f and hi_f else "a finite value")
    if lo_f and hi_f:
        s = f"{noun} in {'(' if key.lo_open else '['}{f(key.lo)}, {f(key.hi)}{')' if key.hi_open else ']'}"
    elif lo_f:
        s = f"{noun} {'>' if key.lo_open else '>='} {f(key.lo)}"
    elif hi_f:
        s = f"{noun} {'<' if key.hi_open else '<='} {f(key.hi)}"
    else:
        s = noun
    return f"{s} {u}" if u else s


def shown(key: Key, x: float) -> str:
    """The SI value ``x`` of ``key`` in its display unit, e.g. ``'20 deg'`` (a text as it is)."""
    u = key.display_unit
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    if u and key.unit and u != key.unit:
        return f"{from_si(float(x), u, key.unit):.6g} {u}"
    return f"{x:.6g} {u}".strip()


def read_bool(value: Any) -> bool | None:
    """The one boolean rule for ``value``: TOML ``true``/``false``, or the text ``yes``/``no``,
    ``true``/``false``, ``on``/``off`` in any case; anything else gives ``None``."""
    if isinstance(value, bool):
        return value
    if isinstance(value, str):
        s = value.strip().lower()
        if s in TRUE_WORDS:
            return True
        if s in FALSE_WORDS:
            return False
    return None


_NONFINITE = re.compile(r"^\s*([+-]?(?:inf(?:inity)?|nan))\b\s*(.*)$", re.I)


def _fail(
    error: type[ParameterError], where: str, name: str, problem: str, key: Key, units: bool = False
) -> ParameterError:
    """The error for one value (or one item of a list) of ``key``: what is allowed, in words
    (``units``: the unit it converts to first); for a list, how a list is written."""
    one = replace(key, is_list=False)
    text = _unit_allowed(one) if units else one.allowed()
    if key.is_list:
        text = f"each item {text}; a list: {key.list_syntax()}"
    return error(where, name, problem, text)


def _number(value: Any, key: Key, where: str, name: str, error: type[ParameterError]) -> tuple[float, str]:
    """(SI value, unit as written: '' for a bare number) of one numeric item."""
    what = "a whole number" if key.integer else "a number or a quantity"
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise _fail(error, where, name, f"expected {what}, got {value!r}", key)
    si = key.unit or "dimensionless"
    if not isinstance(value, str):
        if key.require_unit:
            raise _fail(error, where, name, _bare_refused(value, key), key, units=True)
        return float(value), ""
    m = _NONFINITE.match(value)
    if m:
        x, unit = float(m.group(1)), m.group(2).strip()
        if unit:
            try:
                _units_to_si(f"1 {unit}", si)
            except UnitError as exc:
                raise _fail(error, where, name, str(exc), key, units=True) from None
        return x, unit
    try:
        num, unit = parse_quantity(value)
    except UnitError as exc:
        raise _fail(error, where, name, str(exc), key, units=True) from None
    if not unit:
        if key.require_unit:
            raise _fail(error, where, name, _bare_refused(value, key), key, units=True)
        if key.unit:
            warnings.warn(
                BareNumberWarning(
                    f"{name} = {value.strip()!r} has no unit: read as {num:g} {key.unit} (SI); write its unit, "
                    f'e.g. "{value.strip()} {key.display_unit}"'
                ),
                stacklevel=4,
            )
        return num, ""
    try:
        return _units_to_si(value, si), unit
    except UnitError as exc:
        raise _fail(error, where, name, str(exc), key, units=True) from None


def _bare_refused(value: Any, key: Key) -> str:
    v = value.strip() if isinstance(value, str) else value
    return f'a bare number ({v!r}) is not allowed here: write it with its unit, e.g. "{v} {key.display_unit}"'


def _unit_allowed(key: Key) -> str:
    """``a quantity convertible to Pa: a value in [0, 20.7] MPa`` (the range where there is one)."""
    conv = f"a quantity convertible to {key.unit}" if key.unit else "a plain number"
    if key.require_unit:
        conv += " written with its unit"
    bounded = math.isfinite(key.lo) or math.isfinite(key.hi)
    return f"{conv}: {range_text(key)}" if bounded else conv


def _scalar(value: Any, key: Key, where: str, name: str, error: type[ParameterError], check_range: bool) -> Any:
    k = key.kind
    if k == "text":
        if not isinstance(value, str):
            raise _fail(error, where, name, f"expected text, got {value!r}", key)
        return value
    if k == "bool":
        b = read_bool(value)
        if b is None:
            raise _fail(error, where, name, f"expected true or false, got {value!r}", key)
        if key.bool_text:
            return key.bool_text[0] if b else key.bool_text[1]
        return b
    if k == "choice":
        if not isinstance(value, str) or value not in key.choices:
            raise _fail(error, where, name, f"value {value!r} is not a valid choice", key)
        return value
    x, unit = _number(value, key, where, name, error)
    if not math.isfinite(x):
        raise _fail(error, where, name, f"value {value!r} is not finite", key)
    if key.integer:
        if not float(x).is_integer():
            raise _fail(error, where, name, f"expected a whole number, got {value!r}", key)
        x = int(x)
    if check_range and not key.contains(x):
        raise _fail(error, where, name, f"value {_written(value, unit, key, x)} is out of range", key)
    return x


def _written(value: Any, unit: str, key: Key, x: float) -> str:
    """The value as written, with its display-unit equivalent where that differs."""
    du = key.display_unit
    if isinstance(value, str):
        text = repr(value.strip())
        if du and unit != du and (unit or key.unit != du):
            text += f" = {shown(key, x)}"
        return text
    v = f"{value:.6g}" if isinstance(value, float) else repr(value)
    if key.unit and du and du != key.unit:
        return f"{v} {key.unit} = {shown(key, x)}"
    return f"{v} {key.unit}".rstrip()


def _items(value: Any, key: Key, where: str, name: str, error: type[ParameterError]) -> list:
    if isinstance(value, (list, tuple)):
        items = list(value)
    elif isinstance(value, str):
        s = value.strip()
        if s.startswith("[") and s.endswith("]"):
            try:
                items = tomllib.loads("v = " + s)["v"]
            except tomllib.TOMLDecodeError:  # a shell ate the quotes: [40 rad/s,100 rad/s]
                items = [p.strip().strip('"').strip("'") for p in s[1:-1].split(",") if p.strip()]
        elif s.startswith("[") or s.endswith("]"):
            raise error(
                where, name, f"cannot read the list {value!r} (unbalanced brackets)", "a list: " + key.list_syntax()
            )
        else:
            items = [p.strip() for p in s.replace(";", ",").split(",") if p.strip()]
    else:
        raise error(where, name, f"expected a list, got {value!r}", key.allowed())
    if len(items) < key.min_items:
        raise error(
            where,
            name,
            "expected a non-empty list" if key.min_items == 1 else f"expected at least {key.min_items} items",
            key.allowed(),
        )
    return items


def to_si(
    value: Any,
    key_spec: Key,
    where: str,
    *,
    error: type[ParameterError] = ParameterError,
    name: str | None = None,
    check_range: bool = True,
) -> Any:
    """The one converter: a written value of ``key_spec`` -> SI (float, int, bool, text or tuple).

    ``where`` names the file (or ``--set``, ``override``); ``name`` is the key as the error
    shows it (default ``key_spec.key``; e.g. ``axes.load.backpressure``); ``error`` is the
    :class:`ParameterError` subclass raised.  ``check_range=False`` converts without the range
    check (sweep files check ranges when a run is built).

    Raises
    ------
    ParameterError
        ``error(where, name, problem, allowed)``: wrong type, unknown or wrong unit, bare
        number where a unit is required, not finite, out of range, not a whole number, not
        a valid choice, not a boolean.
    """
    name = name or key_spec.key
    if key_spec.is_list:
        items = _items(value, key_spec, where, name, error)
        return tuple(_scalar(x, key_spec, where, name, error, check_range) for x in items)
    return _scalar(value, key_spec, where, name, error, check_range)


# ----------------------------------------------------------------------------- suggestions
def suggest(
    name: str,
    names: Iterable[str],
    *,
    fallback: str | None = None,
    n: int = 3,
    cutoff: float = 0.6,
    sections: bool = True,
) -> str:
    """The one "did you mean" text (difflib) for ``name`` among ``names``: up to ``n`` close
    names (similarity at least ``cutoff``, 0 to 1), else (``sections``) the keys of the same
    ``[section]``, else ``fallback`` (default: the sections, or the names)."""
    names = list(dict.fromkeys(names))
    close = difflib.get_close_matches(name, names, n=n, cutoff=cutoff)
    if close:
        return "did you mean " + " or ".join(repr(c) for c in close) + "?"
    if sections and "." in name:
        section = name.split(".")[0]
        same = [k for k in names if k.startswith(section + ".")]
        if same:
            return f"keys of [{section}]: " + ", ".join(same)
    if fallback is not None:
        return fallback
    section_names = sorted({k.split(".")[0] for k in names})
    return "sections: " + ", ".join(section_names) if any("." in k for k in names) else "one of " + ", ".join(names)


# ----------------------------------------------------------------------------- registry
_REGISTRY: dict[str, Key] = {}
_FAMILY: dict[str, str] = {}


def register(keys: Iterable[Key], family: str) -> None:
    """Declare ``keys`` as keys of ``family`` (``"parameter"``, ``"scenario"``)."""
    for k in keys:
        if k.key in _REGISTRY and _FAMILY[k.key] != family:
            raise RuntimeError(f"key {k.key!r} is declared by both {_FAMILY[k.key]} and {family}")
        _REGISTRY[k.key] = k
        _FAMILY[k.key] = family


def lookup(name: str) -> Key | None:
    """The registered :class:`Key` of a dotted name (scenario or parameter key), or None."""
    return _REGISTRY.get(name)


def registered(family: str | None = None) -> dict[str, Key]:
    """Every registered key (of ``family``), in declaration order."""
    return {k: v for k, v in _REGISTRY.items() if family is None or _FAMILY[k] == family}


# ----------------------------------------------------------------------------- files
def read_toml(
    path: str | Path, label: str, allowed: str, error: type[ParameterError] = ParameterError, *, text: bool = False
) -> Any:
    """Parse the TOML file at ``path``; a missing, unreadable, binary or malformed file raises ONE ``error``
    naming ``label`` (``allowed`` says what the caller accepts instead).  With ``text``:
    ``(data, the file's text)``."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise error(label, "-", "file not found", allowed) from None
    except IsADirectoryError:
        raise error(label, "-", "is a folder, not a TOML file", allowed) from None
    except PermissionError:
        raise error(label, "-", "cannot be read (permission denied)", allowed) from None
    except OSError as exc:
        raise error(label, "-", f"cannot be read ({exc.strerror or exc})", allowed) from None
    try:
        s = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise error(label, "-", "not a text file (it is not UTF-8: a binary file?)", allowed) from None
    if "\x00" in s:
        raise error(label, "-", "not a text file (it holds NUL bytes: a binary file?)", allowed)
    try:
        data = tomllib.loads(s)
    except tomllib.TOMLDecodeError as exc:
        raise error(label, "-", f"not valid TOML: {exc}") from None
    return (data, s) if text else data


#: the fields of a value table: the value and its source (an identification's fragment adds its
#: 95 % confidence interval and standard error, hydrorig.identify.result)
VALUE_FIELDS = ("value", "source", "ci95", "stderr")
_VALUE_ALLOWED = 'the fields value, source (identified fragments: also ci95, stderr): { value = "...", source = "..." }'


def parse_assignments(items: Iterable[str] | None) -> dict[str, str]:
    """``items`` ``["load.backpressure=6.9 MPa", ...]`` -> dict; values stay strings (units allowed; a list
    comma-separated or as a TOML list, read by the key's converter).  An item without ``=`` is a
    ValueError with the ``--set`` message (the CLI's option, the dashboard's overrides box)."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f'--set {item!r}: expected KEY=VALUE, e.g. load.backpressure="6.9 MPa"')
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip().strip('"').strip("'")
    return out


def flatten_keys(
    data: Mapping[str, Any], where: str, *, error: type[ParameterError] = ParameterError, unwrap: bool = False
) -> dict[str, Any]:
    """``[section] leaf = ...`` tables -> ``{"section.leaf": value}`` (every key is two names).

    A leaf that is a table is a value table ``{ value = ..., source = ... }`` (:data:`VALUE_FIELDS`): another field is
    refused (with a suggestion), a table without ``value`` is reported as missing ``value``.
    With ``unwrap`` the leaf is the table's value, else the table itself.  Errors are ``error``
    naming ``where``."""
    out: dict[str, Any] = {}
    for sec, tab in data.items():
        if not isinstance(tab, Mapping):
            out[str(sec)] = tab
            continue
        for leaf, v in tab.items():
            name = f"{sec}.{leaf}"
            if isinstance(v, Mapping):
                bad = [f for f in v if f not in VALUE_FIELDS]
                if bad:
                    hint = suggest(bad[0], VALUE_FIELDS, n=1, sections=False, fallback="")
                    raise error(
                        where,
                        name,
                        f"unknown field {bad[0]!r} in the value table" + (f" ({hint})" if hint else ""),
                        _VALUE_ALLOWED,
                    )
                if "value" not in v:
                    raise error(where, name, "missing 'value' in the value table", _VALUE_ALLOWED)
                out[name] = v["value"] if unwrap else dict(v)
            else:
                out[name] = v
    return out
