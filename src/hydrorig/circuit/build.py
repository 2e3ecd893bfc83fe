"""From a circuit definition and parameter values to a built circuit and its generated kernel.

:func:`build` binds a :class:`~hydrorig.circuit.definition.CircuitDef` to a parameter set and a
scenario: each component declares itself for the build's options (friction law, amplifier
mode), its parameters are read by key (several keys summed), derived, and packed into one
vector whose slots the generator names; then :mod:`hydrorig.circuit.codegen` writes the
circuit's functions (right-hand side, held values, end-of-step events, sensors, initial
states) as a Python module of calls to the components' own functions, and numba compiles it.

Names are ``instance.name`` everywhere (``motor.dm``, ``line.pressure``); no index is written
by hand.  The scenario contributes the values it owns (``load.backpressure``,
``bench.relief_setting``, ``bench.supply_pressure``, ``load.flywheel``,
``solver.friction_smoothing``) and its switches (``bypass.enabled``).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..components.declare import Component, Options
from . import codegen
from .definition import CircuitDef, CircuitError, Connection, check_structure, component_types, load_circuit

#: scenario keys a component parameter may name, and the Scenario attribute that holds each
SCENARIO_KEYS = {
    "load.backpressure": "backpressure",
    "bench.relief_setting": "relief_setting",
    "bench.supply_pressure": "supply_pressure",
    "solver.friction_smoothing": "friction_smoothing",
    "load.flywheel": "flywheel",  # 1 or 0 (the meter-out land of the Chapter 1 valve circuits)
}
SWITCHES = {"bypass.enabled": "bypass"}


@dataclass
class Circuit:
    """A circuit bound to parameter values, with its generated, compiled kernel.

    ``p``: the packed parameter vector (``param_names`` in order); ``tables``: array
    parameters by ``instance.table``; ``state_names``/``state_units``: the state vector.
    """

    definition: CircuitDef
    comps: dict[str, Component]
    values: dict[str, dict[str, float]]
    p: np.ndarray
    param_names: tuple[str, ...]
    tables: dict[str, np.ndarray]
    state_names: tuple[str, ...]
    state_units: tuple[str, ...]
    frozen: frozenset[str]
    friction: str
    actuators: dict[str, str]
    kernel: Any = field(repr=False, default=None)
    source: str = field(repr=False, default="")

    @property
    def name(self) -> str:
        """The circuit's name (``[circuit] name`` of its file)."""
        return self.definition.name

    # -- names
    def value(self, name: str, default: float | None = None) -> float:
        """A parameter value [SI] by ``instance.name``; ``default`` when the part is absent."""
        inst, _, local = name.partition(".")
        if inst not in self.values:
            if default is not None:
                return default
            raise KeyError(f"circuit {self.name!r} has no component {inst!r} (has {', '.join(self.comps)})")
        try:
            return self.values[inst][local]
        except KeyError:
            if default is not None:
                return default
            raise KeyError(
                f"{self.comps[inst].type} {inst!r} has no parameter {local!r} (has {', '.join(self.values[inst])})"
            ) from None

    def has(self, inst: str) -> bool:
        """Whether the built circuit has the component instance ``inst`` (optional parts may be absent)."""
        return inst in self.comps

    def state_index(self, name: str) -> int:
        """The position of state ``name`` (``instance.state``) in :attr:`state_names`."""
        return self.state_names.index(name)

    def table_arrays(self) -> tuple[np.ndarray, ...]:
        """The array parameters in the kernel's ``TABLES`` order (as the kernel takes them)."""
        return tuple(self.tables[k] for k in self.kernel.TABLES)

    def with_values(self, changes: Mapping[str, float]) -> Circuit:
        """A copy whose parameter vector has ``instance.name`` values replaced (derived values
        are not recomputed: change what the kernel reads)."""
        p = self.p.copy()
        vals = {k: dict(v) for k, v in self.values.items()}
        for k, v in changes.items():
            p[self.param_names.index(k)] = v
            inst, _, local = k.partition(".")
            vals[inst][local] = float(v)
        return Circuit(
            self.definition,
            self.comps,
            vals,
            p,
            self.param_names,
            self.tables,
            self.state_names,
            self.state_units,
            self.frozen,
            self.friction,
            self.actuators,
            self.kernel,
            self.source,
        )

    def with_tables(self, changes: Mapping[str, np.ndarray]) -> Circuit:
        """A copy with array parameters (``instance.table``) replaced."""
        t = dict(self.tables)
        t.update({k: np.ascontiguousarray(v, float) for k, v in changes.items()})
        return Circuit(
            self.definition,
            self.comps,
            self.values,
            self.p,
            self.param_names,
            t,
            self.state_names,
            self.state_units,
            self.frozen,
            self.friction,
            self.actuators,
            self.kernel,
            self.source,
        )

    # -- generated functions, called from Python (reference integrator, linearisation)
    def rates(
        self, x: np.ndarray, u: Mapping[str, float] | None = None, held: Mapping[str, float] | None = None
    ) -> tuple[np.ndarray, dict[str, float]]:
        """(state rates in ``state_names`` order, observed signals by name) at state ``x`` [SI].

        ``u``: actuator and engine inputs by name (``dc``, ``valve``, ``source``, ``q_mult``,
        ``t_rip``; missing ones 0, ``q_mult`` 1); ``held``: held values by ``instance.name``
        (default: as the engine computes them at ``x``)."""
        k = self.kernel
        uu = self.input_vector(u)
        h = self.held_values(x, u) if held is None else held
        hv = [float(h.get(n, 1.0)) if isinstance(h, Mapping) else float(h[i]) for i, n in enumerate(k.HELD)]
        out = k.rhs(self.p, *self.table_arrays(), *map(float, x), *uu, *hv)
        n = len(self.state_names)
        return np.array(out[:n]), dict(zip(k.OBSERVED, out[n:]))

    def held_values(self, x: np.ndarray, u: Mapping[str, float] | None = None) -> dict[str, float]:
        """The held values (``instance.name``) the engine computes at state ``x`` [SI] with
        inputs ``u`` (by name, as for :meth:`rates`)."""
        k = self.kernel
        out = k.held(self.p, *self.table_arrays(), *map(float, x), *self.input_vector(u))
        return dict(zip(k.HELD, out[: len(k.HELD)]))

    def input_vector(self, u: Mapping[str, float] | None) -> list[float]:
        """The kernel's inputs in ``INPUTS`` order from ``u`` by name [SI] (missing ones 0,
        ``q_mult`` 1)."""
        u = dict(u or {})
        defaults = {"q_mult": 1.0}
        return [float(u.get(n, defaults.get(n, 0.0))) for n in self.kernel.INPUTS]

    def initial_states(self, x: np.ndarray) -> np.ndarray:
        """``x`` with the parts that start in equilibrium with their inputs set (hose wall,
        accumulator)."""
        k = self.kernel
        y = np.array(x, float)
        out = k.init(self.p, *self.table_arrays(), *map(float, y))
        for name, v in zip(k.INIT, out):
            y[self.state_index(name)] = v
        return y

    def zero_state(self) -> np.ndarray:
        """A state vector of zeros, one entry per state in :attr:`state_names`."""
        return np.zeros(len(self.state_names))

    def time_constants(self) -> list[float]:
        """The short linear time constants [s] each part declares (for the fixed step)."""
        ctx = _Ctx(self)
        out: list[float] = []
        for name, comp in self.comps.items():
            if comp.stiffness is not None and name not in self.frozen:
                ctx.inst = name
                out.extend(comp.stiffness(self.values[name], ctx))
        return out


