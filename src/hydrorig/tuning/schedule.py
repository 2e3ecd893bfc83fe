"""Gain schedules over pump pressure (Section 3.2, Eqs 3.2-3.4) and their hand-off to the
swashplate controller.

Forms (P in MPa, gains in V/deg, V/(deg s), V s/deg, as the thesis prints them):

    K_p = a_p exp(b_p P)               (Eq 3.2)
    K_i = a_i exp(b_i P)               (Eq 3.3)
    K_d = c2 P^2 + c1 P + c0           (Eq 3.4)

The exponentials are fitted by least squares in log space (ln K = ln a + b P: what Excel's
exponential trend line does, and what gives Eqs 3.2-3.3 back from Table 3.3), the quadratic
by ordinary least squares.  The quadratic's coefficients are ill-conditioned (a small change
in the data moves c2, c1, c0 a lot while the curve barely changes), so schedules are compared
as curves at the design pressures (:func:`compare_curves`), not coefficient by coefficient.

A monotone table (log-linear interpolation of the designs, held outside their range) is
available for evaluation; the engine's swashplate controller runs the Eq 3.2-3.4 form only,
so :meth:`Schedule.overrides` exists for that form (a table-driven controller would need an
engine feature: a ``swash_controller.kind = "table"``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ..units import DEG, MPA
from .zn import Design, ziegler_nichols

__all__ = [
    "Schedule",
    "fit_schedule",
    "thesis_schedule",
    "schedule_from_pset",
    "compare_curves",
    "schedule_from_designs",
    "design_schedule",
]


@dataclass(frozen=True)
class Schedule:
    """Eqs 3.2-3.4 coefficients, thesis units (V/deg, V/(deg s), V s/deg; P in MPa)."""

    kp_a: float
    kp_b: float
    ki_a: float
    ki_b: float
    kd_c2: float
    kd_c1: float
    kd_c0: float
    pressures_MPa: tuple[float, ...] = ()
    source: str = ""

    def kp(self, p_mpa) -> np.ndarray:
        """Eq 3.2: K_p [V/deg] at the pump pressures ``p_mpa`` [MPa]."""
        return self.kp_a * np.exp(self.kp_b * np.asarray(p_mpa, float))

    def ki(self, p_mpa) -> np.ndarray:
        """Eq 3.3: K_i [V/(deg s)] at the pump pressures ``p_mpa`` [MPa]."""
        return self.ki_a * np.exp(self.ki_b * np.asarray(p_mpa, float))

    def kd(self, p_mpa) -> np.ndarray:
        """Eq 3.4: K_d [V s/deg] at the pump pressures ``p_mpa`` [MPa]."""
        x = np.asarray(p_mpa, float)
        return (self.kd_c2 * x + self.kd_c1) * x + self.kd_c0

    def gains(self, p_mpa) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(K_p, K_i, K_d) in V/deg, V/(deg s), V s/deg at pressures [MPa]."""
        return self.kp(p_mpa), self.ki(p_mpa), self.kd(p_mpa)

    def overrides(self) -> dict[str, str]:
        """Parameter-set overrides that hand this schedule to the swashplate controller, every
        coefficient with its unit (docs/conventions.md, units: a bare number is rejected)."""
        return {
            "swash_controller.kind": "scheduled",
            "swash_controller.kp_a": f"{self.kp_a:.6g} V/deg",
            "swash_controller.kp_b": f"{self.kp_b:.6g} 1/MPa",
            "swash_controller.ki_a": f"{self.ki_a:.6g} V/(deg*s)",
            "swash_controller.ki_b": f"{self.ki_b:.6g} 1/MPa",
            "swash_controller.kd_c2": f"{self.kd_c2:.6g} V*s/(deg*MPa^2)",
            "swash_controller.kd_c1": f"{self.kd_c1:.6g} V*s/(deg*MPa)",
            "swash_controller.kd_c0": f"{self.kd_c0:.6g} V*s/deg",
        }

    def apply(self, pset, name: str | None = None):
        """A parameter set with this schedule in its swashplate controller."""
        return pset.derive(
            self.overrides(), name=name or f"{pset.name}+schedule", source=self.source or "tuning schedule"
        )

    def toml(self) -> str:
        """The ``[swash_controller]`` table of a parameter-set file."""
        lines = ["[swash_controller]"]
        for k, v in self.overrides().items():
            lines.append(
                f'{k.split(".", 1)[1]} = {{ value = "{v}", source = "{self.source or "hydrorig tune schedule"}" }}'
            )
        return "\n".join(lines) + "\n"


