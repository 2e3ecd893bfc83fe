"""Controllers the rig ran at 1 kHz, each declared in its own module (control/declare.py):
discrete PID (Eq 2.6), the pressure-scheduled swashplate PID (Eqs 3.2-3.4), the bypass PIDs
with the resettable integrator and one-sided signal conditioner (Figures 4.5, 4.9), the valve
bench's flow PID, and the D.10 feedforward."""

from .declare import Controller, ControllerOptions, kinds, register
from .feedforward import angle_for_speed
from .schedule import scheduled_gains

__all__ = ["Controller", "ControllerOptions", "angle_for_speed", "kinds", "register", "scheduled_gains"]
