"""Metering valves of the Chapter 1 circuits: a spool with two linked lands, P -> A and B -> T.

Not on the thesis's rig as a metering valve (the rig's Moog 760 is a bypass, Figure 4.4(c)):
the flow-modulating valve of the valve-controlled and load-sensing circuits (Figures 1.1,
1.13, 1.14).  A four-way proportional valve "can be considered as two variable orifices
(upstream and downstream to the actuator) which are linked together" (Section 1.2.1, Figure
1.3(a)); here

- the spool: its opening x (1 = fully open) follows the command u as the servo valve's
  second order (Eq D.3 with the coil current replaced by the command's fraction of full
  opening, clip(u / u_full, -1, 1)): x'' = w_n^2 (u/u_full - x) - 2 xi w_n x'; a two-stage
  (servo) valve's pilot needs supply pressure, and its spool runs on the pilot's clock as the
  bypass valve's does (components/servo_valve.py, f = clip((P_s - P_min)/(P_full - P_min), 0,
  1)); a direct-operated proportional valve has no pilot (f = 1);
- the meter-in land P -> A: the orifice equation (components/orifice.py) with the land's
  coefficient scaled by the opening, Q = k (max(x, 0) + x_0) sqrt(P_s - P_A), k =
  Q_rated / sqrt(dP_rated) (the valve's rated flow at its rated drop), x_0 the null leakage
  of a closed spool (a negative spool position blocks: the motor turns one way);
- the meter-out land B -> T (a separate part, ``meter_out``, on the motor's return, reading
  the same spool): the drop that the return flow needs through the same land,
  dP = q^2 / (k (max(x, 0) + x_0))^2 (the orifice equation inverted), added to the pressure
  downstream.  With the flywheel a load that overruns cannot be held by meter-in alone; the
  meter-out land brakes it.  Its switch is ``load.flywheel`` (off: no drop, the return goes
  straight to RV2).

Energy: the metering losses (P_s - P_A) Q and (P_B - P_T) q.
"""

from __future__ import annotations

import math

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State
from .orifice import drop_for_flow, orifice_flow


@jit
def pilot_clock(p_s: float, p_min: float, inv_span: float) -> float:
    """Fraction (0-1) of the spool's speed the pilot gives at supply P_s [Pa] (as
    servo_valve.pilot_factor); inv_span = 1/(P_full - P_min), 0 for a valve without pilot (f = 1)."""
    if inv_span <= 0.0:
        return 1.0
    f = (p_s - p_min) * inv_span
    return min(max(f, 0.0), 1.0)


@jit
def spool_rates(
    x: float, v: float, u: float, p_s: float, u_full: float, wn: float, zeta: float, p_min: float, inv_span: float
) -> tuple[float, float]:
    """(x', v') of the spool opening x [1] and its rate v [1/s]: Eq D.3 with the command's
    fraction of full opening clip(u/u_full, -1, 1) for the coil current, on the pilot's clock."""
    cmd = min(max(u / u_full, -1.0), 1.0)
    f = pilot_clock(p_s, p_min, inv_span)
    return f * v, f * (wn * wn * (cmd - x) - 2.0 * zeta * wn * v)


@jit
def land_opening(x: float, x_0: float) -> float:
    """The land's open fraction: the spool opening, a negative one blocking, plus the null
    leakage x_0 of a closed spool [1]."""
    return max(x, 0.0) + x_0


@jit
def meter_in_flow(x: float, p_s: float, p_a: float, k: float, x_0: float, dp_lam: float) -> float:
    """Q = k (max(x, 0) + x_0) sqrt(P_s - P_A) [m^3/s] through the P -> A land (the orifice
    equation, Merritt 1967 Chapter 3, with its laminar region; signed)."""
    return orifice_flow(p_s - p_a, k * land_opening(x, x_0), dp_lam)


@jit
def metering_loss(p_s: float, p_a: float, q: float) -> float:
    """Power dropped across the meter-in land, (P_s - P_A) Q [W]."""
    return (p_s - p_a) * q


@jit
def meter_out_pressure(q: float, x: float, p_t: float, on: float, k: float, x_0: float, dp_lam: float) -> float:
    """The pressure upstream of the B -> T land, P_T + dP(q) [Pa], dP the drop that passes the
    return flow q through k (max(x, 0) + x_0) (the orifice equation inverted); ``on`` = 0: no land."""
    if on == 0.0:
        return p_t
    return p_t + drop_for_flow(q, k * land_opening(x, x_0), dp_lam)


@jit
def pass_flow(q: float) -> float:
    """The return flow, passed on downstream [m^3/s]."""
    return q


@jit
def pass_pressure(p: float) -> float:
    """A pressure passed on upstream [Pa]."""
    return p


@jit
def meter_out_loss(p: float, p_t: float, q: float) -> float:
    """Power dropped across the meter-out land, (P_B - P_T) q [W] (P_B = ``p``, the motor's outlet)."""
    return (p - p_t) * q


