"""Pump compensators: a spool that strokes the yoke to hold a pressure (Figures 1.1(c), 1.1(d), 1.14).

Not on the thesis's rig (its PVB5 is stroked by the DC motor).  A pressure-compensated pump
"destrokes the pump (reduces flow) when the pressure exceeds a preset value" (Section 1.3.2);
a load-sensing pump's compensator adjusts the displacement "to deliver the required flow and
maintain a pressure 70-140 kPa higher than the load pressure" (Section 1.2.1).  Both are the
same hydraulic servo: a spring-set spool compares the pump pressure P with a reference
(tank for the pressure compensator, the load-sensing line's pressure P_LS for the
load-sensing one) plus its spring setting dP_set, and meters oil into (or out of) the control
piston that moves the yoke against its bias spring:

- the spool (first-order lag, the spool's own dynamics and the flow forces lumped):
  tau_s x_s' = clip((P - P_ref - dP_set) / dP_span, -1, 1) - x_s, x_s = +-1 at full travel;
- the control piston: the yoke angle moves at a rate proportional to the spool's opening,
  theta' = -w_y x_s (the piston's flow through the spool's metering edge over its area, lumped
  in w_y, the yoke's slew rate with the spool fully open), between the pump's stops
  (0 and 20 deg, Section 3.3): pressure above the setting destrokes, below it the bias spring
  strokes the pump up;

so the yoke integrates the pressure error and the steady state holds P - P_ref = dP_set
exactly (the spool at null).  The rise and settling of the stroke are those of You (1989),
quoted in Section 1.3.2 for the PVB5 (rise 30-50 ms, settling about 60 ms): the spool lag,
span and slew rate are chosen so (parameter file).  The yoke angle drives the thesis's own
pump flow (components/pump.py, Eq B.13); the yoke's inertia and the control flow are not
modelled (a kinematic yoke: the compensator has no energy term of its own).
"""

from __future__ import annotations

from ._jit import jit_scalar as jit
from .declare import Component, Equation, Options, Param, Port, Record, State


@jit
def spool_rate(x_s: float, p: float, p_ref: float, setting: float, inv_span: float, inv_tau: float) -> float:
    """x_s' = (clip((P - P_ref - dP_set)/dP_span, -1, 1) - x_s)/tau_s [1/s]: the spool's lag."""
    e = (p - p_ref - setting) * inv_span
    return (min(max(e, -1.0), 1.0) - x_s) * inv_tau


@jit
def yoke_rate(theta: float, x_s: float, w_y: float, th_min: float, th_max: float) -> float:
    """theta' = -w_y x_s [rad/s] (the control piston), held at a stop it pushes into."""
    w = -w_y * x_s
    if theta >= th_max and w > 0.0:
        return 0.0
    if theta <= th_min and w < 0.0:
        return 0.0
    return w


@jit
def stops(theta: float, th_min: float, th_max: float) -> float:
    """The yoke's angle kept between its stops at the end of a step [rad]."""
    return min(max(theta, th_min), th_max)


@jit
def stop_margins(theta: float, th_min: float, th_max: float) -> tuple[float, float]:
    """(upper, lower) distances to the stops [rad]: a stop is reached at zero."""
    return th_max - theta, theta - th_min


def _compensator(kind: str, setting_key: str, span_key: str):
    def declare(opts: Options) -> Component:
        """The compensator's spool and the yoke angle it sets (module docstring)."""
        params = (
            Param("setting", setting_key, "Pa", "dP_set: the pressure (or margin) held"),
            Param("span", span_key, "Pa", "dP_span: pressure error of full spool travel"),
            Param("tau", "compensator.spool_lag", "s", "tau_s"),
            Param("w_y", "compensator.yoke_rate", "rad/s", "the yoke's slew rate, spool fully open"),
            Param("th_min", "swashplate.min_angle", "rad", "stop"),
            Param("th_max", "swashplate.max_angle", "rad", "stop"),
        )
        return Component(
            kind,
            __doc__,
            params,
            (State("x_s", "1", "spool, +-1 at full travel"), State("theta", "rad", "yoke angle")),
            (
                Port("p", "pressure", "in", "Pa", doc="the pump's pressure"),
                Port(
                    "p_ref",
                    "pressure",
                    "in",
                    "Pa",
                    default=0.0,
                    doc="reference: the load-sensing line (open: tank)",
                ),
                Port("theta", "angle", "out", "rad", state="theta", doc="to the pump"),
            ),
            (Equation(spool_rate, ("d_x_s",)), Equation(yoke_rate, ("d_theta",))),
            after=Equation(stops, ("theta",)),
            records=(Record("theta", "rad"), Record("x_s", "1")),
            derive=lambda v, o: {"inv_span": 1.0 / v["span"], "inv_tau": 1.0 / v["tau"]},
            derived=(Param("inv_span", None, "1/Pa"), Param("inv_tau", None, "1/s")),
            stiffness=lambda v, ctx: [v["tau"]],
            events=Equation(stop_margins, ("m_upper", "m_lower")),
        )

    return declare


def parameter_specs() -> list[dict]:
    """The parameter-set keys of the compensators."""
    mpa = dict(unit="Pa", lo=0.0, lo_open=True, hi=40e6, edge_unit="MPa")
    return [
        dict(key="compensator.pc_setting", symbol="P_c", meaning="pressure compensator: pressure held", **mpa),
        dict(
            key="compensator.pc_span",
            symbol="dP_span",
            meaning="pressure compensator: error of full spool travel",
            **mpa,
        ),
        dict(key="compensator.ls_margin", symbol="dP_m", meaning="load-sensing compensator: margin held", **mpa),
        dict(
            key="compensator.ls_span",
            symbol="dP_span",
            meaning="load-sensing compensator: error of full spool travel",
            **mpa,
        ),
        dict(
            key="compensator.spool_lag",
            unit="s",
            symbol="tau_s",
            meaning="compensator spool time constant",
            lo=1e-5,
            hi=1.0,
            edge_unit="ms",
        ),
        dict(
            key="compensator.yoke_rate",
            unit="rad/s",
            symbol="w_y",
            meaning="yoke slew rate with the compensator spool fully open",
            lo=0.0,
            lo_open=True,
            hi=1000.0,
            edge_unit="deg/s",
        ),
    ]


COMPONENTS = {
    "pressure_compensator": _compensator("pressure_compensator", "compensator.pc_setting", "compensator.pc_span"),
    "ls_compensator": _compensator("ls_compensator", "compensator.ls_margin", "compensator.ls_span"),
}
