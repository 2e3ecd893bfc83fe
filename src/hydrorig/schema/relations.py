"""Relations between keys: a value that is fine alone but not with another (docs/keys.md).

Each :class:`Relation` reads SI values by dotted key (a parameter set's values and a scenario's,
together) and gives ONE error naming both keys.  The reported key is the first of the relation's
keys that the user gave (a ``--set``, an override), else its first key.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

from .keys import ParameterError, lookup, shown

__all__ = ["Relation", "PARAMETER_RELATIONS", "SCENARIO_RELATIONS", "check_relations", "max_motor_speed"]


@dataclass(frozen=True)
class Relation:
    """``keys`` must satisfy ``rule`` (in words, the ``allowed`` of the error); ``problem``
    returns what is wrong (naming the keys and their values) or None."""

    keys: tuple[str, ...]
    rule: str | Callable[[Mapping[str, Any]], str]
    problem: Callable[[Mapping[str, Any]], str | None]


def _v(values: Mapping[str, Any], key: str) -> str:
    """``key = value`` in the key's display unit (just ``key`` for a value that is not a number,
    e.g. a symbol when the FMU export traces the rules)."""
    x, k = values[key], lookup(key)
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return key
    return f"{key} = {shown(k, x) if k is not None else x}"


def _stops(v: Mapping[str, Any]) -> str | None:
    if v["swashplate.min_angle"] >= v["swashplate.max_angle"]:
        return (
            f"the maximum stop must exceed the minimum stop: {_v(v, 'swashplate.max_angle')}, "
            f"{_v(v, 'swashplate.min_angle')}"
        )
    return None


def _pilot(v: Mapping[str, Any]) -> str | None:
    if v["servo_valve.pilot_min_pressure"] >= v["servo_valve.pilot_full_pressure"]:
        return (
            f"must exceed pilot_min_pressure: {_v(v, 'servo_valve.pilot_full_pressure')}, "
            f"{_v(v, 'servo_valve.pilot_min_pressure')}"
        )
    return None


#: relations within a parameter set
PARAMETER_RELATIONS: tuple[Relation, ...] = (
    Relation(("swashplate.max_angle", "swashplate.min_angle"), "swashplate.max_angle > swashplate.min_angle", _stops),
    Relation(
        ("servo_valve.pilot_full_pressure", "servo_valve.pilot_min_pressure"),
        "servo_valve.pilot_full_pressure > servo_valve.pilot_min_pressure",
        _pilot,
    ),
)


def _below_rv1(key: str) -> Callable[[Mapping[str, Any]], str | None]:
    def check(v: Mapping[str, Any]) -> str | None:
        if v[key] > 0.0 and v[key] >= v["relief.rv1_setting"]:
            return f"{_v(v, key)} is not below {_v(v, 'relief.rv1_setting')}: RV1, the safety relief, would open first"
        return None

    return check


def max_motor_speed(v: Mapping[str, Any]) -> float:
    """The fastest motor speed the pump can hold [rad/s] for the values ``v`` (dotted key -> SI
    value): its flow at full stroke less the
    leakage at the load pressure, over the motor displacement,
    ``(K_p tan(theta_max) - (C_tp + C_m) P_load) / D_m`` with ``K_p = omega_p N A_p R_p / pi``
    (Eq B.13, B.15, D.6)."""
    kp = v["pump.speed"] * v["pump.n_pistons"] * v["pump.piston_area"] * v["pump.pitch_radius"] / math.pi
    leak = (v["pump.leakage"] + v["hydraulic_motor.leakage"]) * max(v.get("load.backpressure", 0.0), 0.0)
    return (kp * math.tan(v["swashplate.max_angle"]) - leak) / v["hydraulic_motor.displacement"]


def _speed(v: Mapping[str, Any]) -> str | None:
    if v.get("command.quantity") != "speed":
        return None
    top = max(v["command.values"]) + abs(v.get("command.sine_amplitude", 0.0))
    lim = max_motor_speed(v)
    if top > lim * (1 + 1e-12):
        return (
            f"speed command {top:.6g} rad/s is above what the pump can deliver, {lim:.4g} rad/s "
            f"(its flow at {_v(v, 'swashplate.max_angle')} with {_v(v, 'pump.speed')}, less the leakage at "
            f"{_v(v, 'load.backpressure')}, over {_v(v, 'hydraulic_motor.displacement')})"
        )
    return None


def _speed_rule(v: Mapping[str, Any]) -> str:
    return (
        f"command.values <= {max_motor_speed(v):.4g} rad/s with this set: (K_p tan(swashplate.max_angle) - "
        "(pump.leakage + hydraulic_motor.leakage) load.backpressure) / hydraulic_motor.displacement, "
        "K_p = pump.speed pump.n_pistons pump.piston_area pump.pitch_radius / pi"
    )


def _angles(v: Mapping[str, Any]) -> str | None:
    if v.get("command.quantity") != "angle":
        return None
    lo, hi = v["swashplate.min_angle"], v["swashplate.max_angle"]
    for x in v["command.values"]:
        if x < lo - 1e-12 or x > hi + 1e-12:
            return (
                f"angle {math.degrees(x):.3g} deg is outside the stops "
                f"({_v(v, 'swashplate.min_angle')}, {_v(v, 'swashplate.max_angle')})"
            )
    return None


def _times(v: Mapping[str, Any]) -> str | None:
    """A change of the command that the run never reaches: a step at or after the end, or a
    ramp (linear interpolation) that starts at or after it."""
    d = v["scenario.duration"]
    ts, vs = v["command.times"], v["command.values"]
    linear = v.get("command.interpolation") == "linear"
    for i in range(1, min(len(ts), len(vs))):
        start = ts[i - 1] if linear else ts[i]
        if vs[i] != vs[i - 1] and start >= d:
            return (
                f"the run ends at {d:g} s, before the command changes at {start:g} s "
                f"(command.times = [{', '.join(f'{t:g}' for t in ts)}] s, {_v(v, 'scenario.duration')})"
            )
    return None


def _sine(v: Mapping[str, Any]) -> str | None:
    if v.get("command.sine_amplitude", 0.0) != 0.0 and v["command.sine_start"] >= v["scenario.duration"]:
        return (
            f"the sine starts at {v['command.sine_start']:g} s, not before the end of the run "
            f"({_v(v, 'scenario.duration')})"
        )
    return None


#: relations of a scenario (its keys and its parameter set's); ``command.quantity`` (set by the
#: scenario builder) says what the command values are: ``speed`` (a motor speed the pump must
#: deliver), ``angle`` (a swashplate angle), or anything else (no relation)
SCENARIO_RELATIONS: tuple[Relation, ...] = (
    Relation(
        ("scenario.duration", "command.times"),
        "every change of the command before the end of the run: a step's time < scenario.duration "
        "(a ramp's start, with linear interpolation)",
        _times,
    ),
    Relation(("command.sine_start", "scenario.duration"), "command.sine_start < scenario.duration", _sine),
    Relation(
        ("load.backpressure", "relief.rv1_setting"),
        "load.backpressure < relief.rv1_setting",
        _below_rv1("load.backpressure"),
    ),
    Relation(
        ("bench.relief_setting", "relief.rv1_setting"),
        "bench.relief_setting < relief.rv1_setting",
        _below_rv1("bench.relief_setting"),
    ),
    Relation(
        ("command.values", "swashplate.min_angle", "swashplate.max_angle"),
        "swashplate.min_angle <= command.values <= swashplate.max_angle",
        _angles,
    ),
    Relation(
        ("command.values", "pump.speed", "swashplate.max_angle", "hydraulic_motor.displacement", "load.backpressure"),
        _speed_rule,
        _speed,
    ),
)


def check_relations(
    values: Mapping[str, Any],
    where: str,
    relations: Iterable[Relation],
    *,
    given: Iterable[str] = (),
    error: type[ParameterError] = ParameterError,
) -> None:
    """Raise ONE ``error`` for the first of ``relations`` that ``values`` (dotted key -> SI value)
    break, naming ``where`` and the key at fault: one of ``given`` (the keys the user wrote)
    if it is among the relation's keys, else its first."""
    given = set(given)
    for r in relations:
        try:
            p = r.problem(values)
        except KeyError:  # a key this circuit does not have
            continue
        if p:
            key = next((k for k in r.keys if k in given), r.keys[0])
            raise error(where, key, p, r.rule(values) if callable(r.rule) else r.rule)
