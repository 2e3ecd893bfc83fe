"""The dotted keys a sweep may vary: scenario keys (``load.backpressure``) and parameter-set
keys (``fluid.bulk_modulus``), one syntax, with their kind, SI unit and allowed choices.

Values are converted to SI when the sweep file is read, by the one converter
(:func:`hydrorig.schema.to_si`: unit and choice errors are errors of the file); range and
combination checks happen when a run is built, so an out-of-range value is a failed run that is
recorded, not a failed sweep.  :func:`check_runs` (``hydrorig sweep --dry-run``) builds every
run without running it and gives the same errors.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ..params import SPECS
from ..scenarios.loader import COMMAND_UNIT, Scenario, command_key
from ..scenarios.loader import SCENARIO_KEYS as _KEYS
from ..schema import Key, to_si
from ..schema import suggest as _suggest
from .errors import SweepError
from .worker import _error_text, build_scenario


@dataclass(frozen=True)
class KeyInfo:
    """What a dotted key holds: its :class:`hydrorig.schema.Key` (``spec``) and, for the sweep's
    tables, its kind and SI unit.

    kind: ``num`` (float, SI ``unit``), ``int``, ``bool``, ``choice`` (one of ``choices``),
    ``text`` or ``list`` (a list of floats in ``unit``, e.g. ``command.times``).
    """

    key: str
    kind: str
    unit: str = ""
    choices: tuple[str, ...] = ()
    require_unit: bool = False
    is_param: bool = False
    spec: Key | None = None

    @property
    def schema_key(self) -> Key:
        """The key the one converter reads values with (built from kind and unit if not given)."""
        if self.spec is not None:
            return self.spec
        return Key(
            self.key,
            self.unit,
            require_unit=self.require_unit,
            choices=self.choices,
            integer=self.kind == "int",
            boolean=self.kind == "bool",
            text=self.kind == "text",
            is_list=self.kind == "list",
        )

    def allowed(self) -> str:
        return self.schema_key.allowed()


def command_unit(base: Scenario) -> str:
    if base.circuit == "full" and base.command_kind in ("angle", "fixed-angle"):
        return "rad"
    return COMMAND_UNIT.get(base.circuit, "")


def _info(key: str, spec: Key, is_param: bool) -> KeyInfo:
    kind = "list" if spec.is_list else spec.kind
    return KeyInfo(key, kind, spec.unit if spec.numeric else "", tuple(spec.choices), spec.require_unit, is_param, spec)


def suggest(key: str) -> str:
    return _suggest(
        key,
        list(_KEYS) + list(SPECS),
        fallback="scenario keys ("
        + ", ".join(sorted({k.split(".")[0] for k in _KEYS}))
        + ") or parameter keys ("
        + ", ".join(sorted({k.split(".")[0] for k in SPECS}))
        + "), dotted, e.g. 'load.backpressure'",
    )


def key_info(where: str, key: str, base: Scenario, label: str | None = None) -> KeyInfo:
    """The :class:`KeyInfo` of ``key``; a :class:`SweepError` for an unknown key."""
    if key in SPECS:
        return _info(key, SPECS[key], True)
    if key in _KEYS:
        spec = _KEYS[key]
        if key in ("command.values", "command.sine_amplitude"):
            unit_key = "pump-relief" if command_unit(base) == "rad" else base.circuit
            spec = command_key(key, unit_key)
        return _info(key, spec, False)
    raise SweepError(where, label or key, "unknown key", suggest(key))


def written(raw: Any) -> str:
    """A value as the user wrote it, as text (TOML spelling for booleans)."""
    if isinstance(raw, bool):
        return "true" if raw else "false"
    if isinstance(raw, (list, tuple)):
        return "[" + ", ".join(written(x) for x in raw) + "]"
    return str(raw)


def convert(where: str, label: str, info: KeyInfo, raw: Any) -> Any:
    """``raw`` (as written) -> the SI value stored in the table (float, int, bool, str, tuple):
    the one converter, without the range check (a value out of range is a failed run)."""
    return to_si(raw, info.schema_key, where, error=SweepError, name=label, check_range=False)


def check_runs(spec) -> list[tuple[Any, str]]:
    """Build every run's scenario as a worker would (ranges, relations between keys), running
    nothing: ``(run, error text)`` of each run the real sweep would record as failed."""
    ctx = spec.context()
    bad = []
    for r in spec.runs():
        try:
            build_scenario(ctx, r.overrides, f"run {r.run_id}")
        except Exception as exc:  # noqa: BLE001 - reported as the real run records it
            bad.append((r, _error_text(exc)))
    return bad


def for_worker(info: KeyInfo, si: Any) -> Any:
    """The value handed to the scenario builder: SI numbers, except keys that require a unit."""
    if info.kind == "num" and info.require_unit:
        return f"{si!r} {info.unit}"
    if info.kind == "list":
        return list(si)
    return si