def fit_schedule(
    p_mpa: Sequence[float] | np.ndarray,
    kp: Sequence[float] | np.ndarray,
    ki: Sequence[float] | np.ndarray,
    kd: Sequence[float] | np.ndarray,
    source: str = "",
) -> Schedule:
    """Fit Eqs 3.2-3.4 to designs at pressures [MPa] (gains in V/deg, V/(deg s), V s/deg).

    Needs at least 3 pressures (the quadratic); all K_p and K_i must be > 0.

    ``p_mpa``: the pressures [MPa]; ``kp`` [V/deg], ``ki`` [V/(deg s)], ``kd`` [V s/deg]: the
    designs' gains; ``source``: a note kept with the schedule.
    """
    x = np.asarray(p_mpa, float)
    p_, i_, d_ = (np.asarray(v, float) for v in (kp, ki, kd))
    if not (x.size == p_.size == i_.size == d_.size):
        raise ValueError("pressures and gains must have the same length")
    if x.size < 3:
        raise ValueError(f"{x.size} designs; the Eq 3.4 quadratic needs at least 3 pressures")
    if np.any(p_ <= 0) or np.any(i_ <= 0) or not np.all(np.isfinite(np.r_[p_, i_, d_])):
        raise ValueError("K_p and K_i must be finite and > 0 to fit the exponentials of Eqs 3.2-3.3")
    bp, lap = np.polyfit(x, np.log(p_), 1)
    bi, lai = np.polyfit(x, np.log(i_), 1)
    c2, c1, c0 = np.polyfit(x, d_, 2)
    return Schedule(
        float(np.exp(lap)),
        float(bp),
        float(np.exp(lai)),
        float(bi),
        float(c2),
        float(c1),
        float(c0),
        tuple(float(v) for v in x),
        source,
    )


def schedule_from_designs(designs: Iterable[Design], source: str = "") -> Schedule:
    """Fit Eqs 3.2-3.4 to PID designs in V/deg units whose ``pressure`` is in Pa.

    ``source``: a note kept with the schedule.
    """
    ds = list(designs)
    return fit_schedule(
        [d.pressure / MPA for d in ds], [d.kp for d in ds], [d.ki for d in ds], [d.kd for d in ds], source
    )


def thesis_schedule() -> Schedule:
    """Eqs 3.2-3.4 as printed."""
    return Schedule(0.0777, 0.142, 1.909, 0.251, 5.75e-6, -4.35e-5, 0.000943, source="Eqs 3.2-3.4")


def schedule_from_pset(pset) -> Schedule:
    """The schedule a parameter set's swashplate controller carries (converted to thesis units).

    ``pset``: the parameter set (its ``swash_controller.*`` coefficients, SI).
    """
    return Schedule(
        pset["swash_controller.kp_a"] * DEG,
        pset["swash_controller.kp_b"] * MPA,
        pset["swash_controller.ki_a"] * DEG,
        pset["swash_controller.ki_b"] * MPA,
        pset["swash_controller.kd_c2"] * DEG * MPA**2,
        pset["swash_controller.kd_c1"] * DEG * MPA,
        pset["swash_controller.kd_c0"] * DEG,
        source=f"parameter set {pset.name}",
    )


def compare_curves(a: Schedule, b: Schedule, p_mpa: Sequence[float]) -> dict[str, np.ndarray]:
    """Relative differences a/b - 1 of K_p, K_i and K_d at the pressures [MPa].

    ``a``, ``b``: the two schedules; ``p_mpa``: the pressures [MPa].
    """
    x = np.asarray(p_mpa, float)
    return {"kp": a.kp(x) / b.kp(x) - 1.0, "ki": a.ki(x) / b.ki(x) - 1.0, "kd": a.kd(x) / b.kd(x) - 1.0}


def table_interpolation(p_mpa: Sequence[float], gains: Sequence[float]):
    """A monotone-table schedule for one gain: log-linear interpolation in pressure, held
    constant outside the table; returns a function of P [MPa]."""
    x = np.asarray(p_mpa, float)
    g = np.asarray(gains, float)
    order = np.argsort(x)
    x, g = x[order], g[order]
    if np.any(g <= 0):
        raise ValueError("table gains must be > 0 for log-linear interpolation")
    lg = np.log(g)
    return lambda p: np.exp(np.interp(np.asarray(p, float), x, lg))


def design_schedule(critical: Iterable, kind: str = "pid", source: str = "") -> tuple[list[Design], Schedule]:
    """ZN designs (V/deg units) at each :class:`CriticalGain` of the swashplate loop and the
    Eq 3.2-3.4 fit through them.

    ``critical``: the :class:`CriticalGain` values (K_cr SI, pressure [Pa]); ``kind``: ``"p"``,
    ``"pi"`` or ``"pid"``; ``source``: a note kept with the schedule.
    """
    ds = [
        ziegler_nichols(c.kcr_deg, c.pcr, kind, c.pressure)
        for c in critical
        if math.isfinite(c.kcr) and math.isfinite(c.pcr)
    ]
    return ds, schedule_from_designs(ds, source)
