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

from collections.abc import Callable
from dataclasses import dataclass, field

from ..spec import Field


@dataclass(frozen=True)
class Procedure:
    """A procedure: its keys, its runner ``run(ctx)``, the number of progress steps it
    takes (``plan(exp)``) and an optional extra check of a loaded file (``validate(exp)``)."""

    name: str
    fields: dict[str, Field]
    run: Callable
    plan: Callable
    validate: Callable | None = None
    doc: str = field(default="", compare=False)


def _registry() -> dict[str, Procedure]:
    from . import critical_gain, disturbance, inertial, model, ramp, spectrum, step

    procs = [
        model.PROCEDURE,
        critical_gain.PROCEDURE,
        ramp.PROCEDURE,
        step.PROCEDURE,
        disturbance.PROCEDURE,
        spectrum.PROCEDURE,
        inertial.PROCEDURE,
    ]
    return {p.name: p for p in procs}


class _Lazy(dict):
    def _load(self):
        if not super().__len__():
            super().update(_registry())

    def __getitem__(self, k):
        self._load()
        return super().__getitem__(k)

    def __contains__(self, k):
        self._load()
        return super().__contains__(k)

    def __iter__(self):
        self._load()
        return super().__iter__()

    def __len__(self):
        self._load()
        return super().__len__()

    def keys(self):
        self._load()
        return super().keys()

    def items(self):
        self._load()
        return super().items()

    def values(self):
        self._load()
        return super().values()


#: name -> Procedure (loaded on first use)
PROCEDURES: dict[str, Procedure] = _Lazy()

__all__ = ["Procedure", "PROCEDURES"]
