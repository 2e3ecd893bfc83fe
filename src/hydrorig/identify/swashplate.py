"""Swashplate torques from ramp tests (Appendix B.4): friction (Eq B.20) and the pressure and
rotation torques (Eqs B.21-B.23, Table B.1).

**The tests, as the thesis ran them.**  The pump runs against the relief valve near its
outlet; the swashplate is driven by the DC motor under the preliminary PID of Appendix B.3
(Table 3.3's PID 1) following a ramp command; the torque the motor applies is measured
through the current of a brush DC motor of known torque sensitivity (0.28 N m/A, Appendix
A.7), the angle by the RVIT, the pressure by the transducer at the pump outlet
(:mod:`hydrorig.identify.measurement` models each).

- Friction (B.4.1, Figures B.5, B.6): relief fully open (the pump pressure is then about
  0.35 MPa, rising with the flow); a ramp forward 0 -> 20 deg and back at one constant speed
  per test, repeated at several speeds.  At the same angle and pressure the pressure and
  rotation torques cancel between the two directions, leaving Eq B.20,
  T_f = T_fc + B_p omega = (T_d1 - T_d2)/2, from the regions away from the stops.  A line
  through T_f(omega) gives T_fc (intercept) and B_p (slope).
- Pressure and rotation torques (B.4.2, Figures B.7-B.9): a 1 deg/s ramp from 1 deg at relief
  settings 0 to 7.6 MPa (0.69 MPa steps: 12 curves).  T_d - T_f (friction from B.4.1) against
  the angle at each pressure (Figure B.8) is re-gridded into torque-pressure curves at
  3, 4, ..., 19 deg (17 curves, Figure B.9), each fitted by a line; Eq B.22,
  T_d - T_f = S_1 + S_2 theta - K_p1 P + K_p2 P theta, by least squares over all points.

The viscous coefficient identified from the motor's torque includes the drive motor's own
rotor damping B_d (the model's shaft damping is B_p + B_d, Eq B.3): ``rotor_viscous`` is
subtracted to report B_p (the default, 1.43e-3 N m s/rad of Appendix C, is 0.5 % of B_p).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

import hydrorig as hr

from ..io import DataLog
from ..params import ParameterSet
from ..plotting.identify import plot_friction, plot_pressure_torque
from ._data import B3_CONTROLLER, DEG, MPA, as_logs, as_pset, fmt_files, make_log, moving_average
from .measurement import Measurement
from .result import Estimate, Identification, IdentificationError, linear_regression

__all__ = [
    "FRICTION_FIELDS",
    "friction_test",
    "identify_swashplate_friction",
    "pressure_torque_test",
    "identify_pressure_torque",
    "DEFAULT_SPEEDS",
    "DEFAULT_PRESSURES",
]

FRICTION_FIELDS = {"t": "s", "angle": "rad", "torque": "N*m", "pressure": "Pa"}
DEFAULT_SPEEDS = (2.0, 5.0, 10.0, 20.0, 40.0)  # deg/s (Figure B.6 spans several speeds)
DEFAULT_PRESSURES = tuple(round(0.69 * i, 2) for i in range(12))  # MPa: 0 ... 7.59 (12 curves, Figure B.8)
DEFAULT_GRID = tuple(float(a) for a in range(3, 20))  # deg: the 17 torque-pressure curves of Figure B.9
_LABEL = "Appendix B.4.1, Eq B.20, Figures B.5-B.6"
_LABEL_P = "Appendix B.4.2, Eqs B.21-B.23, Figures B.7-B.9, Table B.1"


def _ramp_run(pset: ParameterSet, times, values, relief: float, seed: int, ripple: bool):
    sc = hr.make_scenario(
        **{
            "scenario.name": "identification-ramp",
            "scenario.circuit": "pump-relief",
            "scenario.duration": float(times[-1]),
            "scenario.seed": int(seed),
            "command.times": list(times),
            "command.values": list(values),
            "command.interpolation": "linear",
            "bench.relief_setting": float(relief),
            "ripple.enabled": bool(ripple),
            **B3_CONTROLLER,
        },
        params=pset,
    )
    return hr.simulate(sc)


def _measured(r, pset: ParameterSet, meas: Measurement, salt: int) -> dict[str, np.ndarray]:
    torque = pset["dc_motor.torque_constant"] * r["dc_current_A"]  # K_t i applied to the yoke (Eq B.3)
    return {
        "t": r.t.copy(),
        "angle": meas.measure("angle", np.radians(r["swash_deg"]), salt=salt),
        "torque": meas.torque(torque, salt=salt),
        "pressure": meas.measure("pressure", r["pump_pressure_Pa"], salt=salt),
    }


_UNITS = {"t": "s", "angle": "deg", "torque": "N*m", "pressure": "MPa"}


# ----------------------------------------------------------------------------- friction test
def friction_test(
    params: ParameterSet | str | None = "thesis",
    speeds: Sequence[float] = DEFAULT_SPEEDS,
    *,
    angles: tuple[float, float] = (1.0, 19.0),
    relief: float = 0.0,
    measurement: Measurement | None = None,
    overrides: Mapping | None = None,
    out_dir: str | Path | None = None,
    ripple: bool = False,
) -> list[DataLog]:
    """Make the data of the friction test (Appendix B.4.1) on the virtual rig.

    One log per ramp speed of ``speeds`` [deg/s]: held at ``angles[0]`` [deg] 0.5 s, ramp to
    ``angles[1]``, held 0.3 s, ramp back, held 0.5 s; relief valve at ``relief`` [Pa] (0: fully
    open).  Columns t, angle, torque (through the brush motor, A.7), pressure, measured with
    ``measurement`` (default: Appendix A scatter, seed 0).  Written as CSV under ``out_dir``
    when given.  ``params``: the rig's parameter set (a set, a name or a path), with the dotted
    ``overrides``; ``ripple``: the ripple sources (pump, motor, tachometer) on.
    """
    pset = as_pset(params, overrides)
    meas = measurement or Measurement()
    a0, a1 = angles
    logs = []
    for n, sp in enumerate(speeds):
        if not sp > 0:
            raise ValueError(f"ramp speed {sp} deg/s must be > 0")
        T = (a1 - a0) / sp
        pts = [(0.0, a0), (0.5, a0), (0.5 + T, a1), (0.8 + T, a1), (0.8 + 2 * T, a0), (1.3 + 2 * T, a0)]
        r = _ramp_run(pset, [t for t, _ in pts], [v * DEG for _, v in pts], relief, meas.seed + n, ripple)
        sig = _measured(r, pset, meas, salt=n)
        logs.append(
            make_log(
                f"swashplate-friction-{sp:g}degps",
                sig,
                _UNITS,
                out_dir,
                f"hydrorig virtual rig: swashplate friction test (Appendix B.4.1), ramp {sp:g} deg/s, "
                f"relief {relief / MPA:g} MPa, set {pset.name}",
            )
        )
    return logs


def _passes(log: DataLog, lo: float, hi: float, what: str) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays of the forward and the backward pass through [lo, hi] rad."""
    th = log["angle"]
    imax = int(np.argmax(_smooth(th, 25)))
    inside = (th >= lo) & (th <= hi)
    fwd = np.flatnonzero(inside[:imax])
    bwd = imax + np.flatnonzero(inside[imax:])
    return fwd, bwd