class _Ctx:
    """What a part's ``stiffness`` may ask of its neighbours."""

    def __init__(self, c: Circuit):
        self.c, self.friction, self.inst = c, c.friction, ""

    def _peer(self, port: str) -> str | None:
        for con in self.c.definition.connections:
            if (self.inst, port) in con.targets and len(con.sources) == 1:
                return con.sources[0][0]
            if (self.inst, port) in con.sources:
                return con.targets[0][0]
        return None

    def peer(self, port: str, name: str, default: float) -> float:
        """Parameter ``name`` of the part on the other end of ``port`` (``default`` if none)."""
        other = self._peer(port)
        if other is None or other not in self.c.values:
            return default
        return self.c.values[other].get(name, default)

    def cap(self, port: str) -> float:
        """Capacitance V/beta [m^3/Pa] of the node on ``port``."""
        return self.peer(port, "cap", float("nan"))


def _read(key: str | tuple[str, ...], pset, sc, where: str) -> float:
    keys = key if isinstance(key, tuple) else (key,)
    total = 0.0
    for k in keys:
        if k in SCENARIO_KEYS:
            if sc is None:
                raise CircuitError(where, k, "needs a scenario", "build with a scenario")
            total += float(getattr(sc, SCENARIO_KEYS[k]))
        else:
            total += float(pset[k])
    return total


