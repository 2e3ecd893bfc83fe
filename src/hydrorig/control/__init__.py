"""Controllers the rig ran at 1 kHz: discrete PID (Eq 2.6), the pressure-scheduled
swashplate PID (Eqs 3.2-3.4), the D.10 feedforward, and the bypass PID with its
resettable integrator and one-sided signal conditioner (Figures 4.5, 4.9)."""

from .schedule import scheduled_gains
from .feedforward import angle_for_speed

__all__ = ["scheduled_gains", "angle_for_speed"]
