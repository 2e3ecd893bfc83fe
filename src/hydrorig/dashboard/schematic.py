"""The circuit as an SVG schematic (ISO 1219-like symbols) with a run's end-of-run values.

Which parts are drawn follows the circuit file (``circuit/data/<name>.toml``): the DC motor and
swashplate, the pump (or the needle valve's supply), the pressure node, RV1, the bypass servo
valve (drawn open or closed), the hydraulic motor with its load valve RV2 and the flywheel, the
bench relief valve, the accumulator.  Values are SI converted to the display units (MPa, l/min,
deg, rad/s, A, V).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from html import escape

from ..circuit import load_circuit

#: a valve command or flow above these counts as open (V, m^3/s)
OPEN_V, OPEN_Q = 0.01, 1e-7

BLUE, GREY, INK, RED, GREEN = "#1f5fa8", "#9a9a9a", "#222", "#c0392b", "#1e8449"


def _types(circuit: str) -> dict[str, str]:
    """Instance name -> component type of a shipped circuit ({} where it cannot be read)."""
    try:
        return {i.name: i.type for i in load_circuit(circuit).instances}
    except Exception:
        return {}


def _n(v: float | None, digits: int = 3) -> str:
    if v is None or not math.isfinite(v):
        return "—"
    if abs(v) < 5e-4:
        v = 0.0
    return f"{v:.{digits}g}"


def _lpm(q: float | None) -> str:
    return _n(None if q is None else q * 6e4) + " l/min"


def _text(
    x: float,
    y: float,
    s: str,
    size: int = 11,
    anchor: str = "middle",
    color: str = INK,
    cls: str = "",
    weight: str = "normal",
) -> str:
    c = f' class="{cls}"' if cls else ""
    return (
        f'<text x="{x:.0f}" y="{y:.0f}" font-size="{size}" text-anchor="{anchor}" fill="{color}" '
        f'font-weight="{weight}"{c}>{escape(s)}</text>'
    )


def _line(pts: list[tuple[float, float]], color: str = INK, width: float = 2.0, dash: str = "") -> str:
    d = " ".join(f"{x:.0f},{y:.0f}" for x, y in pts)
    da = f' stroke-dasharray="{dash}"' if dash else ""
    return f'<polyline points="{d}" fill="none" stroke="{color}" stroke-width="{width}"{da}/>'


def _tank(x: float, y: float) -> str:
    return _line([(x - 14, y - 10), (x - 14, y), (x + 14, y), (x + 14, y - 10)], INK, 1.6)


def _pump(x: float, y: float, variable: bool = True) -> str:
    s = f'<circle cx="{x}" cy="{y}" r="24" fill="white" stroke="{INK}" stroke-width="2"/>'
    s += f'<polygon points="{x - 8},{y - 10} {x + 8},{y - 10} {x},{y - 23}" fill="{INK}"/>'
    if variable:
        s += _line([(x - 24, y + 22), (x + 24, y - 22)], INK, 1.4)
        s += f'<polygon points="{x + 24},{y - 22} {x + 14},{y - 19} {x + 20},{y - 13}" fill="{INK}"/>'
    return s


def _motor(x: float, y: float) -> str:
    s = f'<circle cx="{x}" cy="{y}" r="24" fill="white" stroke="{INK}" stroke-width="2"/>'
    s += f'<polygon points="{x - 8},{y - 23} {x + 8},{y - 23} {x},{y - 11}" fill="{INK}"/>'
    return s


def _relief(x: float, y: float) -> str:
    """A relief valve: a square with an offset arrow and a spring, the inlet at the top."""
    s = f'<rect x="{x - 16}" y="{y - 16}" width="32" height="32" fill="white" stroke="{INK}" stroke-width="1.8"/>'
    s += _line([(x - 6, y - 16), (x - 6, y + 16)], INK, 1.2)
    s += f'<polygon points="{x - 6},{y + 10} {x - 10},{y + 2} {x - 2},{y + 2}" fill="{INK}"/>'
    s += _line([(x + 16, y), (x + 22, y - 5), (x + 26, y + 5), (x + 30, y - 5), (x + 34, y + 5)], INK, 1.2)
    return s


def _servo(x: float, y: float, is_open: bool, present: bool) -> str:
    """The servo valve as two cells: the active one with a through arrow (open) or blocked (closed)."""
    color = GREEN if (present and is_open) else (GREY if not present else INK)
    dash = "" if present else ' stroke-dasharray="4 3"'
    s = f'<g class="hr-valve hr-valve-{"open" if is_open and present else "closed"}">'
    s += (
        f'<rect x="{x - 30}" y="{y - 16}" width="60" height="32" fill="white" stroke="{color}" '
        f'stroke-width="1.8"{dash}/>'
    )
    s += _line([(x, y - 16), (x, y + 16)], color, 1.2)
    if is_open and present:
        s += _line([(x - 15, y - 16), (x - 15, y + 16)], color, 2.2)
        s += f'<polygon points="{x - 15},{y + 12} {x - 20},{y + 2} {x - 10},{y + 2}" fill="{color}"/>'
    else:
        s += _line([(x - 15, y - 16), (x - 15, y - 4)], color, 1.6) + _line(
            [(x - 21, y - 4), (x - 9, y - 4)], color, 1.6
        )
        s += _line([(x - 15, y + 16), (x - 15, y + 4)], color, 1.6) + _line(
            [(x - 21, y + 4), (x - 9, y + 4)], color, 1.6
        )
    s += _line([(x + 8, y - 10), (x + 22, y + 10)], color, 1.0) + _line([(x + 22, y - 10), (x + 8, y + 10)], color, 1.0)
    s += "</g>"
    return s


def schematic_svg(
    circuit: str,
    end: Mapping[str, float] | None,
    *,
    bypass: bool = True,
    flywheel: bool = False,
    pressure_value: float | None = None,
    width: int = 600,
) -> str:
    """The schematic of ``circuit`` with the end-of-run values ``end`` (result columns, SI), drawn
    in a 640 x 300 box scaled to ``width`` pixels."""
    types = _types(circuit)
    kinds = set(types.values())
    e = dict(end or {})
    g = e.get
    has_pump = "pump" in kinds
    has_motor = "hydraulic_motor" in kinds
    has_bypass_slot = "servo_valve" in kinds
    servo_is_test = has_bypass_slot and not has_motor  # the valve bench's valve under test
    bypass_present = has_bypass_slot and (bypass or servo_is_test)
    has_bench_relief = types.get("relief") == "relief_valve"
    has_acc = "accumulator" in kinds
    has_needle = "needle_valve" in kinds
    W, H = 640, 300
    y_line, y_tank = 62, 282
    p = [
        f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {W} {H}" width="{width}" '
        f'height="{round(width * H / W)}" class="hr-schematic" data-circuit="{escape(circuit)}" '
        f'font-family="sans-serif">',
        f'<rect x="0" y="0" width="{W}" height="{H}" fill="#fbfbfb" stroke="#ddd"/>',
    ]
    pres = g("pump_pressure_Pa")
    x_src, x_rv1, x_servo, x_load = 100, 250, 360, 490
    right = x_load + 10 if (has_motor or has_bench_relief) else x_servo + 10
    p.append(_line([(x_src, y_line), (right, y_line)], BLUE, 3))
    p.append(f'<circle cx="{x_src + 75}" cy="{y_line}" r="4" fill="{BLUE}"/>')
    p.append(
        _text(
            x_src + 75,
            y_line - 14,
            f"P = {_n(None if pres is None else pres / 1e6)} MPa",
            14,
            color=BLUE,
            cls="hr-v-pressure",
            weight="bold",
        )
    )
    if has_pump:
        y_p = 150
        p.append(_line([(x_src, y_p - 24), (x_src, y_line)], BLUE, 3))
        p.append(_pump(x_src, y_p, variable=True))
        p.append(_line([(x_src, y_p + 24), (x_src, y_tank - 10)], INK, 1.6) + _tank(x_src, y_tank))
        p.append(_text(x_src + 30, y_p - 34, f"Q = {_lpm(g('pump_flow_m3_s'))}", 11, "start", cls="hr-v-pump-flow"))
        p.append(_text(x_src + 30, y_p + 40, f"leak {_lpm(g('leak_flow_m3_s'))}", 10, "start", GREY, cls="hr-v-leak"))
        p.append(_text(x_src + 30, y_p + 4, "pump", 11, "start"))
        # the prime mover on the shaft, the DC motor on the swashplate
        p.append(_line([(38, y_p), (x_src - 24, y_p)], INK, 1.4, "5 3"))
        p.append(f'<circle cx="26" cy="{y_p}" r="12" fill="white" stroke="{INK}" stroke-width="1.6"/>')
        p.append(_text(26, y_p + 4, "M", 11))
        if "dc_motor" in kinds:
            y_d = 214
            p.append(
                f'<rect x="10" y="{y_d - 14}" width="44" height="28" rx="4" fill="white" '
                f'stroke="{INK}" stroke-width="1.6"/>'
            )
            p.append(_text(32, y_d + 4, "DC", 11))
            p.append(_line([(54, y_d - 6), (x_src - 16, y_p + 18)], INK, 1.2, "3 2"))
            p.append(_text(10, y_d + 32, f"θ = {_n(g('swash_deg'))} deg", 11, "start", cls="hr-v-angle"))
            p.append(_text(10, y_d + 47, f"i = {_n(g('dc_current_A'))} A", 11, "start", cls="hr-v-current"))
    elif has_needle:
        y_p = 150
        p.append(_line([(x_src, y_p - 18), (x_src, y_line)], BLUE, 3))
        p.append(f'<circle cx="{x_src}" cy="{y_p}" r="18" fill="white" stroke="{INK}" stroke-width="2"/>')
        p.append(_text(x_src, y_p + 4, "Ps", 11))
        p.append(_text(x_src - 26, y_p + 4, "supply", 11, "end"))
        xn = x_src + 40
        p.append(
            f'<path d="M{xn - 8},{y_line - 12} Q{xn},{y_line} {xn - 8},{y_line + 12} M{xn + 8},{y_line - 12} '
            f'Q{xn},{y_line} {xn + 8},{y_line + 12}" fill="none" stroke="{INK}" stroke-width="1.6"/>'
        )
        p.append(_text(xn, y_line + 28, "needle", 10))
        p.append(_text(xn, y_line + 42, f"Q = {_lpm(g('pump_flow_m3_s'))}", 10, cls="hr-v-pump-flow"))
    if has_acc:
        xs = x_src + 85
        p.append(_line([(xs, y_line), (xs, 130)], BLUE, 2.4))
        p.append(
            f'<rect x="{xs - 12}" y="130" width="24" height="56" rx="12" fill="white" stroke="{INK}" '
            f'stroke-width="1.8"/>'
        )
        p.append(_line([(xs - 12, 158), (xs + 12, 158)], INK, 1.2))
        p.append(_text(xs, 204, "accumulator", 10))
        if g("accumulator_flow_m3_s") is not None:
            p.append(_text(xs, 218, f"Q = {_lpm(g('accumulator_flow_m3_s'))}", 10))
    # RV1, the safety relief valve
    xs, yv = x_rv1, 170
    p.append(_line([(xs, y_line), (xs, yv - 16)], BLUE, 2.4))
    p.append(_relief(xs, yv))
    p.append(_line([(xs, yv + 16), (xs, y_tank - 10)], INK, 1.6) + _tank(xs, y_tank))
    p.append(_text(xs - 22, yv - 24, "RV1", 11, "end"))
    p.append(_text(xs - 8, yv + 40, f"Q = {_lpm(g('relief_flow_m3_s'))}", 10, "end", cls="hr-v-relief-flow"))
    if has_bypass_slot:
        xs, yv = x_servo, 170
        q = g("bypass_flow_m3_s") or 0.0
        u = g("valve_cmd") or 0.0
        is_open = bypass_present and (abs(u) > OPEN_V or abs(q) > OPEN_Q)
        color = BLUE if bypass_present else GREY
        p.append(_line([(xs, y_line), (xs, yv - 16)], color, 2.4, "" if bypass_present else "4 3"))
        p.append(_servo(xs, yv, is_open, bypass_present))
        p.append(_line([(xs, yv + 16), (xs, y_tank - 10)], INK if bypass_present else GREY, 1.6) + _tank(xs, y_tank))
        p.append(_text(xs, yv - 26, "servo valve (under test)" if servo_is_test else "bypass servo valve", 11))
        if bypass_present:
            state = "open" if is_open else "closed"
            p.append(
                _text(
                    xs + 36,
                    yv + 4,
                    state,
                    12,
                    "start",
                    GREEN if is_open else RED,
                    cls="hr-v-valve-state",
                    weight="bold",
                )
            )
            p.append(_text(xs + 36, yv + 32, f"Q = {_lpm(q)}", 10, "start", cls="hr-v-bypass-flow"))
            p.append(_text(xs + 36, yv + 46, f"u = {_n(u)} V", 10, "start", cls="hr-v-valve-cmd"))
            mx = g("bypass_flow_max_m3_s")
            if mx is not None and not servo_is_test:
                p.append(_text(xs + 36, yv + 60, f"max {_lpm(mx)}", 10, "start", GREY))
        else:
            p.append(_text(xs + 36, yv + 4, "bypass off", 12, "start", GREY, cls="hr-v-valve-state"))
    if has_motor:
        xs, ym = x_load, 140
        p.append(_line([(xs, y_line), (xs, ym - 24)], BLUE, 2.4))
        p.append(_motor(xs, ym))
        p.append(_line([(xs + 24, ym), (xs + 40, ym)], INK, 1.4, "5 3"))
        x_lab = xs + 34
        if flywheel:
            p.append(f'<rect x="{xs + 40}" y="{ym - 20}" width="9" height="40" fill="#555" class="hr-flywheel"/>')
            x_lab = xs + 56
        p.append(_text(xs - 30, ym - 24, "motor", 11, "end"))
        p.append(
            _text(
                x_lab,
                ym - 8,
                f"ω = {_n(g('motor_speed_rad_s'))} rad/s",
                13,
                "start",
                BLUE,
                cls="hr-v-speed",
                weight="bold",
            )
        )
        p.append(_text(x_lab, ym + 10, f"Q = {_lpm(g('motor_flow_m3_s'))}", 10, "start", cls="hr-v-motor-flow"))
        yv = 218
        if "load_relief" in kinds:
            p.append(_line([(xs, ym + 24), (xs, yv - 16)], INK, 1.8))
            p.append(_relief(xs, yv))
            p.append(_line([(xs, yv + 16), (xs, y_tank - 10)], INK, 1.6) + _tank(xs, y_tank))
            p.append(
                _text(
                    xs + 42,
                    yv + 4,
                    f"RV2 {_n(pressure_value)} MPa" if pressure_value is not None else "RV2",
                    11,
                    "start",
                    cls="hr-v-rv2",
                )
            )
        else:
            p.append(_line([(xs, ym + 24), (xs, y_tank - 10)], INK, 1.6) + _tank(xs, y_tank))
    elif has_bench_relief:
        xs, yv = x_load, 170
        p.append(_line([(xs, y_line), (xs, yv - 16)], BLUE, 2.4))
        p.append(_relief(xs, yv))
        p.append(_line([(xs, yv + 16), (xs, y_tank - 10)], INK, 1.6) + _tank(xs, y_tank))
        p.append(
            _text(
                xs,
                yv - 26,
                f"relief {_n(pressure_value)} MPa" if pressure_value is not None else "relief",
                11,
                cls="hr-v-bench-relief",
            )
        )
    p.append(_text(W - 8, 18, f"circuit: {circuit}", 11, "end", GREY))
    p.append(_text(8, 18, "end-of-run values", 11, "start", GREY))
    p.append("</svg>")
    return "".join(p)
