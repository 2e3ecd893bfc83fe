"""The result table's columns and their units (one row per control sample).

The standard columns are the same for every circuit (0 where a circuit has no such part), so
that analyses and files compose; a circuit's ``[record]`` table may add its own after them.
The two angle columns are in degrees (the thesis's unit), everything else SI.
"""

RESULT_COLUMNS = (
    "t_s",
    "swash_deg",
    "swash_cmd_deg",
    "dc_current_A",
    "pump_pressure_Pa",
    "motor_speed_rad_s",
    "speed_cmd_rad_s",
    "pump_flow_m3_s",
    "motor_flow_m3_s",
    "bypass_flow_m3_s",
    "leak_flow_m3_s",
    "relief_flow_m3_s",
    "cavitation_flow_m3_s",
    "valve_cmd",
)
EXTRA_COLUMNS = (
    "dc_cmd_V",
    "valve_spool_m3_s",
    "swash_rate_rad_s",
    "motor_angle_rad",
    "bypass_integrator_V",
    "motor_speed_meas_rad_s",
)
STANDARD = RESULT_COLUMNS + EXTRA_COLUMNS

_SUFFIX_UNITS = (
    ("_deg", "deg"),
    ("_rad_s", "rad/s"),
    ("_rad", "rad"),
    ("_Pa", "Pa"),
    ("_m3_s", "m^3/s"),
    ("_m3", "m^3"),
    ("_A", "A"),
    ("_V", "V"),
    ("_s", "s"),
)


def unit_of(column: str) -> str:
    """The unit a column's name states (``motor_speed_rad_s`` -> ``rad/s``); ``valve_cmd`` is V."""
    if column == "valve_cmd":
        return "V"
    for suf, unit in _SUFFIX_UNITS:
        if column.endswith(suf):
            return unit
    return ""


def columns_for(record: dict) -> tuple[str, ...]:
    """The standard columns, then a circuit's own [record] columns."""
    return STANDARD + tuple(c for c in record if c not in STANDARD)
