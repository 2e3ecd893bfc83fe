"""Sensor calibrations (Appendix A): calibration lines with error bands, the flow meter's
square root (Eq A.1), the torque sensitivity of the measuring motor (A.7).

**The tests, as the thesis ran them**: a known input (a voltage for the DAQ, an angle set
through a wire wound on a 19 mm cylinder and an LVDT for the RVIT, dead weights for the
pressure transducer, a laser tachometer for the speed, a position-controlled cylinder for the
flow, an ammeter for the current, weights on a rod for the torque constant) against the
transducer's output; the "calibration equation" is the best-fit line and the "error" the
scatter about it (Figures A.2-A.9).  The flow meter's raw output follows Eq A.1,
Q = sqrt(V / V_fs) Q_fs.

Fields: ``reference`` (the known input, in the kind's input unit) and ``output`` (what the
transducer gave, in its output unit).  The result is a ``[sensors.KIND]`` fragment (slope,
intercept, scatter and the 95 % prediction band): transducer constants are not parameters of
the circuit model, so this fragment is read by tools that convert rig logs, not by the
parameter loader; the torque sensitivity it identifies is the ``kt_cal`` of
:class:`~hydrorig.identify.Measurement` and the 0.28 N m/A the torque tests use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..analysis import flowmeter_sqrt_fit, linear_fit
from ..io import DataLog
from ._data import as_logs, fmt_files, make_log
from .result import Estimate, Identification, IdentificationError

__all__ = ["SENSOR_KINDS", "SensorKind", "sensor_calibration_test", "identify_sensor"]


@dataclass(frozen=True)
class SensorKind:
    """A calibration: input and output units, the nominal slope, the published scatter (on the output)."""

    name: str
    thesis: str
    input_unit: str
    output_unit: str
    slope: float           # output per input (nominal)
    span: tuple[float, float]
    scatter: float         # +- on the output (Appendix A), read as 2 sigma
    what: str


SENSOR_KINDS: dict[str, SensorKind] = {
    "daq-input": SensorKind("daq-input", "Appendix A.1.1, Figure A.2", "V", "V", 1.0, (-10.0, 10.0), 0.015, "DAQ analog input"),
    "daq-output": SensorKind("daq-output", "Appendix A.1.2, Figure A.3", "V", "V", 1.0, (-10.0, 10.0), 0.008, "DAQ analog output"),
    "angle": SensorKind("angle", "Appendix A.2, Figure A.4", "deg", "V", 0.125, (0.0, 20.0), 0.02, "RVIT angular position transducer"),
    "pressure": SensorKind("pressure", "Appendix A.3, Figure A.5", "MPa", "V", 5.0 / 20.7, (0.0, 20.7), 0.05, "pressure transducer"),
    "tachometer": SensorKind("tachometer", "Appendix A.4, Figure A.6", "rad/s", "V", 6.43 / 200.0, (0.0, 200.0), 0.045, "tachometer"),
    "flowmeter": SensorKind("flowmeter", "Appendix A.5, Eq A.1, Figure A.7", "l/min", "V", 19.0, (0.5, 19.0), 0.15 * 3.785411784,
                            "flow meter (raw bridge output, Eq A.1; 'slope' is Q_fs in l/min at V_fs = 10 V, assumed; "
                            "the scatter +-0.15 GPM is on the flow)"),
    "current": SensorKind("current", "Appendix A.6, Figure A.8", "A", "V", 0.5, (0.0, 20.0), 0.05, "current transducer"),
    "torque-constant": SensorKind("torque-constant", "Appendix A.7, Figure A.9", "N*m", "A", 1.0 / 0.28, (0.0, 3.0), 0.15,
                                  "brush DC motor torque sensitivity (current to hold a weighed rod)"),
}

CAL_FIELDS = {"reference": "", "output": ""}


def sensor_calibration_test(kind: str, *, slope: float | None = None, offset: float = 0.0, points: int = 21,
                            seed: int = 0, noise: float = 1.0, out_dir: str | Path | None = None) -> list[DataLog]:
    """Calibration data of one transducer (Appendix A): ``points`` reference inputs over the
    kind's span, the output ``slope x + offset`` plus the published scatter (x ``noise``);
    for the flow meter the raw output of Eq A.1 with Q_fs = ``slope`` l/min at 10 V.
    ``slope`` defaults to the nominal one (:data:`SENSOR_KINDS`)."""
    k = _kind(kind)
    rng = np.random.default_rng([seed, 11])
    x = np.linspace(*k.span, int(points))
    s = k.slope if slope is None else float(slope)
    if k.name == "flowmeter":   # raw output: Eq A.1 inverted, V = V_fs (Q / Q_fs)^2, scatter on the flow
        q = np.clip(x + rng.normal(0.0, 0.5 * k.scatter * noise, x.size), 0.0, None)
        y = 10.0 * (q / s) ** 2 + offset
    else:
        y = s * x + offset + rng.normal(0.0, 0.5 * k.scatter * noise, x.size)
    sig = {"reference": x, "output": y}
    units = {"reference": k.input_unit, "output": k.output_unit}
    log = make_log(f"calibration-{k.name}", sig, {}, out_dir,
                   f"hydrorig virtual calibration: {k.what} ({k.thesis}); reference in {k.input_unit}, output in {k.output_unit}")
    return [DataLog(log.path, log.signals, {"reference": f"reference [{units['reference']}]", "output": f"output [{units['output']}]"},
                    log.columns)]


def _kind(kind: str) -> SensorKind:
    if kind not in SENSOR_KINDS:
        raise IdentificationError("sensor", "kind", f"unknown sensor kind {kind!r}", "one of " + ", ".join(SENSOR_KINDS))
    return SENSOR_KINDS[kind]


def identify_sensor(data, kind: str, mapping=None, *, v_fs: float = 10.0, figure: str | Path | None = None) -> Identification:
    """Calibration line (or Eq A.1) of one transducer from (reference, output) points.

    Returns an :class:`Identification` with ``slope``, ``intercept`` (output units per input
    unit), ``scatter`` (the largest residual, Appendix A's "+-" error) and, for the torque
    constant, ``kt`` [N m/A]; for the flow meter ``q_fs`` [l/min] at ``v_fs`` [V].
    """
    k = _kind(kind)
    logs = as_logs(data, CAL_FIELDS, mapping, min_rows=3)
    x = np.concatenate([l["reference"] for l in logs])
    y = np.concatenate([l["output"] for l in logs])
    if x.size < 3:
        raise IdentificationError(logs[0].path, "reference", f"too few points: {x.size}", "at least 3 calibration points")
    if np.ptp(x) == 0:
        raise IdentificationError(logs[0].path, "reference", "all reference values are equal", "a range of reference inputs")
    est: dict[str, Estimate] = {}
    details: dict = {"x": x, "y": y, "kind": k.name}
    if k.name == "flowmeter":
        fit = flowmeter_sqrt_fit(y, x, v_fs)   # Q = sqrt(V / V_fs) Q_fs
        # interval of q_fs from the residual scatter of Q = c sqrt(V)
        s = np.sqrt(np.clip(y, 0, None))
        res = x - fit.q_fs / math.sqrt(v_fs) * s
        se_c = float(np.sqrt(np.sum(res ** 2) / (x.size - 1)) / math.sqrt(np.sum(s ** 2)))
        est["q_fs"] = Estimate.from_fit("q_fs", fit.q_fs, se_c * math.sqrt(v_fs), x.size - 1, unit=k.input_unit,
                                        note=f"Eq A.1 with V_fs = {v_fs:g} V")
        est["scatter"] = Estimate("scatter", fit.max_abs_error, 0.0, fit.max_abs_error, fit.max_abs_error, unit=k.input_unit,
                                  note="largest flow residual (Appendix A.5: +-0.15 GPM)")
        details["fit"] = fit
    else:
        fit = linear_fit(x, y)
        n = x.size
        se_slope = fit.std_error / math.sqrt(fit.sxx)
        se_icpt = fit.std_error * math.sqrt(1.0 / n + fit.x_mean ** 2 / fit.sxx)
        unit = f"{k.output_unit}/{k.input_unit}"
        est["slope"] = Estimate.from_fit("slope", fit.slope, se_slope, n - 2, unit=unit)
        est["intercept"] = Estimate.from_fit("intercept", fit.intercept, se_icpt, n - 2, unit=k.output_unit)
        est["scatter"] = Estimate("scatter", fit.max_abs_error, 0.0, fit.max_abs_error, fit.max_abs_error, unit=k.output_unit,
                                  note=f"largest residual (the thesis: +-{k.scatter:g} {k.output_unit})")
        bc, bmax = float(fit.band(fit.x_mean)), float(fit.band(x).max())
        est["band95"] = Estimate("band95", bc, 0.0, bc, bc, unit=k.output_unit,
                                 note=f"95 % prediction half-width at the centre ({bmax:.4g} at the ends)")
        if k.name == "torque-constant":
            kt = 1.0 / fit.slope
            est["kt"] = Estimate.from_fit("kt", kt, se_slope / fit.slope ** 2, n - 2, unit="N*m/A",
                                          note="1 / slope (Appendix A.7: 0.28 N m/A)")
        details["fit"] = fit
    ident = Identification(f"sensor:{k.name}", k.thesis, est, fmt_files(logs), details=details)
    if figure is not None:
        from .figures import plot_sensor

        ident.figure = plot_sensor(ident, k, figure)
    return ident


def sensor_fragment(ident: Identification) -> str:
    """The ``[sensors.KIND]`` TOML fragment of a sensor identification (provenance in comments)."""
    k = ident.details["kind"]
    lines = [f"# hydrorig sensor calibration: {SENSOR_KINDS[k].what} ({ident.thesis})",
             f"# data: {', '.join(ident.files)}; date {ident.date}; 95 % confidence intervals",
             "# Transducer constants are not circuit parameters: this table is for converting rig logs.",
             "", "[meta]", f'name = "sensor-{k}"', f'procedure = "{ident.procedure}"', f'thesis = "{ident.thesis}"',
             "data = [" + ", ".join(f'"{f}"' for f in ident.files) + "]", f'date = "{ident.date}"', "", f"[sensors.{k}]"]
    for e in ident.estimates.values():
        ci = f'ci95 = ["{e.lo:.6g} {e.unit}", "{e.hi:.6g} {e.unit}"], ' if e.stderr > 0 else ""
        lines.append(f'{e.name} = {{ value = "{e.value:.8g} {e.unit}", {ci}'
                     f'source = "{ident.procedure} ({ident.thesis}) on {ident.date}"' + (f', note = "{e.note}"' if e.note else "") + " }")
    return "\n".join(lines) + "\n"
