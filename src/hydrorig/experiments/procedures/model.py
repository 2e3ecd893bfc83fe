"""``model-constants``: numbers the thesis derives from its parameters alone (Eq B.6 and
Section B.1 from Appendix C's DC motor values; the pump's displacement at full stroke)."""

from __future__ import annotations

import math

from ...components.dc_motor import transfer_function_b6
from ...components.pump import displacement, flow_coefficient
from ...units import DEG, LPM
from ..spec import Field
from .base import Procedure

FIELDS: dict[str, Field] = {
    "pump.full_stroke": Field("quantity", "rad", default=20 * DEG, lo=0.0, hi=45 * DEG),
}


def _run(ctx) -> None:
    g = ctx.pset.get
    num, a1, a0 = transfer_function_b6(
        g("dc_motor.resistance"),
        g("dc_motor.inductance"),
        g("dc_motor.torque_constant"),
        g("dc_motor.back_emf"),
        g("dc_motor.inertia"),
        g("dc_motor.viscous"),
    )
    wn = math.sqrt(a0)
    zeta = a1 / (2 * wn)
    th = ctx.exp.get("pump.full_stroke")
    dp = displacement(th, g("pump.n_pistons"), g("pump.piston_area"), g("pump.pitch_radius"))
    q = flow_coefficient(
        g("pump.speed"), g("pump.n_pistons"), g("pump.piston_area"), g("pump.pitch_radius")
    ) * math.tan(th)
    for k, v in (
        ("b6.num", num),
        ("b6.s1", a1),
        ("b6.s0", a0),
        ("b6.wn", wn),
        ("b6.zeta", zeta),
        ("pump.max_displacement", dp),
        ("pump.max_flow_lpm", q / LPM),
    ):
        ctx.scalar(k, v)
    ctx.row(quantity="Eq B.6 numerator", value=num, unit="1/(V s^3)")
    ctx.row(quantity="Eq B.6 s coefficient", value=a1, unit="1/s")
    ctx.row(quantity="Eq B.6 s^0 coefficient", value=a0, unit="1/s^2")
    ctx.row(quantity="natural frequency", value=wn, unit="rad/s")
    ctx.row(quantity="damping ratio", value=zeta, unit="-")
    ctx.row(quantity="pump displacement at full stroke", value=dp, unit="m^3/rad")
    ctx.row(quantity="pump flow at full stroke", value=q / LPM, unit="l/min")
    ctx.note(
        f"Eq B.6 from this set's voltage-mode DC motor values (R, L, K_t, K_b, J_d, B_d; docs/conventions.md, parameter sets: B.6 is the "
        f"voltage-mode motor alone): {num:.4g} / (s (s^2 + {a1:.4g} s + {a0:.4g})), w_n = {wn:.4g} rad/s, "
        f"zeta = {zeta:.3g}. Pump at {th / DEG:g} deg: D_p = {dp:.4g} m^3/rad, {q / LPM:.1f} l/min at "
        f"{g('pump.speed'):g} rad/s (the thesis states 19 l/min as the pump's maximum, Sections 2.3.3, 4.2.1; the "
        "model keeps Appendix C's values, docs/conventions.md, errata)."
    )
    ctx.advance()


PROCEDURE = Procedure("model-constants", FIELDS, _run, lambda exp: 1, None, __doc__ or "")
