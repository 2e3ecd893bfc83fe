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

**Using the calibrations**: :func:`load_sensor_calibrations` reads one or more fragments into
:class:`SensorCalibration` objects, which convert a transducer's output back to what it
measures (``(V - intercept) / slope``; the flow meter's Eq A.1).  A column mapping
``FIELD=COLUMN[V]@KIND`` then reads a raw-voltage rig log through them
(:func:`hydrorig.io.read_log`, ``sensors=``; ``hydrorig identify ... --sensors FILE``).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis import flowmeter_sqrt_fit, linear_fit
from ..io import DataLog
from ..params import ParameterError
from ..params.loader import read_toml
from ..plotting.identify import plot_sensor
from ..units import UnitError, parse_quantity, to_si
from ._data import as_logs, fmt_files, make_log
from .result import Estimate, Identification, IdentificationError

__all__ = [
    "SENSOR_KINDS",
    "SensorKind",
    "sensor_calibration_test",
    "identify_sensor",
    "sensor_fragment",
    "SensorCalibration",
    "load_sensor_calibrations",
]


@dataclass(frozen=True)
class SensorKind:
    """A calibration: input and output units, the nominal slope, the published scatter (on the output)."""

    name: str
    thesis: str
    input_unit: str
    output_unit: str
    slope: float  # output per input (nominal)
    span: tuple[float, float]
    scatter: float  # +- on the output (Appendix A), read as 2 sigma
    what: str


SENSOR_KINDS: dict[str, SensorKind] = {
    "daq-input": SensorKind(
        "daq-input", "Appendix A.1.1, Figure A.2", "V", "V", 1.0, (-10.0, 10.0), 0.015, "DAQ analog input"
    ),
    "daq-output": SensorKind(
        "daq-output", "Appendix A.1.2, Figure A.3", "V", "V", 1.0, (-10.0, 10.0), 0.008, "DAQ analog output"
    ),
    "angle": SensorKind(
        "angle", "Appendix A.2, Figure A.4", "deg", "V", 0.125, (0.0, 20.0), 0.02, "RVIT angular position transducer"
    ),
    "pressure": SensorKind(
        "pressure", "Appendix A.3, Figure A.5", "MPa", "V", 5.0 / 20.7, (0.0, 20.7), 0.05, "pressure transducer"
    ),
    "tachometer": SensorKind(
        "tachometer", "Appendix A.4, Figure A.6", "rad/s", "V", 6.43 / 200.0, (0.0, 200.0), 0.045, "tachometer"
    ),
    "flowmeter": SensorKind(
        "flowmeter",
        "Appendix A.5, Eq A.1, Figure A.7",
        "l/min",
        "V",
        19.0,
        (0.5, 19.0),
        0.15 * 3.785411784,
        "flow meter (raw bridge output, Eq A.1; 'slope' is Q_fs in l/min at V_fs = 10 V, assumed; "
        "the scatter +-0.15 GPM is on the flow)",
    ),
    "current": SensorKind(
        "current", "Appendix A.6, Figure A.8", "A", "V", 0.5, (0.0, 20.0), 0.05, "current transducer"
    ),
    "torque-constant": SensorKind(
        "torque-constant",
        "Appendix A.7, Figure A.9",
        "N*m",
        "A",
        1.0 / 0.28,
        (0.0, 3.0),
        0.15,
        "brush DC motor torque sensitivity (current to hold a weighed rod)",
    ),
}

CAL_FIELDS = {"reference": "", "output": ""}


def sensor_calibration_test(
    kind: str,
    *,
    slope: float | None = None,
    offset: float = 0.0,
    points: int = 21,
    seed: int = 0,
    noise: float = 1.0,
    out_dir: str | Path | None = None,
) -> list[DataLog]:
    """Calibration data of one transducer (Appendix A): ``points`` reference inputs over the
    kind's span, the output ``slope x + offset`` plus the published scatter (x ``noise``);
    for the flow meter the raw output of Eq A.1 with Q_fs = ``slope`` l/min at 10 V.
    ``slope`` defaults to the nominal one (:data:`SENSOR_KINDS`); ``seed``: of the scatter;
    ``out_dir``: where to write the log as CSV (none by default)."""
    k = _kind(kind)
    rng = np.random.default_rng([seed, 11])
    x = np.linspace(*k.span, int(points))
    s = k.slope if slope is None else float(slope)
    if k.name == "flowmeter":  # raw output: Eq A.1 inverted, V = V_fs (Q / Q_fs)^2, scatter on the flow
        q = np.clip(x + rng.normal(0.0, 0.5 * k.scatter * noise, x.size), 0.0, None)
        y = 10.0 * (q / s) ** 2 + offset
    else:
        y = s * x + offset + rng.normal(0.0, 0.5 * k.scatter * noise, x.size)
    sig = {"reference": x, "output": y}
    units = {"reference": k.input_unit, "output": k.output_unit}
    log = make_log(
        f"calibration-{k.name}",
        sig,
        {},
        out_dir,
        f"hydrorig virtual calibration: {k.what} ({k.thesis}); reference in {k.input_unit}, output in {k.output_unit}",
    )
    return [
        DataLog(
            log.path,
            log.signals,
            {"reference": f"reference [{units['reference']}]", "output": f"output [{units['output']}]"},
            log.columns,
        )
    ]


def _kind(kind: str) -> SensorKind:
    if kind not in SENSOR_KINDS:
        raise IdentificationError(
            "sensor", "kind", f"unknown sensor kind {kind!r}", "one of " + ", ".join(SENSOR_KINDS)
        )
    return SENSOR_KINDS[kind]


def _ratio_unit(out_u: str, in_u: str) -> str:
    """``out/in`` written so that pint reads it as meant (``V/(rad/s)``, ``A/(N*m)``)."""
    return f"{out_u}/({in_u})" if any(c in in_u for c in "*/^") else f"{out_u}/{in_u}"


def identify_sensor(
    data, kind: str, mapping=None, *, v_fs: float = 10.0, figure: str | Path | None = None, sensors=None
) -> Identification:
    """Calibration line (or Eq A.1) of transducer ``kind`` from (reference, output) points:
    ``data`` (logs, paths or a list; fields reference and output) read through ``mapping``;
    ``figure``: where to draw the fit (none by default).

    Returns an :class:`Identification` with ``slope`` (output unit per input unit, e.g.
    V/deg), ``intercept`` (output unit), ``scatter`` (the largest residual, Appendix A's "+-"
    error) and, for the torque constant, ``kt`` [N m/A]; for the flow meter ``q_fs`` [l/min]
    at ``v_fs`` [V].  ``sensors`` (kind -> calibration) is passed to
    :func:`hydrorig.io.read_log` for ``@KIND`` in ``mapping`` (e.g. the output read through
    the DAQ input's own calibration, ``output=AI0[V]@daq-input``).
    """
    k = _kind(kind)
    logs = as_logs(data, CAL_FIELDS, mapping, min_rows=3, sensors=sensors)
    x = np.concatenate([l["reference"] for l in logs])
    y = np.concatenate([l["output"] for l in logs])
    if x.size < 3:
        raise IdentificationError(
            logs[0].path, "reference", f"too few points: {x.size}", "at least 3 calibration points"
        )
    if np.ptp(x) == 0:
        raise IdentificationError(
            logs[0].path, "reference", "all reference values are equal", "a range of reference inputs"
        )
    est: dict[str, Estimate] = {}
    details: dict = {"x": x, "y": y, "kind": k.name}
    if k.name == "flowmeter":
        details["v_fs"] = float(v_fs)
    if k.name == "flowmeter":
        qfit = flowmeter_sqrt_fit(y, x, v_fs)  # Q = sqrt(V / V_fs) Q_fs
        # interval of q_fs from the residual scatter of Q = c sqrt(V)
        s = np.sqrt(np.clip(y, 0, None))
        res = x - qfit.q_fs / math.sqrt(v_fs) * s
        se_c = float(np.sqrt(np.sum(res**2) / (x.size - 1)) / math.sqrt(np.sum(s**2)))
        est["q_fs"] = Estimate.from_fit(
            "q_fs",
            qfit.q_fs,
            se_c * math.sqrt(v_fs),
            x.size - 1,
            unit=k.input_unit,
            note=f"Eq A.1 with V_fs = {v_fs:g} V",
        )
        est["scatter"] = Estimate(
            "scatter",
            qfit.max_abs_error,
            0.0,
            qfit.max_abs_error,
            qfit.max_abs_error,
            unit=k.input_unit,
            note="largest flow residual (Appendix A.5: +-0.15 GPM)",
        )
        details["fit"] = qfit
    else:
        fit = linear_fit(x, y)
        n = x.size
        se_slope = fit.std_error / math.sqrt(fit.sxx)
        se_icpt = fit.std_error * math.sqrt(1.0 / n + fit.x_mean**2 / fit.sxx)
        unit = _ratio_unit(k.output_unit, k.input_unit)
        est["slope"] = Estimate.from_fit("slope", fit.slope, se_slope, n - 2, unit=unit)
        est["intercept"] = Estimate.from_fit("intercept", fit.intercept, se_icpt, n - 2, unit=k.output_unit)
        est["scatter"] = Estimate(
            "scatter",
            fit.max_abs_error,
            0.0,
            fit.max_abs_error,
            fit.max_abs_error,
            unit=k.output_unit,
            note=f"largest residual (the thesis: +-{k.scatter:g} {k.output_unit})",
        )
        bc, bmax = float(fit.band(fit.x_mean)), float(fit.band(x).max())
        est["band95"] = Estimate(
            "band95",
            bc,
            0.0,
            bc,
            bc,
            unit=k.output_unit,
            note=f"95 % prediction half-width at the centre ({bmax:.4g} at the ends)",
        )
        if k.name == "torque-constant":
            kt = 1.0 / fit.slope
            est["kt"] = Estimate.from_fit(
                "kt", kt, se_slope / fit.slope**2, n - 2, unit="N*m/A", note="1 / slope (Appendix A.7: 0.28 N m/A)"
            )
        details["fit"] = fit
    ident = Identification(f"sensor:{k.name}", k.thesis, est, fmt_files(logs), details=details)
    if figure is not None:
        ident.figure = plot_sensor(ident, k, figure)
    return ident


def sensor_fragment(ident: Identification) -> str:
    """The ``[sensors.KIND]`` TOML fragment of sensor identification ``ident`` (provenance in comments).

    Entries: ``slope`` (output unit per input unit), ``intercept`` (output unit), ``scatter``,
    ``band95``; the flow meter's ``q_fs`` (l/min) and ``v_fs`` (V, the full-scale voltage of
    Eq A.1); the torque constant's ``kt`` (N m/A).  :func:`load_sensor_calibrations` reads it.
    """
    k = ident.details["kind"]
    lines = [
        f"# hydrorig sensor calibration: {SENSOR_KINDS[k].what} ({ident.thesis})",
        f"# data: {', '.join(ident.files)}; date {ident.date}; 95 % confidence intervals",
        "# Transducer constants are not circuit parameters: this table is for converting rig logs.",
        "",
        "[meta]",
        f'name = "sensor-{k}"',
        f'procedure = "{ident.procedure}"',
        f'thesis = "{ident.thesis}"',
        "data = [" + ", ".join(f'"{f}"' for f in ident.files) + "]",
        f'date = "{ident.date}"',
        "",
        f"[sensors.{k}]",
    ]
    for e in ident.estimates.values():
        ci = f'ci95 = ["{e.lo:.6g} {e.unit}", "{e.hi:.6g} {e.unit}"], ' if e.stderr > 0 else ""
        lines.append(
            f'{e.name} = {{ value = "{e.value:.8g} {e.unit}", {ci}'
            f'source = "{ident.procedure} ({ident.thesis}) on {ident.date}"'
            + (f', note = "{e.note}"' if e.note else "")
            + " }"
        )
    if k == "flowmeter" and "v_fs" in ident.details:
        lines.append(
            f'v_fs = {{ value = "{float(ident.details["v_fs"]):.8g} V", source = "given to {ident.procedure}", '
            'note = "full-scale voltage of Eq A.1" }'
        )
    return "\n".join(lines) + "\n"


# ----------------------------------------------------------------------------- using calibrations
@dataclass(frozen=True)
class SensorCalibration:
    """One transducer's calibration, to read its raw output back as what it measures.

    Linear kinds: ``output = slope x input + intercept`` (``slope`` in output unit per input
    unit, e.g. V/deg; ``intercept`` in the output unit, e.g. V), so
    ``input = (output - intercept) / slope``.  The flow meter (Eq A.1):
    ``Q = sqrt(max(V, 0) / v_fs) x q_fs`` (``q_fs`` in l/min, ``v_fs`` in V; a negative
    output, offset noise at zero flow, reads as no flow).  Units are those of the kind
    (:data:`SENSOR_KINDS`): :meth:`convert` takes ``output_unit`` and gives ``input_unit``.
    ``source`` is the fragment file it came from.
    """

    kind: str
    input_unit: str
    output_unit: str
    slope: float = math.nan
    intercept: float = 0.0
    q_fs: float = math.nan
    v_fs: float = math.nan
    source: str = ""

    def convert(self, values) -> np.ndarray:
        """Transducer output (``output_unit``, e.g. V) -> measured input (``input_unit``, e.g. deg)."""
        v = np.asarray(values, dtype=float)
        if self.kind == "flowmeter":
            return np.sqrt(np.maximum(v, 0.0) / self.v_fs) * self.q_fs
        return (v - self.intercept) / self.slope

    def output(self, inputs) -> np.ndarray:
        """The inverse: measured input (``input_unit``) -> transducer output (``output_unit``)."""
        x = np.asarray(inputs, dtype=float)
        if self.kind == "flowmeter":
            return self.v_fs * (np.asarray(x) / self.q_fs) ** 2
        return self.slope * x + self.intercept

    def describe(self) -> str:
        """The conversion as one line: output -> input, with its source."""
        if self.kind == "flowmeter":
            return f"{self.kind}: Q = sqrt(V/{self.v_fs:g} V) x {self.q_fs:.6g} {self.input_unit} ({self.source})"
        return (
            f"{self.kind}: ({self.output_unit} - {self.intercept:.6g} {self.output_unit}) / "
            f"{self.slope:.6g} {_ratio_unit(self.output_unit, self.input_unit)} ({self.source})"
        )


_FRAGMENT_HINT = "a [sensors.KIND] fragment written by `hydrorig identify sensor KIND ... --out FILE`"
_VFS_NOTE = re.compile(r"V_fs\s*=\s*([-+0-9.eE]+)\s*V\b")


def _entry(
    label: str,
    kind: str,
    table: Mapping[str, Any],
    name: str,
    unit: str,
    *,
    legacy_unit: str = "",
    required: bool = True,
) -> float | None:
    """The value of ``[sensors.KIND] name`` in ``unit`` (a quantity string, plain or ``{ value = ... }``)."""
    key = f"sensors.{kind}.{name}"
    if name not in table:
        if required:
            raise IdentificationError(
                label, key, "missing", f"'{name} = {{ value = \"... {unit}\" }}' in [sensors.{kind}]; " + _FRAGMENT_HINT
            )
        return None
    raw = table[name]
    if isinstance(raw, Mapping):
        if "value" not in raw:
            raise IdentificationError(
                label, key, "inline table without 'value'", f'{name} = {{ value = "... {unit}" }}'
            )
        raw = raw["value"]
    if not isinstance(raw, str):
        raise IdentificationError(
            label, key, f"{raw!r} has no unit", f'a quantity string in {unit}, e.g. "{raw} {unit}"'
        )

    try:
        num, u = parse_quantity(raw)
        if legacy_unit and u.replace(" ", "") == legacy_unit.replace(" ", ""):
            v = num  # written before units were bracketed (e.g. "V/rad/s" for V/(rad/s)): the kind's own unit
        else:
            v = to_si(raw, unit, require_unit=True)
    except UnitError as exc:
        raise IdentificationError(
            label, key, f"cannot read {raw!r}: {exc}", f"a quantity convertible to {unit}"
        ) from None
    if not math.isfinite(v):
        raise IdentificationError(label, key, f"value {raw!r} is not finite", f"a finite quantity in {unit}")
    return float(v)


def _calibration(label: str, kind: str, table: Any) -> SensorCalibration:
    if kind not in SENSOR_KINDS:
        raise IdentificationError(label, f"sensors.{kind}", "unknown sensor kind", "one of " + ", ".join(SENSOR_KINDS))
    if not isinstance(table, Mapping):
        raise IdentificationError(label, f"sensors.{kind}", "not a table", _FRAGMENT_HINT)
    k = SENSOR_KINDS[kind]
    if kind == "flowmeter":
        q_fs = _entry(label, kind, table, "q_fs", k.input_unit)
        assert q_fs is not None  # required
        if not q_fs > 0:
            raise IdentificationError(
                label,
                f"sensors.{kind}.q_fs",
                f"Q_fs must be > 0 (got {q_fs:g} {k.input_unit})",
                "the full-scale flow of Eq A.1",
            )
        v_fs = _entry(label, kind, table, "v_fs", "V", required=False)
        if v_fs is None:  # older fragments: V_fs only in the note of q_fs ("Eq A.1 with V_fs = 10 V"), else 10 V
            note = table["q_fs"].get("note", "") if isinstance(table["q_fs"], Mapping) else ""
            m = _VFS_NOTE.search(str(note))
            v_fs = float(m.group(1)) if m else 10.0
        if not v_fs > 0:
            raise IdentificationError(
                label,
                f"sensors.{kind}.v_fs",
                f"V_fs must be > 0 (got {v_fs:g} V)",
                'the full-scale voltage of Eq A.1, e.g. "10 V"',
            )
        return SensorCalibration(kind, k.input_unit, k.output_unit, q_fs=q_fs, v_fs=v_fs, source=label)
    ratio = _ratio_unit(k.output_unit, k.input_unit)
    slope = _entry(label, kind, table, "slope", ratio, legacy_unit=f"{k.output_unit}/{k.input_unit}")
    assert slope is not None  # required
    if slope == 0:
        raise IdentificationError(
            label,
            f"sensors.{kind}.slope",
            "the slope is zero: the output does not depend on the input, so it cannot be converted back",
            f"a non-zero slope in {ratio}",
        )
    intercept = _entry(label, kind, table, "intercept", k.output_unit)
    assert intercept is not None  # required
    return SensorCalibration(kind, k.input_unit, k.output_unit, slope=slope, intercept=intercept, source=label)


def load_sensor_calibrations(paths: str | Path | Iterable[str | Path]) -> dict[str, SensorCalibration]:
    """Sensor calibrations from ``[sensors.KIND]`` fragments (:func:`sensor_fragment`).

    Parameters
    ----------
    paths : path or paths
        TOML files, each with one or more ``[sensors.KIND]`` tables (KIND one of
        :data:`SENSOR_KINDS`): ``slope`` (e.g. ``"0.125 V/deg"``; any unit convertible to the
        kind's output per input unit) and ``intercept`` (``"0.02 V"``); for the flow meter
        ``q_fs`` (``"19 l/min"``) and ``v_fs`` (``"10 V"``; if absent, the ``V_fs`` of the
        ``q_fs`` note, else 10 V).  Other entries (scatter, band95, kt, ci95) are ignored.

    Returns
    -------
    dict
        kind -> :class:`SensorCalibration` (for ``read_log(..., sensors=...)`` and ``@KIND``
        in a column mapping).

    Raises
    ------
    IdentificationError
        ONE error naming the file and the key: no ``[sensors]`` table, an unknown kind, a
        missing slope/intercept (q_fs), a value without a unit or with one of the wrong
        dimension, a zero slope, the same kind in two files.
    """
    if isinstance(paths, (str, Path)):
        paths = [paths]
    out: dict[str, SensorCalibration] = {}
    for path in paths:
        label = str(path)
        try:
            data = read_toml(path, label, _FRAGMENT_HINT)
        except ParameterError as exc:
            raise IdentificationError(label, "file", exc.problem, exc.allowed) from None
        tables = data.get("sensors")
        if not isinstance(tables, Mapping) or not tables:
            found = ", ".join(f"[{k}]" for k in data) or "nothing"
            raise IdentificationError(
                label, "sensors", f"no [sensors.KIND] table (the file has {found})", _FRAGMENT_HINT
            )
        for kind, table in tables.items():
            if kind in out:
                raise IdentificationError(
                    label,
                    f"sensors.{kind}",
                    f"the {kind} sensor is calibrated already in {out[kind].source}",
                    "one calibration per sensor kind",
                )
            out[kind] = _calibration(label, kind, table)
    return out
