"""The one key schema of hydrorig (docs/keys.md): keys, the converter, the boolean rule, the
suggester, the error family and the relations between keys.

A floor below parameters, scenarios, experiments, sweeps and calibration: it imports nothing of
hydrorig but :mod:`hydrorig.units`.
"""

from .keys import (
    FALSE_WORDS,
    TRUE_WORDS,
    BareNumberWarning,
    Key,
    ParameterError,
    flatten_keys,
    lookup,
    parse_assignments,
    range_text,
    read_bool,
    read_toml,
    register,
    registered,
    shown,
    suggest,
    to_si,
)
from .relations import PARAMETER_RELATIONS, SCENARIO_RELATIONS, Relation, check_relations, max_motor_speed

__all__ = [
    "FALSE_WORDS",
    "TRUE_WORDS",
    "BareNumberWarning",
    "Key",
    "parse_assignments",
    "ParameterError",
    "flatten_keys",
    "lookup",
    "range_text",
    "read_bool",
    "read_toml",
    "register",
    "registered",
    "shown",
    "suggest",
    "to_si",
    "PARAMETER_RELATIONS",
    "SCENARIO_RELATIONS",
    "Relation",
    "check_relations",
    "max_motor_speed",
]