def _smooth(x: np.ndarray, n: int) -> np.ndarray:
    return moving_average(x, n)


def _pass_speed(log: DataLog, idx: np.ndarray, what: str, tol: float) -> tuple[float, float]:
    """Constant speed of one pass [rad/s] by a line through theta(t); error if not constant."""
    if idx.size < 20:
        raise IdentificationError(
            log.path,
            what,
            f"too few points in the analysis window ({idx.size})",
            "a ramp through the angle window with at least 20 samples each way",
        )
    t, th = log["t"][idx], log["angle"][idx]
    b, cov, _, _ = linear_regression(t, th)
    h = idx.size // 2
    b1 = linear_regression(t[:h], th[:h])[0][1]
    b2 = linear_regression(t[h:], th[h:])[0][1]
    if b[1] == 0 or abs(b1 - b2) > tol * abs(b[1]) or np.sign(b1) != np.sign(b2):
        raise IdentificationError(
            log.path,
            what,
            f"the ramp never reaches a constant speed in the analysis window "
            f"({math.degrees(b1):.3g} deg/s in the first half, {math.degrees(b2):.3g} in the second)",
            f"constant speed within {100 * tol:g} % (Eq B.20 needs zero acceleration)",
        )
    return float(b[1]), float(math.sqrt(cov[1, 1]))


