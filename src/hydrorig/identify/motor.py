"""Hydraulic motor friction from the pressure-speed test (Section D.2, Figure D.3).

**The test, as the thesis ran it** (Section D.2): the motor's outlet to tank, its inlet fed
from the pump through a needle valve on a short pipe, the inlet pressure measured at the
motor; then

1) the pump pressure (relief valve) and flow (full stroke) set to the maximum;
2) the needle valve closed, so no flow reaches the motor;
3) the needle opened slowly until the motor starts: the highest inlet pressure at that
   moment is the static (break-away) friction;
4) the needle opened slowly and continuously to fully open (maximum pump flow);
5) the needle closed slowly and continuously until the motor stops;
6) steps 1-5 repeated several times.

With the outlet at tank, Eq D.7 at (nearly) constant speed gives P D_m = T_fm + B_m omega:
the pressure-speed points lie on a line whose intercept is the Coulomb friction pressure
(0.9 MPa) and whose slope the "pressure" viscous coefficient (18700 Pa s/rad); times D_m
they give T_fm = 2.14 N m and B_m = 0.044 N m s/rad; the break-away pressure (1.37 MPa) times
D_m the static friction T_sm = 3.28 N m.  The opening and closing branches are fitted apart
too (Figure D.3 shows hysteresis between them).

The virtual rig is the ``motor-needle`` circuit (the needle opening is the command, the
supply held by the relief valve at ``bench.supply_pressure``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import numpy as np

import hydrorig as hr

from ..io import DataLog
from ..params import ParameterSet
from ..plotting.identify import plot_motor_friction
from ._data import MPA, as_logs, as_pset, fmt_files, make_log, moving_average
from .measurement import Measurement
from .result import Estimate, Identification, IdentificationError, linear_regression

__all__ = ["MOTOR_FIELDS", "motor_friction_test", "identify_motor_friction"]

MOTOR_FIELDS = {"t": "s", "pressure": "Pa", "speed": "rad/s"}
_LABEL = "Section D.2, Eq D.7, Figure D.3"
_UNITS = {"t": "s", "pressure": "MPa", "speed": "rad/s", "opening": ""}


def motor_friction_test(
    params: ParameterSet | str | None = "thesis",
    *,
    cycles: int = 3,
    open_time: float = 20.0,
    close_time: float = 20.0,
    hold: float = 1.0,
    crack: tuple[float, float] = (0.002, 4.0),
    supply: float | None = None,
    measurement: Measurement | None = None,
    overrides: Mapping | None = None,
    out_dir: str | Path | None = None,
) -> list[DataLog]:
    """Make the data of the motor friction test (Section D.2, six steps) on the virtual rig.

    One log: ``cycles`` times (step 6) the needle held closed ``hold`` s (step 2), cracked open
    slowly to ``crack[0]`` over ``crack[1]`` s, so that the motor starts on a slowly rising
    pressure (step 3: "opened slowly until the motor started"), opened linearly to fully open
    over ``open_time`` s (step 4) and closed over ``close_time`` s (step 5).  ``supply`` [Pa]
    (step 1, default the scenario's 13.8 MPa).  Columns t, pressure (motor inlet), speed
    (tachometer), opening (the needle command).

    ``params``: the parameter set of the rig (a set, a name or a path); ``overrides``: dotted
    keys applied to it; ``measurement``: the measuring chain (default :class:`Measurement`());
    ``out_dir``: where to write the log as CSV (none by default).
    """
    pset = as_pset(params, overrides)
    meas = measurement or Measurement()
    pts = [(0.0, 0.0)]
    t = 0.0
    for _ in range(int(cycles)):
        c0, ct = crack
        pts += [
            (t + hold, 0.0),
            (t + hold + ct, c0),
            (t + hold + ct + open_time, 1.0),
            (t + hold + ct + open_time + close_time, 0.0),
        ]
        t += hold + ct + open_time + close_time
    pts.append((t + hold, 0.0))
    keys = {
        "scenario.name": "motor-friction-test",
        "scenario.circuit": "motor-needle",
        "scenario.duration": pts[-1][0],
        "command.times": [p[0] for p in pts],
        "command.values": [p[1] for p in pts],
        "command.interpolation": "linear",
    }
    if supply is not None:
        keys["bench.supply_pressure"] = float(supply)
    r = hr.simulate(hr.make_scenario(**keys), params=pset)
    opening = np.interp(r.t, [p[0] for p in pts], [p[1] for p in pts])
    sig = {
        "t": r.t.copy(),
        "pressure": meas.measure("pressure", r["pump_pressure_Pa"], salt=1),
        "speed": meas.measure("speed", r["motor_speed_rad_s"], salt=2),
        "opening": opening,
    }
    return [
        make_log(
            "motor-friction",
            sig,
            _UNITS,
            out_dir,
            f"hydrorig virtual rig: hydraulic motor friction test (Section D.2), {cycles} cycles, set {pset.name}",
        )
    ]


def _events(t: np.ndarray, w: np.ndarray, on: float, off: float, rest: float) -> list[tuple[int, int]]:
    """(from, start) index pairs: the speed rises through ``on`` after resting below ``off`` for
    at least ``rest`` s; ``from`` is the sample after the motor last ran (above ``on``), so the
    pair spans the whole stop including any stick-slip before the start."""
    out = []
    dt = float(np.median(np.diff(t)))
    n_rest = max(1, int(rest / dt))
    below = 0
    armed = False
    last_on = -1
    for i, x in enumerate(w):
        if x < off:
            below += 1
            if below >= n_rest:
                armed = True
        else:
            below = 0
        if x > on:
            if armed:
                out.append((last_on + 1, i))
                armed = False
            last_on = i
    return out


def _breakaway(t: np.ndarray, p: np.ndarray, p10: np.ndarray, r0: int, i: int, drop: float) -> float | None:
    """Inlet pressure at the first break-away in [r0, i]: the first sharp drop of the pressure
    after its slow rise (stick-slip repeats it at the same pressure), its peak value from a
    quadratic through the 0.2 s of raw pressure before it."""
    dt = float(np.median(np.diff(t)))
    lag = max(1, int(round(0.02 / dt)))
    seg = np.arange(r0, max(r0, i - lag))
    if seg.size < 2:
        return None
    d = p10[seg + lag] - p10[seg]
    # a drop from near the highest pressure of the stop (drops elsewhere, e.g. as the motor
    # stops at the end of the previous closing, are not break-aways)
    top = float(p10[r0 : i + 1].max())
    hits = np.flatnonzero((d < -drop) & (p10[seg] > top - 0.5 * drop))
    if hits.size == 0:
        return None
    k = seg[hits[0]]
    lo, hi = max(r0, k - lag), min(len(p) - 1, k + lag)
    ib = lo + int(np.argmax(p10[lo : hi + 1]))
    j1 = max(1, ib - max(1, int(0.002 / dt)))
    j0 = max(r0, j1 - int(0.2 / dt))
    if j1 - j0 < 10:
        return float(p10[ib])
    tt = t[j0:j1] - t[ib]
    bb = linear_regression(tt, p[j0:j1], design=np.column_stack([np.ones_like(tt), tt, tt**2]))[0]
    return float(bb[0])


def identify_motor_friction(
    data,
    mapping=None,
    *,
    displacement: float = 2.38e-6,
    start_speed: float = 5.0,
    rest_speed: float = 2.0,
    fit_min_speed: float = 15.0,
    fit_max_fraction: float = 0.95,
    breakaway_drop: float = 0.3e6,
    smooth: float = 0.025,
    figure: str | Path | None = None,
    sensors: Mapping | None = None,
) -> Identification:
    """T_sm, T_fm and B_m from the pressure-speed test (Section D.2, Figure D.3).

    Parameters
    ----------
    data : DataLog, path, or list
        Logs of the test (fields t [s], pressure [Pa] at the motor inlet, speed [rad/s]).
    displacement : m^3/rad
        D_m, to turn pressures into torques (T = P D_m); Appendix C's 2.38e-6 by default.
    start_speed, rest_speed : rad/s
        A start (break-away) is the speed rising through ``start_speed`` after at least 0.2 s
        below ``rest_speed``.  Its static pressure is the inlet pressure at the first break-away
        before it: the first drop of the pressure by more than ``breakaway_drop`` [Pa] within
        20 ms after its slow rise (the motor slips; stick-slip repeats at the same pressure),
        valued by a quadratic through the 0.2 s of pressure before the peak (a maximum of noisy
        samples would be biased high).
    fit_min_speed : rad/s
        The line is fitted to samples faster than this (clear of the stick-slip region) and
        slower than ``fit_max_fraction`` of the top speed (clear of the flow limit).
    smooth : s
        Moving-average window for the pressure and speed (noise; the test is quasi-static).
    figure : path, optional
        Where to draw the fit (pressure against speed with the fitted line); none by default.
    sensors : mapping of kind -> calibration, optional
        Transducer calibrations (:func:`hydrorig.identify.load_sensor_calibrations`) for raw
        logs mapped ``FIELD=COLUMN[V]@KIND``, e.g. ``pressure=P2[V]@pressure`` (V -> MPa -> Pa),
        ``speed=Tach[V]@tachometer`` (V -> rad/s).
    """
    logs = as_logs(data, MOTOR_FIELDS, mapping, optional=("opening",), sensors=sensors)
    dm = float(displacement)
    peaks: list = []
    branch_pts: dict[str, list] = {"opening": [], "closing": []}
    allw, allp = [], []
    for log in logs:
        t = log["t"]
        dt = float(np.median(np.diff(t)))
        n = max(1, int(round(smooth / dt)))
        p = moving_average(log["pressure"], n)
        w = moving_average(log["speed"], n)
        ev = _events(t, w, start_speed, rest_speed, 0.2)
        raw_p = log["pressure"]
        p10 = moving_average(raw_p, max(1, int(round(0.01 / dt))))
        for r0, i in ev:
            pb = _breakaway(t, raw_p, p10, r0, i, breakaway_drop)
            if pb is not None:
                peaks.append(pb)
        top = float(np.percentile(w, 99.5))
        if top < 2 * fit_min_speed:
            raise IdentificationError(
                log.path,
                log.sources.get("speed", "speed"),
                f"the motor never turns fast enough for the friction line (top speed {top:.3g} rad/s)",
                f"speeds well above {fit_min_speed:g} rad/s (open the needle valve fully, step 4)",
            )
        m = (w > fit_min_speed) & (w < fit_max_fraction * top)
        acc = np.gradient(moving_average(w, 10 * n), t)
        for name, sel in (("opening", m & (acc >= 0)), ("closing", m & (acc < 0))):
            branch_pts[name].append((w[sel], p[sel]))
        # decimate to the smoothing window (neighbouring samples of a moving average are not independent)
        idx = np.flatnonzero(m)[::n]
        allw.append(w[idx])
        allp.append(p[idx])
    W, P = np.concatenate(allw), np.concatenate(allp)
    if W.size < 10:
        raise IdentificationError(
            logs[0].path,
            "speed",
            f"too few points on the friction line ({W.size})",
            "a slow opening and closing of the needle valve (steps 4-5)",
        )
    b, cov, dof, res = linear_regression(W, P)
    if not peaks:
        raise IdentificationError(
            logs[0].path,
            logs[0].sources.get("speed", "speed"),
            "no start of the motor from rest found",
            "open the needle from closed until the motor starts (step 3)",
        )
    pk = np.asarray(peaks)
    if pk.size > 1:
        ps_se, ps_dof = float(pk.std(ddof=1) / math.sqrt(pk.size)), pk.size - 1
    else:  # one start: the interval from the pressure noise after smoothing
        ps_se, ps_dof = float(np.std(res) / math.sqrt(max(1, n))), 1
    branches = {}
    for name, parts in branch_pts.items():
        bw = np.concatenate([x for x, _ in parts]) if parts else np.array([])
        bp = np.concatenate([y for _, y in parts]) if parts else np.array([])
        if bw.size >= 10:
            bb, bc, bd, _ = linear_regression(bw, bp)
            branches[name] = {"coulomb_Pa": bb[0], "slope_Pa_s": bb[1], "n": int(bw.size)}
    est = {
        "static_friction": Estimate.from_fit(
            "static_friction",
            pk.mean() * dm,
            ps_se * dm,
            ps_dof,
            unit="N*m",
            key="hydraulic_motor.static_friction",
            symbol="T_sm",
            note=f"break-away pressure {pk.mean() / MPA:.4g} MPa over {pk.size} start(s)",
        ),
        "coulomb": Estimate.from_fit(
            "coulomb",
            b[0] * dm,
            math.sqrt(cov[0, 0]) * dm,
            dof,
            unit="N*m",
            key="hydraulic_motor.coulomb",
            symbol="T_fm",
            note=f"Coulomb friction pressure {b[0] / MPA:.4g} MPa",
        ),
        "viscous": Estimate.from_fit(
            "viscous",
            b[1] * dm,
            math.sqrt(cov[1, 1]) * dm,
            dof,
            unit="N*m*s/rad",
            key="hydraulic_motor.viscous",
            symbol="B_m",
            note=f"pressure viscous coefficient {b[1]:.5g} Pa s/rad",
        ),
        "static_pressure": Estimate.from_fit("static_pressure", pk.mean(), ps_se, ps_dof, unit="Pa", display="MPa"),
        "coulomb_pressure": Estimate.from_fit(
            "coulomb_pressure", b[0], math.sqrt(cov[0, 0]), dof, unit="Pa", display="MPa"
        ),
        "pressure_viscous": Estimate.from_fit("pressure_viscous", b[1], math.sqrt(cov[1, 1]), dof, unit="Pa*s/rad"),
    }
    ident = Identification(
        "motor-friction",
        _LABEL,
        est,
        fmt_files(logs),
        details={
            "peaks_Pa": pk.tolist(),
            "fit": b.tolist(),
            "branches": branches,
            "displacement": dm,
            "points": (W, P),
            "logs": logs,
            "smooth_samples": n,
        },
    )
    if "opening" in branches and "closing" in branches:
        d = branches["opening"]["coulomb_Pa"] - branches["closing"]["coulomb_Pa"]
        ident.notes.append(
            f"hysteresis: the opening branch's Coulomb pressure is {d / MPA:+.3f} MPa from the closing branch's"
        )
    if figure is not None:
        ident.figure = plot_motor_friction(ident, figure)
    return ident
