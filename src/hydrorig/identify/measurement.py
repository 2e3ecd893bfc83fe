"""How the thesis measured, as a model: transducer scatter, the DAQ, and the torque motor.

The identification experiments (Appendix B.4, Section D.2) make their test data on the
virtual rig and then *measure* it the way the rig did (Appendix A), so that an
identification sees data like the thesis's:

- every analog signal goes through the NI PCI-6035E: 16-bit input over +-10 V
  (0.3 mV steps, A.1) with a +-0.015 V scatter (A.1.1);
- swashplate angle, RVIT R60D: 0.125 V/deg ("+-0.125 V corresponds to +-1 deg", A.2), scatter
  +-0.02 V after the adjustment to the 20-45 deg range (A.2);
- pressure, Sensotec Z/6415: 0-5 V for 0-20.7 MPa (3000 psi; the thesis gives the 0-5.5 V output
  range and a 0.5 % FS scatter, +-0.05 V, A.3);
- motor speed, Kearfott tachometer: scatter +-0.045 V (0.7 % FS, A.4), taken here as
  +-1.4 rad/s (an assumed 200 rad/s full scale);
- torque on the swashplate through the brush DC motor EC 070205004 (A.7): the current it
  draws, times its calibrated torque sensitivity 0.28 N m/A; the calibration's current
  scatter is +-0.15 A (+-0.042 N m);
- flow, Ramapo V-5 drag flow meter: +-0.15 GPM scatter (1.6 % FS, A.5).

A published "+-" scatter is read as +-2 standard deviations of white noise on each sample
(the figures of Appendix A show the scatter as a band).  Full-scale values the thesis does
not print are assumptions, stated above and in :data:`SENSORS`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["Sensor", "SENSORS", "Measurement", "BRUSH_MOTOR_KT", "DAQ_LSB"]

BRUSH_MOTOR_KT = 0.28  # N m/A, Appendix A.7
DAQ_LSB = 20.0 / 2**16  # V, 16-bit over +-10 V (Appendix A.1)
GPM = 3.785411784e-3 / 60.0


@dataclass(frozen=True)
class Sensor:
    """One transducer: SI quantity -> volts ``gain x + offset``, with a published scatter.

    ``gain`` [V per SI unit], ``offset`` [V], ``scatter`` [V] (the "+-" of Appendix A, read as
    2 sigma), ``source``: where the numbers come from.
    """

    name: str
    si_unit: str
    gain: float
    offset: float
    scatter: float
    source: str

    @property
    def sigma_si(self) -> float:
        """One standard deviation of the measurement noise in SI units."""
        return 0.5 * self.scatter / abs(self.gain)


SENSORS: dict[str, Sensor] = {
    "angle": Sensor(
        "angle",
        "rad",
        0.125 / math.radians(1.0),
        0.0,
        0.02,
        "Appendix A.2: RVIT R60D, 0.125 V/deg, scatter +-0.02 V in the adjusted 20-45 deg range",
    ),
    "pressure": Sensor(
        "pressure",
        "Pa",
        5.0 / 20.7e6,
        0.0,
        0.05,
        "Appendix A.3: Sensotec Z/6415, scatter +-0.05 V (0.5 % FS); 0-5 V for 0-20.7 MPa assumed",
    ),
    "speed": Sensor(
        "speed",
        "rad/s",
        6.43 / 200.0,
        0.0,
        0.045,
        "Appendix A.4: Kearfott tachometer, scatter +-0.045 V (0.7 % FS); 200 rad/s full scale assumed",
    ),
    "current": Sensor(
        "current",
        "A",
        0.5,
        0.0,
        0.075,
        "Appendix A.7: brush DC motor current, scatter +-0.15 A (0.5 V/A transducer assumed)",
    ),
    "flow": Sensor(
        "flow",
        "m^3/s",
        10.0 / (19e-3 / 60.0),
        0.0,
        0.15 * GPM * 10.0 / (19e-3 / 60.0),
        "Appendix A.5: Ramapo V-5 flow meter after its square-root amplifier, +-0.15 GPM (1.6 % FS); 10 V for 19 l/min assumed",
    ),
    "daq": Sensor("daq", "V", 1.0, 0.0, 0.015, "Appendix A.1.1: DAQ analog input, +-0.015 V scatter"),
}


@dataclass(frozen=True)
class Measurement:
    """The measuring chain of the identification experiments (seeded).

    ``measure(name, x)`` returns what the DAQ records of the SI signal ``x`` after the
    transducer ``SENSORS[name]`` and converts it back to SI with the nominal calibration.
    ``torque(T)`` measures a torque through the brush DC motor of Appendix A.7: the
    current ``T / kt_true`` is measured and multiplied by the calibrated ``kt_cal``.
    ``noise = False`` gives ideal sensors (for tests of the algorithms).
    """

    seed: int = 0
    noise: bool = True
    scale: float = 1.0  # multiplies every scatter (0: ideal, 1: Appendix A)
    kt_cal: float = BRUSH_MOTOR_KT  # N m/A used to turn the measured current into torque
    kt_true: float = BRUSH_MOTOR_KT  # N m/A of the motor itself (a calibration error if different)
    sensors: Mapping[str, Sensor] = field(default_factory=lambda: dict(SENSORS))

    def with_(self, **kw) -> Measurement:
        """A copy with the fields ``kw`` replaced."""
        return replace(self, **kw)

    def _rng(self, name: str) -> np.random.Generator:
        return np.random.default_rng([self.seed, sum(map(ord, name))])

    def measure(self, name: str, x: np.ndarray, *, salt: int = 0) -> np.ndarray:
        """The SI signal ``x`` as recorded through transducer ``name`` (gain, offset, scatter,
        16-bit DAQ) and converted back to SI with the nominal calibration; ``salt``: varies the
        noise between recordings of one seed."""
        s = self.sensors[name]
        x = np.asarray(x, float)
        if not self.noise or self.scale == 0.0:
            return x.copy()
        rng = np.random.default_rng([self.seed, sum(map(ord, name)), salt])
        v = s.gain * x + s.offset + rng.normal(0.0, 0.5 * s.scatter * self.scale, x.shape)
        v = np.round(v / DAQ_LSB) * DAQ_LSB  # 16-bit DAQ
        return (v - s.offset) / s.gain

    def torque(self, t_nm: np.ndarray, *, salt: int = 0) -> np.ndarray:
        """Torque measured through the brush DC motor (Appendix A.7) [N m]."""
        i = np.asarray(t_nm, float) / self.kt_true
        if self.noise and self.scale != 0.0:
            rng = np.random.default_rng([self.seed, 7, salt])
            i = i + rng.normal(0.0, 0.075 * self.scale, i.shape)  # +-0.15 A scatter (2 sigma)
        return self.kt_cal * i
