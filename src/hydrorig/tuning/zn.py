"""Ziegler-Nichols rules (second method, Section 2.5 Eqs 2.7-2.9; the P and PI variants of
Table 4.1).

From the critical gain K_cr and the critical period P_cr [s]:

=====  ===========  ===============  ================
rule   K_p          K_i              K_d
=====  ===========  ===============  ================
P      0.5 K_cr
PI     0.45 K_cr    0.54 K_cr/P_cr
PID    0.6 K_cr     1.2 K_cr/P_cr    0.075 K_cr P_cr     (Eqs 2.7-2.9)
=====  ===========  ===============  ================

Units follow K_cr's: V/deg in gives V/deg, V/(deg s), V s/deg; SI in gives SI.

Table 3.3 erratum (docs/conventions.md, errata): its "Period Time" column is 1/omega_cr (s/rad), so
P_cr = 2 pi x the listed value (:func:`pcr_from_table_3_3`).  Table 4.1 erratum: K_cr = 0.021
V/(rad/s), P_cr = 0.035 s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..params import thesis_table

__all__ = [
    "Design",
    "RULES",
    "ziegler_nichols",
    "zn_all",
    "pcr_from_table_3_3",
    "table_3_3_designs",
    "table_4_1_designs",
]

#: (Kp factor, Ki factor (x Kcr/Pcr), Kd factor (x Kcr Pcr))
RULES: dict[str, tuple[float, float, float]] = {
    "p": (0.5, 0.0, 0.0),
    "pi": (0.45, 0.54, 0.0),
    "pid": (0.6, 1.2, 0.075),
}
_TEXT = {"p": "0.5 Kcr", "pi": "0.45 Kcr; 0.54 Kcr/Pcr", "pid": "0.6 Kcr; 1.2 Kcr/Pcr; 0.075 Kcr Pcr (Eqs 2.7-2.9)"}


@dataclass(frozen=True)
class Design:
    """A controller designed from (K_cr, P_cr): kind ("p", "pi", "pid"), gains in K_cr's unit
    system, the inputs, and the pressure it was designed at (Pa; nan if none)."""

    kind: str
    kp: float
    ki: float
    kd: float
    kcr: float
    pcr: float
    pressure: float = math.nan
    rule: str = ""

    def gains(self) -> tuple[float, float, float]:
        """(K_p, K_i, K_d) of the design, in the unit of its K_cr (and per s, times s)."""
        return self.kp, self.ki, self.kd


def ziegler_nichols(kcr: float, pcr: float, kind: str = "pid", pressure: float = math.nan) -> Design:
    """Ziegler-Nichols design of ``kind`` ("p", "pi" or "pid") from K_cr and P_cr [s].

    ``kcr``: the critical gain (V/deg or V/(rad/s), the designs' gains follow its unit); ``pcr``
    [s]: the critical period; ``pressure`` [Pa]: the operating point, kept with the design.
    """
    k = kind.lower()
    if k not in RULES:
        raise ValueError(f"kind={kind!r}; allowed: {', '.join(RULES)}")
    if not (math.isfinite(kcr) and kcr > 0):
        raise ValueError(f"kcr={kcr!r}; must be finite and > 0")
    if not (math.isfinite(pcr) and pcr > 0):
        raise ValueError(f"pcr={pcr!r} s; must be finite and > 0 (a period, not a frequency)")
    a, b, c = RULES[k]
    return Design(k, a * kcr, b * kcr / pcr, c * kcr * pcr, kcr, pcr, pressure, _TEXT[k])


def zn_all(kcr: float, pcr: float, pressure: float = math.nan) -> list[Design]:
    """The P, PI and PID designs of Table 4.1's set of rules.

    ``kcr``, ``pcr`` [s], ``pressure`` [Pa] as for :func:`ziegler_nichols`.
    """
    return [ziegler_nichols(kcr, pcr, k, pressure) for k in ("p", "pi", "pid")]


def pcr_from_table_3_3(period_listed: float) -> float:
    """P_cr [s] from Table 3.3's "Period Time" column (docs/conventions.md, errata: listed value = 1/omega_cr).

    ``period_listed`` [s]: the table's value.
    """
    return 2.0 * math.pi * period_listed


def table_3_3_designs() -> list[tuple[dict, Design]]:
    """Each Table 3.3 row with the ZN PID computed from its K_cr and P_cr = 2 pi x listed."""
    t = thesis_table("3.3")
    out = []
    for i, _name in enumerate(t["controller"]):
        row = {k: (v[i] if not isinstance(v, list) else v[i]) for k, v in t.items()}
        d = ziegler_nichols(
            float(t["critical_gain_V_per_deg"][i]),
            pcr_from_table_3_3(float(t["period_listed_s"][i])),
            "pid",
            float(t["pressure_MPa"][i]) * 1e6,
        )
        out.append((row, d))
    return out


#: Table 4.1 corrected (docs/conventions.md, errata)
TABLE_4_1_KCR = 0.021  # V/(rad/s)
TABLE_4_1_PCR = 0.035  # s


def table_4_1_designs() -> list[tuple[dict, Design]]:
    """Table 4.1's rows with the designs recomputed from K_cr = 0.021, P_cr = 0.035 s."""
    t = thesis_table("4.1")
    out = []
    for i, name in enumerate(t["controller"]):
        row = {k: v[i] for k, v in t.items()}
        out.append((row, ziegler_nichols(TABLE_4_1_KCR, TABLE_4_1_PCR, str(name).lower())))
    return out