#: keys of each valve class: the two-stage servo valve (the rig's Moog 760 class, its dynamics
#: and pilot the bypass valve's keys) and a direct-operated proportional valve (no pilot)
_KEYS = {
    "metering_valve": {
        "rated_flow": "metering_valve.rated_flow",
        "rated_drop": "servo_valve.rated_drop",
        "wn": "servo_valve.natural_freq",
        "zeta": "servo_valve.damping",
        "p_min": "servo_valve.pilot_min_pressure",
        "p_full": "servo_valve.pilot_full_pressure",
        "dp_lam": "servo_valve.laminar_drop",
        "x_0": "metering_valve.null_leakage",
        "u_full": "metering_valve.full_command",
    },
    "proportional_valve": {
        "rated_flow": "proportional_valve.rated_flow",
        "rated_drop": "proportional_valve.rated_drop",
        "wn": "proportional_valve.natural_freq",
        "zeta": "proportional_valve.damping",
        "dp_lam": "proportional_valve.laminar_drop",
        "x_0": "proportional_valve.null_leakage",
        "u_full": "metering_valve.full_command",
    },
}


def _derive(v, opts):
    out = {"k": v["rated_flow"] / math.sqrt(v["rated_drop"])}
    if "p_full" in v:
        out["inv_span"] = 1.0 / (v["p_full"] - v["p_min"])
    else:
        out["p_min"], out["inv_span"] = 0.0, 0.0
    return out


def _stiffness(v, ctx):
    # the spool's own time scale, and the land's conductance fully open at its rated drop,
    # Q_r / (2 dP_r), against the smaller node (the steeper laminar slope near zero drop is
    # passed in transients only: the circuits keep their margin across the land)
    g = 0.5 * v["rated_flow"] / v["rated_drop"]
    caps = [c for c in (ctx.cap("p_s"), ctx.cap("p_a")) if c == c]
    out = [1.0 / (v["wn"] * (v["zeta"] + math.sqrt(v["zeta"] ** 2 + 1.0)))]
    return out + ([min(caps) / g] if caps else [])


def _valve(section: str):
    keys = _KEYS[section]

    def declare(opts: Options) -> Component:
        """The spool and its meter-in land P -> A (module docstring)."""
        params = [
            Param("rated_flow", keys["rated_flow"], "m^3/s", "Q_rated, full opening at the rated drop"),
            Param("rated_drop", keys["rated_drop"], "Pa", "dP_rated"),
            Param("wn", keys["wn"], "rad/s", "spool natural frequency w_n (Eq D.3)"),
            Param("zeta", keys["zeta"], "1", "spool damping xi (Eq D.3)"),
            Param("dp_lam", keys["dp_lam"], "Pa", "laminar below"),
            Param("x_0", keys["x_0"], "1", "null leakage of a closed spool"),
            Param("u_full", keys["u_full"], "V", "command of full opening"),
        ]
        derived = [Param("k", None, "m^3/(s*Pa^0.5)", "land coefficient Q_rated/sqrt(dP_rated)")]
        if "p_full" in keys:
            params += [
                Param("p_min", keys["p_min"], "Pa", "pilot stops below"),
                Param("p_full", keys["p_full"], "Pa", "pilot at full speed from"),
            ]
            derived += [Param("inv_span", None, "1/Pa")]
        else:
            derived += [Param("p_min", None, "Pa", "no pilot: 0"), Param("inv_span", None, "1/Pa", "no pilot: 0")]
        return Component(
            section,
            __doc__,
            tuple(params),
            (State("x", "1", "spool opening, 1 = full"), State("v", "1/s", "spool opening rate")),
            (
                Port("u", "command", "in", "V", doc="valve command (the speed loop's output)"),
                Port("p_s", "pressure", "in", "Pa", doc="supply (P port)"),
                Port("p_a", "pressure", "in", "Pa", doc="motor inlet (A port)"),
                Port("q", "flow", "out", "m^3/s", doc="meter-in flow P -> A"),
                Port("x", "factor", "out", "1", state="x", doc="the spool, for the meter-out land"),
            ),
            (Equation(spool_rates, ("d_x", "d_v")), Equation(meter_in_flow, ("q",))),
            records=(Record("q", "m^3/s"), Record("x", "1")),
            derive=_derive,
            derived=tuple(derived),
            stiffness=_stiffness,
            powers=Equation(metering_loss, ("loss_metering",)),
        )

    return declare