def _active(d: CircuitDef, sc, replace: Mapping[str, str]) -> dict[str, str]:
    """Instance -> type of the parts present in this build."""
    out = {}
    for i in d.instances:
        if i.optional is not None:
            if i.optional not in SWITCHES:
                raise CircuitError(
                    d.origin, f"components.{i.name}.optional", f"unknown switch {i.optional!r}", ", ".join(SWITCHES)
                )
            if sc is None or not getattr(sc, SWITCHES[i.optional]):
                continue
        out[i.name] = replace.get(i.name, i.type)
    return out


def build(
    definition: CircuitDef | str,
    pset,
    scenario=None,
    *,
    friction: str | None = None,
    frozen: tuple[str, ...] = (),
    replace: Mapping[str, str] | None = None,
    actuators: Mapping[str, str] | None = None,
) -> Circuit:
    """Bind ``definition`` to ``pset`` and ``scenario``; generate and compile its kernel.

    ``friction``: the friction model (``"exact"`` or ``"tanh"``; default the scenario's, else
    exact); ``frozen``: parts whose states are held (added to the file's); ``replace``: instance ->
    another component type with the same outputs (a prescribed flow for the pump);
    ``actuators``: extra actuator bindings.
    """
    d = load_circuit(definition) if isinstance(definition, str) else definition
    replace = dict(replace or {})
    fr = friction or (scenario.friction if scenario is not None else "exact")
    opts = Options(friction=fr, params=pset, scenario=scenario)
    types = component_types()
    active = _active(d, scenario, replace)
    comps = {name: types[t](opts) for name, t in active.items()}
    # drop the connections and terms of absent parts, and inputs a replacement does not have
    conns = []
    for conn in d.connections:
        src = tuple(s for s in conn.sources if s[0] in comps and comps[s[0]].port(s[1]) is not None)
        dst = tuple(t for t in conn.targets if t[0] in comps and comps[t[0]].port(t[1]) is not None)
        if src and dst:
            conns.append(Connection(src, dst, conn.text))
    acts = {k: v for k, v in {**d.actuators, **dict(actuators or {})}.items() if v.split(".")[0] in comps}
    fz = frozenset(f for f in tuple(d.frozen) + tuple(frozen) if f in comps)
    dd = CircuitDef(
        d.name,
        d.description,
        d.origin,
        d.instances,
        tuple(conns),
        tuple(fz),
        {k: v for k, v in d.sensors.items() if v.split(".")[0] in comps},
        acts,
        {k: v for k, v in d.ripple.items() if v.split(".")[0] in comps},
        d.record,
        d.volumes,
    )

    check_structure(dd, comps)
    values: dict[str, dict[str, float]] = {}
    tables: dict[str, np.ndarray] = {}
    for name, comp in comps.items():
        inst = d.instance(name)
        assert inst is not None  # comps holds d's active instances
        v = {}
        for prm in comp.params:
            key = inst.params.get(prm.name, prm.key)
            if key is None:
                raise CircuitError(
                    d.origin,
                    f"components.{name}.params.{prm.name}",
                    "needs a key",
                    f'params = {{ {prm.name} = "section.key" }}',
                )
            v[prm.name] = _read(key, pset, scenario, d.origin)
        if comp.derive is not None:
            v.update(comp.derive(v, opts))
        values[name] = v
        if comp.make_tables is not None:
            for tk, arr in comp.make_tables(opts).items():
                tables[f"{name}.{tk}"] = np.ascontiguousarray(arr, float)
    names = tuple(f"{i}.{n}" for i, comp in comps.items() for n in comp.param_names)
    p = np.array([values[n.split(".")[0]][n.split(".")[1]] for n in names], float)
    states = tuple(f"{i}.{s.name}" for i, comp in comps.items() for s in comp.states)
    units = tuple(s.unit for comp in comps.values() for s in comp.states)
    c = Circuit(dd, comps, values, p, names, tables, states, units, fz, fr, acts)
    # the generated source depends only on the structure and the build's choices: generate once
    kernel_key = (
        d.origin,
        repr((dd.connections, dd.sensors, dd.ripple, dd.record, dd.volumes)),
        tuple(active.items()),
        fz,
        fr,
        tuple(sorted(acts.items())),
        names,
        tuple((n, tuple(e.fn for e in comp.equations + comp.held)) for n, comp in comps.items()),
    )
    if kernel_key not in _KERNELS:
        _KERNELS[kernel_key] = codegen.compile_circuit(c)
    c.source, c.kernel = _KERNELS[kernel_key]
    return c


_KERNELS: dict[tuple, tuple[str, Any]] = {}
