"""A backpressure that changes during a run: a duty cycle's load change (the study's ``[schedule]``).

The engine holds RV2's setting (``load.backpressure``) for the whole of a run: it is a part of
the packed parameter vector the compiled loop reads, and neither the scenario keys nor the
command machinery can schedule it.  The study therefore runs a scheduled scenario in segments
of constant backpressure, each one a :func:`hydrorig.simulate` call that continues from the
state the previous segment ended in:

- the plant's states are taken from the last recorded sample for every state the circuit
  records (angle, current, pressure, speeds, spool, ...); a state it does not record (the hose
  wall's creep volume) starts in equilibrium with the others, as at t = 0;
- each controller's held integrator starts at the command last applied: the DC motor's (the
  state that holds the plate, as at t = 0), or, where the circuit's own speed loop drives a
  ``source`` actuator (a metering valve, an electric drive: not recorded), the command that
  holds that part where it is; the controllers' other states (last error, derivative filter)
  start at zero, so a load change is placed in a hold, where they are near zero;
- the energy account sums the segments' terms; the stored energy at a restart may differ from
  where the previous segment ended (the re-equilibrated states): that difference is booked as
  ``restart_jump`` [J] beside the account, so that the residual stays the integration's alone.

A schedule is data: ``[schedule] times = [...]`` (s, the first 0) and ``backpressure = [...]``
(Pa, units allowed), the setting held from each time on.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from ..circuit.steady_state import SteadyState
from ..engine import simulate
from ..engine.result import Result
from ..scenarios import Scenario, ScenarioError, build_scenario
from ..schema import Key, flatten_keys, read_toml, to_si

__all__ = ["Schedule", "Continuation", "load_scheduled", "simulate_scheduled", "unrecorded_states", "SCHEDULE_KEYS"]

#: the keys of a ``[schedule]`` table
SCHEDULE_KEYS = {
    k.key: k
    for k in (
        Key("schedule.times", "s", lo=0.0, hi=600.0, is_list=True, meaning="from when each backpressure holds"),
        Key(
            "schedule.backpressure",
            "Pa",
            lo=0.0,
            hi=20.7e6,
            edge_unit="MPa",
            is_list=True,
            meaning="RV2's setting held from each time on",
        ),
        Key("schedule.step_end", "s", lo=0.0, hi=600.0, meaning="end of the window the first step is measured in"),
    )
}


@dataclass(frozen=True)
class Schedule:
    """RV2's setting [Pa] held from each time [s] on; ``step_end`` [s]: the first step's window ends there."""

    times: tuple[float, ...]
    backpressure: tuple[float, ...]
    step_end: float = math.nan

    def label(self) -> str:
        """``"2 -> 10 MPa"``."""
        return " -> ".join(f"{p / 1e6:g}" for p in self.backpressure) + " MPa"


def read_schedule(raw: Mapping[str, Any], where: str) -> Schedule:
    """A :class:`Schedule` from the flat ``schedule.*`` keys of a file (errors name the file and key)."""
    for k in raw:
        if k not in SCHEDULE_KEYS:
            raise ScenarioError(where, k, "unknown key", ", ".join(SCHEDULE_KEYS))
    for req in ("schedule.times", "schedule.backpressure"):
        if req not in raw:
            raise ScenarioError(where, req, "missing key", "a [schedule] needs times and backpressure")
    ts = tuple(to_si(raw["schedule.times"], SCHEDULE_KEYS["schedule.times"], where, error=ScenarioError))
    ps = tuple(to_si(raw["schedule.backpressure"], SCHEDULE_KEYS["schedule.backpressure"], where, error=ScenarioError))
    if len(ts) != len(ps):
        raise ScenarioError(where, "schedule.backpressure", f"{len(ps)} values for {len(ts)} times", "one per time")
    if ts[0] != 0.0 or any(b <= a for a, b in zip(ts, ts[1:])):
        raise ScenarioError(where, "schedule.times", "times must start at 0 s and increase", "0 s, 12 s")
    end = raw.get("schedule.step_end")
    step_end = (
        to_si(end, SCHEDULE_KEYS["schedule.step_end"], where, error=ScenarioError) if end is not None else math.nan
    )
    return Schedule(ts, ps, float(step_end))


def load_scheduled(
    path: str | Path, overrides: Mapping[str, Any] | None = None
) -> tuple[Scenario, Schedule | None, dict[str, Any]]:
    """A scenario file with an optional ``[schedule]`` table and an optional ``[study]`` table
    -> (scenario at the first backpressure, schedule or None, the ``[study]`` table as written).

    ``path``: the TOML file; ``overrides``: dotted keys, as :func:`hydrorig.load_scenario`'s."""
    path = Path(path)
    label = path.name
    data = dict(read_toml(path, label, "a scenario TOML file", ScenarioError))
    sched_raw = data.pop("schedule", None)
    study = dict(data.pop("study", {}) or {})
    raw = flatten_keys(data, label, error=ScenarioError, unwrap=True)
    sched = read_schedule({f"schedule.{k}": v for k, v in sched_raw.items()}, label) if sched_raw else None
    flat = dict(raw)
    if overrides:
        flat.update(overrides)
    if sched is not None:
        flat["load.backpressure"] = f"{sched.backpressure[0]} Pa"
    sc = build_scenario(flat, label if not overrides else f"{label} (with overrides)")
    if sched is not None:
        for p in sched.backpressure[1:]:  # every level checked as the loader checks one (relations included)
            sc.set({"load.backpressure": f"{p} Pa"})
        if sched.times[-1] >= sc.duration:
            raise ScenarioError(label, "schedule.times", "a time at or after the run's end", f"< {sc.duration:g} s")
    return sc, sched, study


