"""How a component declares itself: parameters, states, ports, equations, events, records.

A component module exposes ``declare(options) -> Component``.  Everything the circuit builder
needs to know about the part is in that declaration, and its physics is only in the module's
own functions:

- :class:`Param`: a constant of the part, read from the parameter set (``key``, several keys
  are summed, e.g. J = J_p + J_d), from the scenario (``load.backpressure``), or derived from
  other constants of the same part by ``Component.derive``.  SI inside.
- :class:`State`: a state variable with its unit; its rate is the equation output ``d_<name>``.
- :class:`Port`: a signal the part takes (``"in"``) or gives (``"out"``).  ``kind`` is what the
  signal is (``pressure`` [Pa], ``flow`` [m^3/s], ``torque`` [N m], ``angle`` [rad], ``speed``
  [rad/s], ``command`` [V or 1], ``factor`` [1]); a connection must join ports of one kind.  An
  input with a ``default`` may be left open; a ``many`` input sums every output connected to it
  (the node's inflow and outflow).  An output port may name a state (``state="theta"``).
- :class:`Equation`: one of the module's scalar functions and the names of its outputs.  Its
  arguments are named after the part's parameters, states, inputs, held values or earlier
  outputs; the builder wires them by name and orders the equations by what they need.
- Events (discontinuities, handled at plant-step boundaries by the engine):
  ``held``: equations evaluated once at the start of each plant step and held over it
  (the friction modes); ``after``: an equation that returns new values of some states at
  the end of a step (hard stops, the end of a slide, the cavitation floor), with optional extra
  outputs booked by the engine (``books``: e.g. the cavitation volume); ``events``: an equation
  returning margins whose sign change marks an event (a slide reaching rest, a stop reached, a
  break-away, the cavitation floor) or a kink of the right-hand side (a limit reached, a valve
  cracking); the engine splits a plant step where a margin crosses zero (linear interpolation,
  at most a few times per step), so events fall at their time, not at the end of the step.
- ``records``: signals the part offers for the result table, with units.
- The energy account: ``powers`` returns the part's terms [W], each named ``in_*`` (power
  entering the circuit there: the prime mover's shaft, the drive's electrical input),
  ``out_*`` (useful power delivered: the load) or ``loss_*`` (dissipated: friction, leakage,
  valve drops, winding, hysteresis); ``stored`` returns the energies held in its states [J]
  (kinetic, magnetic, compression, elastic, gas).  Power that one part hands another through a
  port (the node's p q to the motor) is not a term: it cancels.  The engine integrates the terms
  with the states' RK4 weights and books the stored energy an end-of-step event removes (a
  stop, the cavitation floor) as that part's ``loss_event``, so that
  in = out + losses + change of stored energy, with the residual reported, never used.

The equations are numba-compiled scalar functions (``components._jit``) written in the small
Python subset that ``circuit.cprint`` prints as C, so one source serves the compiled engine, the
scipy reference integrator, the linearisation and the C export.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

KINDS = ("pressure", "flow", "torque", "angle", "speed", "command", "factor")


@dataclass(frozen=True)
class Param:
    """A constant of the part [SI]; ``key`` a set (or scenario) key, a tuple of keys to sum, or
    ``None`` for a value given by ``Component.derive``."""

    name: str
    key: str | tuple[str, ...] | None
    unit: str
    doc: str = ""


@dataclass(frozen=True)
class State:
    name: str
    unit: str
    doc: str = ""


@dataclass(frozen=True)
class Port:
    name: str
    kind: str
    direction: str  # "in" or "out"
    unit: str = ""
    default: float | None = None  # inputs only: value when left open
    many: bool = False  # inputs only: sums every connected output
    state: str | None = None  # outputs only: the port is this state
    doc: str = ""


@dataclass(frozen=True)
class Equation:
    """``fn``'s outputs, named; its argument names are resolved in the part's namespace."""

    fn: Callable
    outputs: tuple[str, ...]

    @property
    def args(self) -> tuple[str, ...]:
        f = getattr(self.fn, "py_func", self.fn)
        return tuple(f.__code__.co_varnames[: f.__code__.co_argcount])


@dataclass(frozen=True)
class Record:
    """A signal offered for the result table."""

    signal: str
    unit: str
    doc: str = ""


@dataclass(frozen=True)
class Component:
    """A part of a circuit, declared (module docstring)."""

    type: str
    doc: str | None  # the declaring function's docstring (None under python -OO)
    params: tuple[Param, ...] = ()
    states: tuple[State, ...] = ()
    ports: tuple[Port, ...] = ()
    equations: tuple[Equation, ...] = ()
    held: tuple[Equation, ...] = ()
    after: Equation | None = None
    books: tuple[str, ...] = ()  # extra outputs of ``after``: volumes booked [m^3]
    records: tuple[Record, ...] = ()
    tables: tuple[str, ...] = ()  # array parameters (a grid), passed to the kernel by name
    derive: Callable[[Mapping[str, float], Any], Mapping[str, float]] | None = None
    derived: tuple[Param, ...] = ()  # constants ``derive`` returns (name, unit, doc)
    make_tables: Callable[[Any], Mapping[str, Any]] | None = None
    initial: Equation | None = None  # states in equilibrium with the inputs at t = 0
    stiffness: Callable[[Mapping[str, float], Any], Sequence[float]] | None = None
    idle: Callable[[Mapping[str, float]], bool] | None = (
        None  # True: its states are inert (the linearisation drops them)
    )
    events: Equation | None = None  # margins > 0 until an event; a step is split where one reaches 0
    powers: Equation | None = None  # power terms [W] of the energy account: in_*, out_*, loss_*
    stored: Equation | None = None  # energies stored in the part's states [J]: e_*

    def port(self, name: str) -> Port | None:
        for p in self.ports:
            if p.name == name:
                return p
        return None

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params) + tuple(p.name for p in self.derived)

    @property
    def state_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.states)


@dataclass(frozen=True)
class Options:
    """Build-time choices that select a component's equations (not runtime flags).

    ``friction``: ``"exact"`` (sign friction with modes decided at step boundaries) or ``"tanh"``
    (T tanh(omega/eps), for the adaptive reference integrator); ``params``: the parameter set
    (for choices such as the amplifier mode); ``scenario``: the scenario being built.
    """

    friction: str = "exact"
    params: Any = None
    scenario: Any = None
    extra: Mapping[str, Any] = field(default_factory=dict)