def _meter_out(section: str):
    keys = _KEYS[section]

    def declare(opts: Options) -> Component:
        """The B -> T land on the motor's return, on the same spool (module docstring); in
        series before the load relief valve RV2, on with ``load.flywheel``."""
        params = (
            Param("rated_flow", keys["rated_flow"], "m^3/s", "the meter-in land's: a symmetric spool"),
            Param("rated_drop", keys["rated_drop"], "Pa", "dP_rated"),
            Param("dp_lam", keys["dp_lam"], "Pa", "laminar below"),
            Param("x_0", keys["x_0"], "1", "null leakage"),
            Param("on", "load.flywheel", "1", "1 with the flywheel (meter in and out), else 0"),
        )
        return Component(
            "meter_out" if section == "metering_valve" else "proportional_meter_out",
            declare.__doc__,
            params,
            (),
            (
                Port("x", "factor", "in", "1", doc="the spool opening (the metering valve's x)"),
                Port("q", "flow", "in", "m^3/s", doc="the motor's return flow"),
                Port("p_t", "pressure", "in", "Pa", doc="downstream (RV2)"),
                Port("p_t_hold", "pressure", "in", "Pa", doc="what downstream holds at rest"),
                Port("p", "pressure", "out", "Pa", doc="the motor's outlet"),
                Port("p_hold", "pressure", "out", "Pa", doc="held at rest (downstream's)"),
                Port("q_t", "flow", "out", "m^3/s", doc="the flow on to RV2"),
            ),
            (
                Equation(meter_out_pressure, ("p",)),
                Equation(pass_flow, ("q_t",)),
                Equation(pass_pressure, ("p_hold",)),
            ),
            derive=lambda v, o: {"k": v["rated_flow"] / math.sqrt(v["rated_drop"])},
            derived=(Param("k", None, "m^3/(s*Pa^0.5)"),),
            powers=Equation(meter_out_loss, ("loss_meter_out",)),
        )

    return declare


def parameter_specs() -> list[dict]:
    """The parameter-set keys the metering valves add (and the gains of the speed loop that
    drives them): key, SI unit, symbol, meaning, bounds, the unit shown to users."""
    flow = dict(unit="m^3/s", lo=1e-6, hi=1e-1, edge_unit="l/min")
    return [
        dict(key="metering_valve.rated_flow", symbol="Q_r", meaning="servo metering valve: rated flow", **flow),
        dict(
            key="metering_valve.null_leakage",
            unit="",
            symbol="x_0",
            meaning="servo metering valve: null leakage (fraction of full opening)",
            lo=0.0,
            hi=0.1,
        ),
        dict(
            key="metering_valve.full_command",
            unit="V",
            symbol="u_full",
            meaning="metering valves: command of full opening",
            lo=1e-3,
            hi=100.0,
        ),
        dict(key="proportional_valve.rated_flow", symbol="Q_r", meaning="proportional valve: rated flow", **flow),
        dict(
            key="proportional_valve.rated_drop",
            unit="Pa",
            symbol="dP_r",
            meaning="proportional valve: drop of the rated flow",
            lo=1e3,
            hi=35e6,
            edge_unit="MPa",
        ),
        dict(
            key="proportional_valve.natural_freq",
            unit="rad/s",
            symbol="w_n",
            meaning="proportional valve: spool natural frequency",
            lo=1.0,
            hi=1e4,
        ),
        dict(
            key="proportional_valve.damping",
            unit="",
            symbol="xi",
            meaning="proportional valve: spool damping",
            lo=0.05,
            hi=5.0,
        ),
        dict(
            key="proportional_valve.laminar_drop",
            unit="Pa",
            symbol="dP_lam",
            meaning="proportional valve: laminar below this drop",
            lo=1.0,
            hi=5e6,
            edge_unit="MPa",
        ),
        dict(
            key="proportional_valve.null_leakage",
            unit="",
            symbol="x_0",
            meaning="proportional valve: null leakage (fraction of full opening)",
            lo=0.0,
            hi=0.1,
        ),
        dict(
            key="meter_controller.kp",
            unit="V/(rad/s)",
            symbol="K_p",
            meaning="metering valve speed loop: proportional gain",
            require_unit=True,
        ),
        dict(
            key="meter_controller.ki",
            unit="V/rad",
            symbol="K_i",
            meaning="metering valve speed loop: integral gain",
            require_unit=True,
        ),
        dict(
            key="meter_controller.kd",
            unit="V*s^2/rad",
            symbol="K_d",
            meaning="metering valve speed loop: derivative gain",
            require_unit=True,
        ),
        dict(
            key="meter_controller.derivative_filter",
            unit="s",
            symbol="T_f",
            meaning="metering valve speed loop: derivative low-pass time constant",
            lo=0.0,
            hi=1.0,
            edge_unit="ms",
        ),
        dict(
            key="meter_controller.output_limit",
            unit="V",
            symbol="-",
            meaning="metering valve speed loop: output limit",
            lo=0.0,
            lo_open=True,
            hi=100.0,
        ),
    ]


COMPONENTS = {
    "metering_valve": _valve("metering_valve"),
    "proportional_valve": _valve("proportional_valve"),
    "meter_out": _meter_out("metering_valve"),
    "proportional_meter_out": _meter_out("proportional_valve"),
}