@dataclass(frozen=True)
class Continuation(SteadyState):
    """An initial state that continues a run: the named states' values, the rest in equilibrium
    (``theta`` ... ``u_dc`` as :class:`~hydrorig.circuit.steady_state.SteadyState`; ``u_dc`` [V]
    starts the held integrators)."""

    names: tuple[str, ...] = ()
    values: tuple[float, ...] = field(default=())

    def vector(self, c) -> np.ndarray:
        x = super().vector(c)
        for n, v in zip(self.names, self.values):
            if n in c.state_names:
                x[c.state_index(n)] = v
        return x


def _recorded_states(r: Result) -> dict[str, float]:
    """The circuit's states whose values the run records, at its last sample (SI)."""
    c = r.circuit
    out: dict[str, float] = {}
    for col, (refs, unit) in c.definition.record.items():
        if len(refs) != 1 or col not in r.names:
            continue
        inst, name = refs[0].split(".")
        comp = c.comps.get(inst)
        if comp is None:
            continue
        port = comp.port(name)
        state = f"{inst}.{port.state}" if port is not None and getattr(port, "state", None) else f"{inst}.{name}"
        if state in c.state_names:
            v = float(r[col][-1])
            out[state] = math.radians(v) if unit == "deg" else v
    return out


def _held_source_command(c, x: np.ndarray, guess: float) -> float:
    """The command on the circuit's ``source`` actuator (a metering valve, an electric drive,
    driven by the circuit's own speed loop) that holds the actuated part at state ``x``: the
    value that brings that part's rates nearest zero (the loop's held integrator at a hold)."""
    inst = c.actuators["source"].split(".")[0]
    idx = [i for i, n in enumerate(c.state_names) if n.split(".")[0] == inst]
    if not idx:
        return guess

    def cost(u: float) -> float:
        d = c.rates(x, {"source": float(u)})[0][idx]
        return float(np.sum(np.square(d)))

    # a scan first (a saturated part has flat stretches), then the best cell refined
    span = 5.0 * max(abs(guess), 1.0)
    grid = np.linspace(guess - span, guess + span, 401)
    costs = np.array([cost(u) for u in grid])
    k = int(np.argmin(costs))
    lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded", options={"xatol": 1e-9 * span})
    best = float(res.x) if res.success and math.isfinite(res.x) else float(grid[k])
    return best if cost(best) <= costs[k] else float(grid[k])


def continuation_of(r: Result) -> Continuation:
    """Where the next segment starts: the last sample of ``r``; the held command is the DC
    motor's last one, or, for a circuit whose speed loop drives a ``source`` actuator, the
    command that holds that part where it is (the engine does not record it)."""
    st = _recorded_states(r)
    last = {n: float(r[n][-1]) for n in ("dc_cmd_V",) if n in r.names}
    ss = r.initial
    cont = Continuation(
        theta=st.get("plate.theta", getattr(ss, "theta", 0.0)),
        pressure=st.get("line.pressure", getattr(ss, "pressure", 0.0)),
        omega=st.get("motor.omega", getattr(ss, "omega", 0.0)),
        current=st.get("drive.i", getattr(ss, "current", 0.0)),
        u_dc=last.get("dc_cmd_V", getattr(ss, "u_dc", 0.0)),
        spool=st.get("bypass.spool", getattr(ss, "spool", 0.0)),
        names=tuple(st),
        values=tuple(st.values()),
    )
    c = r.circuit
    if "source" in c.actuators and "dc" not in c.actuators and hasattr(c, "rates"):
        u = _held_source_command(c, cont.vector(c), float(getattr(ss, "u_dc", 0.0)))
        cont = replace(cont, u_dc=u)
    return cont


