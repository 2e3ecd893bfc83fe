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
  swashplate held; the pump replaced by a prescribed flow source).
"""

from __future__ import annotations

from dataclasses import dataclass, field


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
}

#: the protocol of each circuit family when the scenario's command kind does not choose one
CIRCUIT_PROTOCOL = {"pump-relief": "angle", "valve-bench": "valve-flow", "motor-needle": "needle"}


def protocol_for(scenario) -> Protocol:
    """The protocol a scenario runs: the full circuits by ``command.kind``, the benches by circuit."""
    if scenario.circuit in CIRCUIT_PROTOCOL:
        return PROTOCOLS[CIRCUIT_PROTOCOL[scenario.circuit]]
    return PROTOCOLS[scenario.command_kind]
