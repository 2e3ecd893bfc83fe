"""The runner's procedures: one function per kind of thesis test, each with the keys its
experiment files may use.

=======================  ==============================================================
procedure                experiments
=======================  ==============================================================
model-constants          model-constants (Eq B.6, Appendix C)
critical-gain            critical-gain-sweep (Section 3.1, Tables 3.1-3.3, Eqs 3.1-3.4)
ramp-tracking            pump-steady-ramp (Section 3.3.2, Figure 3.6)
step-response            pump-step, servo-valve-step, proof-of-concept, constant-load-campaign
disturbance-rejection    bypass-controller-comparison (Section 4.3, Figures 4.6-4.10)
ripple-spectrum          ripple-spectrum (Section 5.2.3, Figures 5.9, 5.10)
inertial-redesign        inertial-load-campaign (Section 5.3, Figures 5.11-5.13)
=======================  ==============================================================
"""

from __future__ import annotations

from . import critical_gain, disturbance, inertial, model, ramp, spectrum, step
from .base import Procedure

#: name -> Procedure
PROCEDURES: dict[str, Procedure] = {
    p.name: p
    for p in (
        model.PROCEDURE,
        critical_gain.PROCEDURE,
        ramp.PROCEDURE,
        step.PROCEDURE,
        disturbance.PROCEDURE,
        spectrum.PROCEDURE,
        inertial.PROCEDURE,
    )
}

__all__ = ["Procedure", "PROCEDURES"]