def _segment(sc: Scenario, t0: float, t1: float, backpressure: float) -> Scenario:
    """The part [t0, t1] of ``sc`` at one backpressure, its command profile shifted to start at 0."""
    ts = np.asarray(sc.command_times, float)
    vs = np.asarray(sc.command_values, float)
    a, f, s0 = sc.sine
    r0 = sc.with_(sine=(0.0, 0.0, 0.0)).command_at(t0)  # the profile's own value at t0
    keep = ts > t0
    times = (0.0, *(ts[keep] - t0))
    values = (r0, *vs[keep])
    return sc.with_(
        duration=t1 - t0,
        command_times=tuple(float(x) for x in times),
        command_values=tuple(float(x) for x in values),
        backpressure=float(backpressure),
        sine=(a, f, max(0.0, s0 - t0)),
    )


def unrecorded_states(r: Result) -> tuple[str, ...]:
    """The states of ``r``'s circuit a continuation cannot take from the record (they restart in
    equilibrium with the others, or at zero)."""
    got = _recorded_states(r)
    return tuple(s for s in r.circuit.state_names if s not in got)


def _merge_energy(parts: Sequence[dict], jumps: float) -> dict:
    terms: dict[str, float] = {}
    for e in parts:
        for k, v in e["terms"].items():
            terms[k] = terms.get(k, 0.0) + v
    tin = sum(e["in"] for e in parts)
    tout = sum(e["out"] for e in parts)
    tloss = sum(e["lost"] for e in parts)
    dstore = sum(e["stored_change"] for e in parts)
    return {
        "terms": terms,
        "stored_start": dict(parts[0]["stored_start"]),
        "stored_end": dict(parts[-1]["stored_end"]),
        "in": tin,
        "out": tout,
        "lost": tloss,
        "stored_change": dstore,
        "residual": sum(e["residual"] for e in parts),
        "restart_jump": jumps,
        "segments": len(parts),
        "restart_unrecorded": (),
    }


def simulate_scheduled(sc: Scenario, schedule: Schedule | None) -> Result:
    """Run the scenario ``sc`` with RV2's setting following ``schedule`` (None: one ordinary run).

    The result has the whole run's samples (times from 0), the summed volumes and the merged
    energy account (its ``restart_jump`` [J] is the stored energy the restarts added; the
    account's ``stored_change`` is the segments' own changes, so that in = out + lost +
    stored_change + residual holds as for one run).
    """
    if schedule is None or len(schedule.times) == 1:
        return simulate(sc.with_(backpressure=schedule.backpressure[0]) if schedule else sc)
    edges = [*schedule.times, sc.duration]
    for t in schedule.times:
        if abs(t * sc.control_rate - round(t * sc.control_rate)) > 1e-6:
            raise ScenarioError(
                sc.origin or sc.name,
                "schedule.times",
                f"{t:g} s is not a control sample",
                "a multiple of the control period",
            )
    results: list[Result] = []
    jumps = 0.0
    for i, p in enumerate(schedule.backpressure):
        part = _segment(sc, edges[i], edges[i + 1], p)
        if results:
            prev = results[-1]
            r = simulate(part, initial=continuation_of(prev))
            assert prev.energy is not None and r.energy is not None
            jumps += sum(r.energy["stored_start"].values()) - sum(prev.energy["stored_end"].values())
        else:
            r = simulate(part)
        results.append(r)
    blocks = []
    for i, (r, t0) in enumerate(zip(results, edges)):
        d = np.array(r.data, float)
        d[:, 0] += t0
        blocks.append(d if i == len(results) - 1 else d[:-1])  # the next segment's first sample is this one's last
    data = np.vstack(blocks)
    data[:, 0] = np.arange(data.shape[0]) * (1.0 / sc.control_rate)  # the sample times as one run's (k dt_c)
    volumes = {k: sum(r.volumes.get(k, 0.0) for r in results) for k in results[0].volumes}
    energy = _merge_energy([r.energy for r in results if r.energy is not None], jumps)
    energy["restart_unrecorded"] = unrecorded_states(results[0])
    first = results[0]
    return Result(
        scenario=sc,
        data=data,
        volumes=volumes,
        initial=first.initial,
        substeps=max(r.substeps for r in results),
        circuit=first.circuit,
        names=first.names,
        energy=energy,
    )
