"""The thesis's published values to print beside every computed one (Tables 3.1-3.3, 4.1).

Pressures in the tables are rounded (1.73 for 1.725 MPa, ...): a computed point matches a
table row within ``tol_mpa`` (default 0.01 MPa).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ..params import thesis_table

__all__ = ["table_3_1_at", "table_3_2_at", "table_3_3_at", "parse_pressures", "THESIS_PRESSURES_MPA"]

#: the test pressures of Section 3.1.2 (0 to 13.8 MPa in steps of 1.725)
THESIS_PRESSURES_MPA = tuple(round(1.725 * i, 4) for i in range(9))


def _row(table: str, p_mpa: float, tol_mpa: float):
    t = thesis_table(table)
    x = np.asarray(t["pressure_MPa"], float)
    i = int(np.argmin(np.abs(x - p_mpa)))
    if abs(x[i] - p_mpa) > tol_mpa:
        return None, t
    return i, t


def table_3_1_at(p_mpa: float, tol_mpa: float = 0.01) -> tuple[float, float]:
    """(K_cr [V/deg], frequency [Hz]) measured in Table 3.1 at that pressure, or (nan, nan).

    ``p_mpa``: the pressure [MPa]; ``tol_mpa`` [MPa]: how far a table row may be from it.
    """
    i, t = _row("3.1", p_mpa, tol_mpa)
    if i is None:
        return math.nan, math.nan
    return float(t["critical_gain_V_per_deg"][i]), float(t["frequency_Hz"][i])


def table_3_2_at(p_mpa: float, tol_mpa: float = 0.01) -> float:
    """T_e [s] of Table 3.2 at that pressure, or nan.

    ``p_mpa``: the pressure [MPa]; ``tol_mpa`` [MPa]: how far a table row may be from it.
    """
    i, t = _row("3.2", p_mpa, tol_mpa)
    return math.nan if i is None else float(t["te_s"][i])


def table_3_3_at(p_mpa: float, tol_mpa: float = 0.01) -> dict | None:
    """Table 3.3's row at that pressure with P_cr = 2 pi x listed and its frequency, or None.

    ``p_mpa``: the pressure [MPa]; ``tol_mpa`` [MPa]: how far a table row may be from it.
    """
    i, t = _row("3.3", p_mpa, tol_mpa)
    if i is None:
        return None
    pcr = 2 * math.pi * float(t["period_listed_s"][i])
    return {
        "controller": t["controller"][i],
        "kcr": float(t["critical_gain_V_per_deg"][i]),
        "pcr": pcr,
        "freq_Hz": 1.0 / pcr,
        "kp": float(t["kp_V_per_deg"][i]),
        "ki": float(t["ki_V_per_deg_s"][i]),
        "kd": float(t["kd_V_s_per_deg"][i]),
    }


def parse_pressures(text: str | Sequence[float]) -> list[float]:
    """Pressures in MPa from ``"0:13.8:1.725"`` (start:stop:step, stop included) or
    ``"0,3.45,6.9"``; a trailing "MPa" is allowed.  Returns MPa values.

    ``text``: the string, or a sequence of pressures [MPa] taken as they are.
    """
    if not isinstance(text, str):
        return [float(v) for v in text]
    s = text.replace("MPa", "").replace(" ", "")
    if not s:
        raise ValueError("no pressures given")
    if ":" in s:
        parts = s.split(":")
        if len(parts) != 3:
            raise ValueError(f"pressures {text!r}: expected start:stop:step (MPa), e.g. 0:13.8:1.725")
        a, b, h = (float(v) for v in parts)
        if h <= 0 or b < a:
            raise ValueError(f"pressures {text!r}: need step > 0 and stop >= start")
        n = int(math.floor((b - a) / h + 1e-9)) + 1
        vals = [round(a + i * h, 9) for i in range(n)]
    else:
        vals = [float(v) for v in s.split(",") if v]
    for v in vals:
        if not (math.isfinite(v) and 0.0 <= v <= 20.7):
            raise ValueError(f"pressure {v:g} MPa is outside 0-20.7 MPa (RV1's setting)")
    return vals
