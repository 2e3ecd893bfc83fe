"""Test protocols: what the command profile drives and which controllers run (data, not branches).

A protocol is chosen by the scenario (``scenario.circuit`` and ``command.kind``).  Its fields:

- ``reference``: what the command value r is: ``speed`` (motor speed command [rad/s]),
  ``angle`` (swashplate angle [rad]), ``valve_flow`` (bypass flow command [m^3/s]),
  ``source`` (the source actuator directly: the needle's opening), ``source_speed`` (a
  prescribed pump flow of D_m r), or ``None`` (no profile);
- ``swash``: the swashplate controller runs (angle loop, Eqs 3.2-3.4);
- ``feedforward``: the speed command passes through the D.10 speed-to-angle feedforward;
- ``setpoint``: the bypass controller's set-point is the scenario's ``bypass.setpoint``;
- ``frozen``, ``replace``, ``actuators``: changes to the circuit for this protocol (the
  swashplate held; the pump replaced by a prescribed flow source);
- ``speed``: the kind of the ``speed`` controller (control/speed.py) that closes the motor speed
  loop through the circuit's own flow-control element on the ``source`` actuator (a metering
  valve, an electric drive); the initial steady state is then solved from the circuit's
  right-hand side (circuit/steady_state.py, ``steady_state_solved``).

A circuit file may name its protocol (``[circuit] protocol = "metered-speed"``): its speed
command then runs that protocol (the Chapter 1 circuits); the full circuits choose theirs by
``command.kind``, the benches by :data:`CIRCUIT_PROTOCOL`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..circuit.definition import load_circuit


@dataclass(frozen=True)
class Protocol:
    name: str
    reference: str | None
    swash: bool = False
    feedforward: bool = False
    setpoint: bool = False
    frozen: tuple[str, ...] = ()
    replace: dict[str, str] = field(default_factory=dict)
    actuators: dict[str, str] = field(default_factory=dict)
    speed: str | None = None


PROTOCOLS = {
    "speed": Protocol("speed", "speed", swash=True, feedforward=True),
    "angle": Protocol("angle", "angle", swash=True, setpoint=True),
    "fixed-angle": Protocol("fixed-angle", None, setpoint=True, frozen=("drive", "plate")),
    "source-speed": Protocol(
        "source-speed",
        "source_speed",
        setpoint=True,
        frozen=("drive", "plate"),
        replace={"pump": "flow_source"},
        actuators={"source": "pump.u"},
    ),
    "valve-flow": Protocol("valve-flow", "valve_flow"),
    "needle": Protocol("needle", "source"),
    "metered-speed": Protocol("metered-speed", "speed", speed="meter-pid"),
    "drive-speed": Protocol("drive-speed", "speed", speed="drive-pid"),
}

#: the protocol of each circuit family when the scenario's command kind does not choose one
CIRCUIT_PROTOCOL = {"pump-relief": "angle", "valve-bench": "valve-flow", "motor-needle": "needle"}


def protocol_for(scenario) -> Protocol:
    """The protocol a scenario runs: the full circuits by ``command.kind``, the benches by circuit,
    a circuit whose file names a protocol by that name (its speed command only)."""
    if scenario.circuit in CIRCUIT_PROTOCOL:
        return PROTOCOLS[CIRCUIT_PROTOCOL[scenario.circuit]]
    named = load_circuit(scenario.circuit).protocol
    if named is not None:
        if scenario.command_kind != "speed":
            raise ValueError(
                f"circuit {scenario.circuit!r} runs a speed command (protocol {named!r}), "
                f"not command.kind = {scenario.command_kind!r}"
            )
        if named not in PROTOCOLS:
            raise ValueError(
                f"circuit {scenario.circuit!r}: unknown protocol {named!r} (protocols: {', '.join(PROTOCOLS)})"
            )
        return PROTOCOLS[named]
    return PROTOCOLS[scenario.command_kind]
