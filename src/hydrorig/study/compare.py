"""Table 1.1's ordering and the thesis's pump-control argument, checked on the study's rows.

Table 1.1 (Liang and Virvalo, in Section 1.2.1) gives the overall average efficiency of four
valve-controlled systems over a hydraulic crane's multi-actuator load cycle: conventional
10.6 %, variable flow 14.4 %, variable pressure 27.4 %, load sensing 35.6 %.  On this single
motor only the ordering can be compared, and the thesis's argument (Section 1.2.2) that pump
control, having no system-dependent pressure and flow losses, beats them all.  Each ordering
is stated as found: in how many of the study's conditions (task, load, backpressure) it holds
and where it does not.  Nothing here changes a circuit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .entries import Entry

__all__ = ["OrderingCheck", "table_1_1_checks", "published_efficiency", "conditions"]


@dataclass
class OrderingCheck:
    """One claimed ordering ``lower`` < ``higher`` (efficiency) and where it holds."""

    claim: str
    lower: str
    higher: str
    source: str
    checked: int = 0
    held: int = 0
    fails: list[str] = field(default_factory=list)
    note: str = ""

    @property
    def verdict(self) -> str:
        """``holds``, ``holds in part``, ``does not hold`` or ``not checked``."""
        if self.note:
            return "not checked"
        if self.checked == 0:
            return "not checked"
        if self.held == self.checked:
            return "holds"
        return "does not hold" if self.held == 0 else "holds in part"

    @property
    def text(self) -> str:
        """The finding in words: where it holds and, with both efficiencies, where not."""
        if self.note:
            return self.note
        if self.checked == 0:
            return "no condition where both ran"
        if self.held == self.checked:
            return f"holds in all {self.checked} conditions"
        where = "; ".join(self.fails[:6]) + (f"; and {len(self.fails) - 6} more" if len(self.fails) > 6 else "")
        return f"holds in {self.held} of {self.checked} conditions; not at: {where}"


def published_efficiency(e: Entry) -> float:
    """Table 1.1's efficiency of an entry [fraction] (nan if it has none)."""
    text = str(e.table_1_1.get("efficiency", "")).replace("%", "").strip()
    try:
        return float(text) / 100.0
    except ValueError:
        return math.nan


def _cond(r: Mapping[str, Any]) -> str:
    return f"{r['task']}, {r['load']} load, {r['backpressure']}"


def conditions(rows: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """condition -> entry -> efficiency, over the rows that ran."""
    out: dict[str, dict[str, float]] = {}
    for r in rows:
        if r["status"] == "ok" and math.isfinite(r["efficiency"]):
            out.setdefault(_cond(r), {})[r["entry"]] = float(r["efficiency"])
    return out


def _check(check: OrderingCheck, table: Mapping[str, Mapping[str, float]], available: set[str]) -> OrderingCheck:
    missing = [n for n in (check.lower, check.higher) if n not in available]
    if missing:
        check.note = "not checked: circuit not available (" + ", ".join(missing) + ")"
        return check
    for cond, effs in table.items():
        if check.lower in effs and check.higher in effs:
            check.checked += 1
            if effs[check.lower] < effs[check.higher]:
                check.held += 1
            else:
                check.fails.append(f"{cond} ({100 * effs[check.lower]:.1f} % vs {100 * effs[check.higher]:.1f} %)")
    return check


def table_1_1_checks(
    rows: Sequence[Mapping[str, Any]], entries: Sequence[Entry], available: set[str]
) -> tuple[list[OrderingCheck], list[OrderingCheck]]:
    """(Table 1.1's pairwise orderings, pump control against each Table 1.1 circuit), checked on
    the study's ``rows`` (efficiency: a fraction) for the ``entries``.

    ``available``: the entries whose circuit exists (the others are "not checked: circuit not
    available"); an ordering is checked where both entries ran."""
    table = conditions(rows)
    valve = sorted((e for e in entries if math.isfinite(published_efficiency(e))), key=published_efficiency)
    order: list[OrderingCheck] = []
    for i, lo in enumerate(valve):
        for hi in valve[i + 1 :]:
            c = OrderingCheck(
                f"{lo.title} below {hi.title}",
                lo.name,
                hi.name,
                f"Table 1.1: {lo.table_1_1.get('efficiency')} < {hi.table_1_1.get('efficiency')}",
            )
            order.append(_check(c, table, available))
    pump: list[OrderingCheck] = []
    for p in (e for e in entries if e.pump_control):
        for v in valve:
            c = OrderingCheck(
                f"{p.title} above {v.title}", v.name, p.name, "Section 1.2.2: pump control is more efficient"
            )
            pump.append(_check(c, table, available))
    return order, pump