def identify_swashplate_friction(
    data,
    mapping=None,
    *,
    window: tuple[float, float] = (4.0, 16.0),
    bin_width: float = 0.5,
    rotor_viscous: float = 1.43e-3,
    speed_tol: float = 0.15,
    figure: str | Path | None = None,
    sensors: Mapping | None = None,
) -> Identification:
    """T_fc and B_p from forward/backward ramps at several speeds (Eq B.20, Figure B.6).

    Parameters
    ----------
    data : DataLog, path, or a list of them
        One ramp test (forward and back) per speed; fields t [s], angle [rad], torque [N m],
        pressure [Pa] (``mapping``: ``FIELD=COLUMN[unit]``, see :func:`hydrorig.io.read_log`).
    window : (deg, deg)
        Angles used (the thesis used the regions away from the 0 and 20 deg transients).
    bin_width : deg
        The two directions are compared at the same angle in bins of this width.
    rotor_viscous : N m s/rad
        Drive-motor rotor damping subtracted from the fitted slope (B = B_p + B_d).
    speed_tol : float
        A pass whose two halves differ in speed by more than this fraction is rejected.
    figure : path, optional
        Write Figure B.6 (T_f against speed, fit and 95 % band) and a Figure B.5-style ramp.
    sensors : mapping of kind -> calibration, optional
        Transducer calibrations (:func:`hydrorig.identify.load_sensor_calibrations`) for raw
        logs mapped ``FIELD=COLUMN[V]@KIND``, e.g. ``angle=RVIT[V]@angle`` (volts -> deg -> rad).

    Returns
    -------
    Identification
        ``coulomb`` (swashplate.coulomb) and ``viscous`` (swashplate.viscous) with 95 % intervals.
    """
    logs = as_logs(data, FRICTION_FIELDS, mapping, sensors=sensors)
    lo, hi = math.radians(window[0]), math.radians(window[1])
    edges = np.arange(lo, hi + 1e-12, math.radians(bin_width))
    rows = []
    for log in logs:
        fwd, bwd = _passes(log, lo, hi, "angle")
        if fwd.size < 20 or bwd.size < 20:
            raise IdentificationError(
                log.path,
                log.sources.get("angle", "angle"),
                f"no forward and backward pass through {window[0]:g}-{window[1]:g} deg "
                f"({fwd.size} and {bwd.size} samples)",
                "a ramp up and back down (Figure B.5)",
            )
        w1, s1 = _pass_speed(log, fwd, log.sources.get("angle", "angle"), speed_tol)
        w2, s2 = _pass_speed(log, bwd, log.sources.get("angle", "angle"), speed_tol)
        if not (w1 > 0 > w2):
            raise IdentificationError(
                log.path,
                "angle",
                "the first pass must increase the angle and the second decrease it",
                "forward then backward (Figure B.5)",
            )
        th, T = log["angle"], log["torque"]
        b1 = np.digitize(th[fwd], edges)
        b2 = np.digitize(th[bwd], edges)
        diffs = []
        for b in np.intersect1d(b1, b2):
            m1, m2 = T[fwd][b1 == b], T[bwd][b2 == b]
            if m1.size >= 2 and m2.size >= 2:
                diffs.append(0.5 * (m1.mean() - m2.mean()))  # Eq B.20
        if len(diffs) < 3:
            raise IdentificationError(log.path, "angle", "too few angle bins with both directions", "widen the window")
        d = np.asarray(diffs)
        speed = 0.5 * (w1 - w2)
        rows.append(
            {
                "file": log.path,
                "speed_rad_s": speed,
                "tf_Nm": float(d.mean()),
                "tf_se": float(d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else math.nan,
                "speed_fwd": w1,
                "speed_bwd": w2,
                "bins": int(d.size),
            }
        )
    if len(rows) < 2:
        raise IdentificationError(
            logs[0].path,
            "speeds",
            f"too few points: {len(rows)} ramp speed(s)",
            "ramps at two or more speeds (three or more for an interval)",
        )
    w = np.array([r["speed_rad_s"] for r in rows])
    tf = np.array([r["tf_Nm"] for r in rows])
    if np.ptp(w) < 0.2 * w.max():
        raise IdentificationError(
            logs[0].path,
            "speeds",
            "the ramp speeds are too close to separate Coulomb and viscous friction",
            "speeds spanning at least a factor of 1.25",
        )
    se = np.array([r["tf_se"] for r in rows])
    wt = 1.0 / np.maximum(np.where(np.isfinite(se), se, np.nanmax(se) if np.isfinite(se).any() else 1.0), 1e-6) ** 2
    b, cov, dof, res = linear_regression(w, tf, wt)
    if dof <= 0:
        cov = np.diag([math.inf, math.inf])
    est = {
        "coulomb": Estimate.from_fit(
            "coulomb", b[0], math.sqrt(cov[0, 0]), dof, unit="N*m", key="swashplate.coulomb", symbol="T_fc"
        ),
        "viscous": Estimate.from_fit(
            "viscous",
            b[1] - rotor_viscous,
            math.sqrt(cov[1, 1]),
            dof,
            unit="N*m*s/rad",
            key="swashplate.viscous",
            symbol="B_p",
            note=f"slope {b[1]:.5g} minus the drive rotor's {rotor_viscous:.3g}",
        ),
    }
    ident = Identification(
        "swashplate-friction",
        _LABEL,
        est,
        fmt_files(logs),
        details={
            "points": rows,
            "fit": {"intercept": b[0], "slope": b[1], "cov": cov.tolist(), "residuals": res.tolist()},
            "rotor_viscous": rotor_viscous,
            "window_deg": window,
        },
    )
    if figure is not None:
        ident.figure = plot_friction(ident, logs, figure)
    return ident


# ----------------------------------------------------------------------------- pressure torque
def pressure_torque_test(
    params: ParameterSet | str | None = "thesis",
    pressures: Sequence[float] = DEFAULT_PRESSURES,
    *,
    speed: float = 1.0,
    angles: tuple[float, float] = (1.0, 20.0),
    measurement: Measurement | None = None,
    overrides: Mapping | None = None,
    out_dir: str | Path | None = None,
    ripple: bool = False,
) -> list[DataLog]:
    """Make the data of the pressure-torque test (Appendix B.4.2, Figure B.7) on the virtual rig.

    One log per relief setting of ``pressures`` [MPa]: held at ``angles[0]`` [deg] 1 s, a
    ``speed`` [deg/s] ramp to ``angles[1]`` (the 20 deg stop), held 1 s.  Columns t, angle,
    torque, pressure, measured with ``measurement`` (default: Appendix A scatter, seed 0);
    written as CSV under ``out_dir`` when given.  ``params``: the rig's parameter set (a set, a
    name or a path), with the dotted ``overrides``; ``ripple``: the ripple sources (pump, motor,
    tachometer) on.
    """
    pset = as_pset(params, overrides)
    meas = measurement or Measurement()
    a0, a1 = angles
    T = (a1 - a0) / speed
    pts = [(0.0, a0), (1.0, a0), (1.0 + T, a1), (2.0 + T, a1)]
    logs = []
    for n, p in enumerate(pressures):
        r = _ramp_run(pset, [t for t, _ in pts], [v * DEG for _, v in pts], p * MPA, meas.seed + 100 + n, ripple)
        sig = _measured(r, pset, meas, salt=100 + n)
        logs.append(
            make_log(
                f"pressure-torque-{p:g}MPa",
                sig,
                _UNITS,
                out_dir,
                f"hydrorig virtual rig: pressure-torque test (Appendix B.4.2), relief {p:g} MPa, "
                f"ramp {speed:g} deg/s, set {pset.name}",
            )
        )
    return logs


def identify_pressure_torque(
    data,
    mapping=None,
    *,
    friction: Identification | tuple[float, float] = (0.36, 0.28 + 1.43e-3),
    grid: Sequence[float] = DEFAULT_GRID,
    half_width: float = 0.25,
    min_pressure: float = 0.0,
    figure: str | Path | None = None,
    sensors: Mapping | None = None,
) -> Identification:
    """S_1, S_2, K_p1, K_p2 from the ramp family (Eqs B.21-B.23, Figures B.8-B.9).

    Parameters
    ----------
    data : DataLog, path, or list
        One forward ramp (constant speed) per pressure; fields t, angle, torque, pressure.
    friction : Identification or (T_fc [N m], B [N m s/rad])
        The friction to remove, T_f = T_fc + B omega (Eq B.9); an :class:`Identification` of
        :func:`identify_swashplate_friction` (its slope, B_p + B_d, is used).
    grid : deg
        Angles of the torque-pressure curves (Figure B.9: 3 to 19 deg).
    half_width : deg
        Samples within this of a grid angle give that curve's point.
    min_pressure : Pa
        Leave out points below (the thesis notes friction dominates below about 1 MPa).
    figure : path, optional
        Where to draw the torque-pressure curves and the fit (none by default).
    sensors : mapping of kind -> calibration, optional
        Transducer calibrations for raw logs mapped ``FIELD=COLUMN[V]@KIND`` (e.g.
        ``pressure=P1[V]@pressure``: volts -> MPa -> Pa); see :func:`hydrorig.io.read_log`.
    """
    logs = as_logs(data, FRICTION_FIELDS, mapping, sensors=sensors)
    if isinstance(friction, Identification):
        tfc = friction.value("coulomb")
        bsh = friction.details.get("fit", {}).get(
            "slope", friction.value("viscous") + friction.details.get("rotor_viscous", 0.0)
        )
    else:
        tfc, bsh = friction
    if len(logs) < 3:
        raise IdentificationError(
            logs[0].path,
            "pressures",
            f"too few points: {len(logs)} pressure level(s)",
            "ramps at three or more relief settings (Figure B.8 has 12)",
        )
    grid_r = np.radians(np.asarray(grid, float))
    hw = math.radians(half_width)
    curves: list[dict[str, Any]] = []  # per log: (speed, theta_j, T_j, P_j) arrays
    pts = []  # (theta, P, T) for the single-equation fit
    for log in logs:
        th = log["angle"]
        imax = int(np.argmax(_smooth(th, 25)))
        # the forward ramp: rising part, away from the start and from the 20 deg stop
        seg = np.arange(0, imax + 1)
        inside = seg[(th[seg] >= grid_r.min() - 2 * hw) & (th[seg] <= grid_r.max() + 2 * hw)]
        w, _ = _pass_speed(log, inside, log.sources.get("angle", "angle"), 0.2)
        if w <= 0:
            raise IdentificationError(
                log.path, "angle", "the ramp does not increase the angle", "a forward ramp (Figure B.7)"
            )
        tdf = log["torque"] - (tfc + bsh * w)  # T_d - T_f (Eq B.21 at zero acceleration)
        row_t, row_T, row_P = [], [], []
        for a in grid_r:
            m = inside[np.abs(th[inside] - a) <= hw]
            if m.size < 3:
                row_t.append(np.nan)
                row_T.append(np.nan)
                row_P.append(np.nan)
                continue
            row_t.append(th[m].mean())
            row_T.append(tdf[m].mean())
            row_P.append(log["pressure"][m].mean())
        curves.append(
            {"file": log.path, "speed": w, "theta": np.array(row_t), "T": np.array(row_T), "P": np.array(row_P)}
        )
    # re-grid: torque-angle curves -> torque-pressure curves (Figure B.9)
    lines = []
    for j, a in enumerate(grid_r):
        P = np.array([c["P"][j] for c in curves])
        T = np.array([c["T"][j] for c in curves])
        th = np.array([c["theta"][j] for c in curves])
        ok = np.isfinite(P) & np.isfinite(T) & (P >= min_pressure)
        if ok.sum() >= 3:
            b, cov, dof, _ = linear_regression(P[ok], T[ok])
            lines.append(
                {"index": j, "angle_deg": math.degrees(a), "intercept": b[0], "slope": b[1], "cov": cov, "dof": dof}
            )
            pts += [(th[k], P[k], T[k]) for k in np.flatnonzero(ok)]
    if len(lines) < 3:
        raise IdentificationError(
            logs[0].path,
            "angle",
            "too few torque-pressure curves (angles reached at three or more pressures)",
            f"ramps covering {grid[0]:g}-{grid[-1]:g} deg",
        )
    arr = np.array(pts)
    th, P, T = arr[:, 0], arr[:, 1], arr[:, 2]
    X = np.column_stack([np.ones_like(th), th, -P, P * th])  # Eq B.22: S1 + S2 th - Kp1 P + Kp2 P th
    b, cov, dof, res = linear_regression(th, T, design=X)
    se = np.sqrt(np.diag(cov))
    # the thesis's two-stage route (per-angle lines, then lines through their coefficients)
    la = np.radians([ln["angle_deg"] for ln in lines])
    ia = np.array([ln["intercept"] for ln in lines])
    sa = np.array([ln["slope"] for ln in lines])
    bi = linear_regression(la, ia)[0]
    bs = linear_regression(la, sa)[0]
    est = {
        "s1": Estimate.from_fit("s1", b[0], se[0], dof, unit="N*m", key="swashplate.s1", symbol="S_1"),
        "s2": Estimate.from_fit("s2", b[1], se[1], dof, unit="N*m/rad", key="swashplate.s2", symbol="S_2"),
        "kp1": Estimate.from_fit("kp1", b[2], se[2], dof, unit="N*m/Pa", key="swashplate.kp1", symbol="K_p1"),
        "kp2": Estimate.from_fit("kp2", b[3], se[3], dof, unit="N*m/(Pa*rad)", key="swashplate.kp2", symbol="K_p2"),
    }
    ident = Identification(
        "pressure-torque",
        _LABEL_P,
        est,
        fmt_files(logs),
        details={
            "curves": curves,
            "lines": lines,
            "fit": b.tolist(),
            "cov": cov.tolist(),
            "rms_residual_Nm": float(np.sqrt(np.mean(res**2))),
            "two_stage": {"s1": bi[0], "s2": bi[1], "kp1": -bs[0], "kp2": bs[1]},
            "friction": (tfc, bsh),
            "min_pressure": min_pressure,
        },
    )
    ident.notes.append(
        f"friction removed: T_f = {tfc:.4g} N m + {bsh:.4g} N m s/rad x omega; "
        f"two-stage (per-angle lines) route: S1 {bi[0]:.4g}, S2 {bi[1]:.4g}, Kp1 {-bs[0]:.4g}, Kp2 {bs[1]:.4g}"
    )
    if figure is not None:
        ident.figure = plot_pressure_torque(ident, figure)
    return ident
