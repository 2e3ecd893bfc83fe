"""Identification of model parameters from test data (Appendices A, B.4, D.2); the
whole-circuit calibration against published or measured results is :mod:`hydrorig.calibration`.

Each procedure is two functions: one makes the test data on the virtual rig exactly as the
thesis ran the test (``*_test``), one identifies parameters from data -- simulated, or a rig
log in CSV or NI TDMS read through a column mapping (``identify_*``).  An identification
returns an :class:`Identification`: estimates with 95 % confidence intervals, provenance, a
fit-versus-data figure, and a TOML fragment loadable as an override on any set.

>>> from hydrorig import identify as idf
>>> logs = idf.friction_test("thesis")                          # doctest: +SKIP
>>> res = idf.identify_swashplate_friction(logs, figure="b6.png")   # doctest: +SKIP
>>> res["coulomb"].text()                                       # doctest: +SKIP
'0.36 N*m (95 % CI 0.357 to 0.363)'
>>> res.write("friction.toml")                                  # doctest: +SKIP

See docs/identify.md.
"""

from .measurement import BRUSH_MOTOR_KT, SENSORS, Measurement, Sensor
from .motor import MOTOR_FIELDS, identify_motor_friction, motor_friction_test
from .result import Estimate, Identification, IdentificationError, fragment_overrides, linear_regression
from .sensors import (
    SENSOR_KINDS,
    SensorCalibration,
    identify_sensor,
    load_sensor_calibrations,
    sensor_calibration_test,
    sensor_fragment,
)
from .swashplate import (
    DEFAULT_PRESSURES,
    DEFAULT_SPEEDS,
    FRICTION_FIELDS,
    friction_test,
    identify_pressure_torque,
    identify_swashplate_friction,
    pressure_torque_test,
)

__all__ = [
    "Measurement",
    "Sensor",
    "SENSORS",
    "BRUSH_MOTOR_KT",
    "Estimate",
    "Identification",
    "IdentificationError",
    "fragment_overrides",
    "linear_regression",
    "friction_test",
    "identify_swashplate_friction",
    "pressure_torque_test",
    "identify_pressure_torque",
    "motor_friction_test",
    "identify_motor_friction",
    "sensor_calibration_test",
    "identify_sensor",
    "sensor_fragment",
    "SENSOR_KINDS",
    "SensorCalibration",
    "load_sensor_calibrations",
    "FRICTION_FIELDS",
    "MOTOR_FIELDS",
    "DEFAULT_SPEEDS",
    "DEFAULT_PRESSURES",
]
