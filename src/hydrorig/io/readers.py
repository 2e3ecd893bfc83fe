"""Measured data in: rig logs as CSV or NI TDMS, mapped onto named signals in SI.

A procedure (identification, analysis) asks for *fields*: a name and its SI unit, e.g.
``{"t": "s", "angle": "rad", "torque": "N*m", "pressure": "Pa"}``.  A *column mapping*
says where each field is in the file and in which unit it was logged::

    angle=RVIT[deg]            # column "RVIT", logged in degrees
    pressure=Pump/P1[MPa]      # TDMS: group "Pump", channel "P1", in MPa
    torque=I_brush[A]*0.28[N*m/A]   # a column times a factor with its unit (0.28 N m/A, Appendix A.7)
    t=@time                    # TDMS: the waveform time track (wf_increment) of the channels
    angle=RVIT[V]@angle        # raw RVIT volts through the [sensors.angle] calibration
    torque=I1[V]@current*0.28[N*m/A]   # volts -> A (current transducer), times 0.28 N m/A

``@KIND`` after the column (and its unit, before any factor) converts the column -- in the
transducer's *output* unit, e.g. volts -- through the calibration of that sensor kind into the
kind's *input* unit (deg, MPa, A, l/min, ...), then the factor applies and the result goes to
the field's SI unit.  The calibrations are passed as ``read_log(..., sensors={kind: cal})``
(:func:`hydrorig.identify.load_sensor_calibrations` reads them from the fragments that
``hydrorig identify sensor`` writes); anything with ``convert``, ``input_unit`` and
``output_unit`` works (:class:`SensorConversion`).  A column without a unit is taken to be in
the calibration's output unit.

Fields the mapping does not name are looked for under their own name, then under the
usual hydrorig column names (``t_s``, ``swash_deg``, ``pump_pressure_Pa``, ...; see
:data:`DEFAULT_COLUMNS`), so files written by ``hydrorig simulate`` and by the
identification experiments read without a mapping.  CSV headers may carry a unit in
brackets (``pressure [MPa]``), used when the mapping gives none.

Anything wrong with a file -- missing column, unreadable number, NaN, a time column that
does not increase, too few rows -- raises ONE :class:`DataError` naming the file and the
column, and what the file has instead.  Nothing is written.

>>> from hydrorig.io import read_log          # doctest: +SKIP
>>> d = read_log("ramp.csv", {"t": "s", "angle": "rad"}, ["angle=RVIT[deg]"])
>>> d["angle"]                                # radians
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..schema import ParameterError, suggest
from ..units import UnitError, si_unit_for, to_si
from .atomic import atomic_path
from .matfile import column_unit

__all__ = [
    "DataError",
    "ColumnSpec",
    "DataLog",
    "SensorConversion",
    "parse_mapping",
    "read_log",
    "read_columns",
    "DEFAULT_COLUMNS",
    "write_log_csv",
]

#: usual column names (hydrorig's own result columns and the identification logs), per field
DEFAULT_COLUMNS: dict[str, tuple[str, ...]] = {
    "t": ("t_s", "time", "time_s", "Time"),
    "angle": ("swash_deg[deg]", "angle_rad", "swash_angle_rad"),
    "angle_cmd": ("swash_cmd_deg[deg]",),
    "pressure": ("pump_pressure_Pa", "pressure_Pa"),
    "speed": ("motor_speed_meas_rad_s", "motor_speed_rad_s", "speed_rad_s"),
    "current": ("dc_current_A", "current_A"),
    "torque": ("torque_Nm[N*m]", "torque_N_m[N*m]"),
    "opening": ("needle_opening",),
    "reference": ("reference",),
    "output": ("output_V[V]", "output"),
    "flow": ("flow_m3_s",),
}

_MAP_RE = re.compile(r"^\s*([A-Za-z_][\w.]*)\s*=\s*(.+?)\s*$")
_COL_RE = re.compile(
    r"^(?P<col>.+?)\s*(?:\[(?P<unit>[^\]]*)\])?\s*(?:@(?P<sensor>[A-Za-z][\w.-]*))?"
    r"\s*(?:\*\s*(?P<scale>[-+0-9.eE]+)\s*(?:\[(?P<sunit>[^\]]*)\])?)?\s*$"
)
_HEADER_UNIT = re.compile(r"^(?P<name>.*?)\s*\[(?P<unit>[^\]]+)\]\s*$")


class DataError(ParameterError):
    """A measured-data file that cannot be used: (file, column, problem, what is allowed)."""

    def __init__(self, source: str, column: str, problem: str, allowed: str = ""):
        super().__init__(source, column, problem, allowed)
        msg = f"{source}: {problem}" if column in ("-", "") else f"{source}: column '{column}': {problem}"
        if allowed:
            msg += f" ({allowed})"
        self.args = (msg,)

    def __str__(self) -> str:  # ParameterError formats "key"; data files have columns
        return self.args[0]


@runtime_checkable
class SensorConversion(Protocol):
    """A transducer calibration as :func:`read_log` uses it (``@KIND`` in a mapping).

    ``convert(values)`` takes an array in ``output_unit`` (what the transducer gives, e.g.
    ``"V"``) and returns the measured quantity in ``input_unit`` (e.g. ``"deg"``, ``"MPa"``).
    :class:`hydrorig.identify.SensorCalibration` is one; an optional ``source`` attribute (the
    file it came from) is named in error messages.
    """

    input_unit: str
    output_unit: str

    def convert(self, values: np.ndarray) -> np.ndarray:
        """``values`` [``output_unit``] -> the measured quantity [``input_unit``]."""
        ...


@dataclass(frozen=True)
class ColumnSpec:
    """Where one field is in a file: column (or TDMS ``group/channel``), its unit, a sensor
    calibration to convert it through (``sensor``: the ``@KIND``), a factor."""

    column: str
    unit: str = ""
    scale: float = 1.0
    scale_unit: str = ""
    sensor: str = ""

    def describe(self) -> str:
        """The spec as a mapping writes it: ``COLUMN[unit]@KIND*factor[unit]``."""
        s = self.column + (f"[{self.unit}]" if self.unit else "") + (f"@{self.sensor}" if self.sensor else "")
        return (
            s
            + (f"*{self.scale:g}" if self.scale != 1.0 or self.scale_unit else "")
            + (f"[{self.scale_unit}]" if self.scale_unit else "")
        )

    def product_unit(self, header_unit: str = "") -> str:
        """Unit of column x factor: the column's unit times the factor's (either may be absent)."""
        u = self.unit or header_unit
        if self.scale_unit:
            return f"({u})*({self.scale_unit})" if u else self.scale_unit
        return u


def parse_mapping(items: Iterable[str] | Mapping[str, str] | None) -> dict[str, ColumnSpec]:
    """``items``: ``["angle=RVIT[deg]", "t=Time"]`` or ``{"angle": "RVIT[deg]"}`` -> {field: ColumnSpec}.

    Items may also be comma-separated in one string (``"angle=RVIT[deg],t=Time"``).  In a dict,
    a value may also be a :class:`ColumnSpec` (taken as it is: a column name with any characters).
    """
    out: dict[str, ColumnSpec] = {}
    if items is None:
        return out
    if isinstance(items, Mapping):
        out.update({str(k): v for k, v in items.items() if isinstance(v, ColumnSpec)})
        pairs = [(str(k), str(v)) for k, v in items.items() if not isinstance(v, ColumnSpec)]
    else:
        pairs = []
        for item in items:
            for part in _split_items(str(item)):
                m = _MAP_RE.match(part)
                if not m:
                    raise DataError(
                        "--map",
                        part,
                        "expected FIELD=COLUMN, FIELD=COLUMN[unit], FIELD=COLUMN[unit]*factor "
                        "or FIELD=COLUMN[unit]@KIND",
                        "e.g. angle=RVIT[deg] or angle=RVIT[V]@angle",
                    )
                pairs.append((m.group(1), m.group(2)))
    for name, spec in pairs:
        m = _COL_RE.match(spec)
        if not m or not m.group("col").strip():
            raise DataError(
                "--map",
                name,
                f"cannot read the column spec {spec!r}",
                "COLUMN, COLUMN[unit], COLUMN[unit]*factor or COLUMN[unit]@KIND*factor",
            )
        col = m.group("col").strip()
        if ("@" in col.lstrip("@") and ("[" in col or "*" in col)) or (
            m.group("sensor") and ("*" in col or "]" in col)
        ):
            raise DataError(
                "--map",
                name,
                f"cannot read the column spec {spec!r}: @KIND goes right after the column "
                "and its unit, before a factor",
                "e.g. torque=I1[V]@current*0.28[N*m/A]",
            )
        scale = float(m.group("scale")) if m.group("scale") else 1.0
        out[name] = ColumnSpec(
            col,
            (m.group("unit") or "").strip(),
            scale,
            (m.group("sunit") or "").strip(),
            (m.group("sensor") or "").strip(),
        )
    return out


def _split_items(s: str) -> list[str]:
    # split on commas that are not inside brackets
    parts, depth, cur = [], 0, ""
    for ch in s:
        if ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    if cur.strip():
        parts.append(cur)
    return [p for p in parts if p.strip()]


@dataclass(frozen=True)
class DataLog:
    """Named signals of one file, SI, one row per sample; ``sources`` says which column gave each,
    ``units`` the SI unit each signal is in (``""`` for a plain number)."""

    path: str
    signals: Mapping[str, np.ndarray]
    sources: Mapping[str, str] = field(default_factory=dict)
    columns: tuple[str, ...] = ()
    units: Mapping[str, str] = field(default_factory=dict)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.signals[name]

    def __contains__(self, name: str) -> bool:
        return name in self.signals

    def get(self, name: str, default=None):
        """The signal ``name`` (SI, see ``units``), or ``default`` if the log has none."""
        return self.signals.get(name, default)

    @property
    def n(self) -> int:
        """The number of samples (rows)."""
        return len(next(iter(self.signals.values()))) if self.signals else 0

    def error(self, column: str, problem: str, allowed: str = "") -> DataError:
        """A :class:`DataError` about ``column`` (a field name) of this file, naming the file's column."""
        return DataError(self.path, self.sources.get(column, column), problem, allowed)


# ----------------------------------------------------------------------------- raw tables
def read_columns(path: str | Path) -> tuple[dict[str, np.ndarray], dict[str, str], dict[str, np.ndarray]]:
    """All columns of the CSV or TDMS file at ``path``: (columns, header units, time tracks [s]).

    CSV: first non-comment line is the header; ``,``, ``;`` or tab separated; units in
    brackets after a name are split off (the column is then available under both names).
    A cell that is not a number reads as NaN.  TDMS: every channel as ``group/channel`` (and
    as ``channel`` when that name is unique), with its ``unit_string`` property and its
    waveform time track when it has ``wf_increment``.
    """
    cols, units, times, _bad, _names = _read_any(path)
    return cols, units, times


def _read_any(path):
    p = Path(path)
    label = str(path)
    if not p.exists():
        raise DataError(label, "-", "file not found", "a CSV or TDMS file")
    if p.suffix.lower() == ".tdms":
        cols, units, times = _read_tdms(p, label)
        return cols, units, times, {}, sorted(k for k in cols if "/" in k)
    return _read_csv(p, label)


def _read_csv(p: Path, label: str):
    try:
        text = p.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise DataError(label, "-", f"cannot read the file: {exc}") from None
    numbered = [(i + 1, ln) for i, ln in enumerate(text) if ln.strip() and not ln.lstrip().startswith("#")]
    if not numbered:
        raise DataError(label, "-", "the file is empty", "a header line and data rows")
    sample = numbered[0][1]
    delim = max((",", ";", "\t"), key=sample.count)
    if sample.count(delim) == 0:
        delim = ","
    rows = list(csv.reader([ln for _, ln in numbered], delimiter=delim))
    header = [h.strip() for h in rows[0]]
    data = rows[1:]
    line_no = [n for n, _ in numbered[1:]]
    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    bad: dict[str, int] = {}
    for j, h in enumerate(header):
        m = _HEADER_UNIT.match(h)
        name = m.group("name").strip() if m else h
        vals = np.full(len(data), math.nan)
        for i, r in enumerate(data):
            if j < len(r) and r[j].strip() != "":
                try:
                    vals[i] = float(r[j])
                except ValueError:
                    bad.setdefault(name, line_no[i])
        for key in {name, h}:
            cols[key] = vals
            if m:
                units[key] = m.group("unit").strip()
            if name in bad:
                bad[key] = bad[name]
    return cols, units, {}, bad, header


def _read_tdms(p: Path, label: str):
    try:
        from nptdms import TdmsFile  # lazy: for a TDMS log only (import hydrorig does not pay)
    except ImportError:  # pragma: no cover - npTDMS is a dependency
        raise DataError(label, "-", "reading TDMS needs npTDMS", "pip install npTDMS") from None
    try:
        f = TdmsFile.read(str(p))
    except Exception as exc:
        raise DataError(label, "-", f"not a readable TDMS file: {exc}") from None
    cols: dict[str, np.ndarray] = {}
    units: dict[str, str] = {}
    times: dict[str, np.ndarray] = {}
    counts: dict[str, int] = {}
    for g in f.groups():
        for ch in g.channels():
            counts[ch.name] = counts.get(ch.name, 0) + 1
    for g in f.groups():
        for ch in g.channels():
            try:
                v = np.asarray(ch[:], dtype=float)
            except (TypeError, ValueError):
                continue
            names = [f"{g.name}/{ch.name}"] + ([ch.name] if counts[ch.name] == 1 else [])
            u = str(ch.properties.get("unit_string", "") or "")
            tt = None
            if "wf_increment" in ch.properties:
                try:
                    tt = np.asarray(ch.time_track(), dtype=float)
                except Exception:
                    tt = None
            for n in names:
                cols[n] = v
                if u:
                    units[n] = u
                if tt is not None:
                    times[n] = tt
    return cols, units, times


# ----------------------------------------------------------------------------- mapped read
def _factor(label: str, col: str, unit: str, si_unit: str) -> float:
    if not unit or unit == si_unit:
        return 1.0
    try:
        return to_si(f"1 {unit}", si_unit)
    except UnitError as exc:
        raise DataError(label, col, f"unit {unit!r}: {exc}", f"a unit convertible to {si_unit}") from None


def _name_unit(column: str) -> str:
    """The unit a column's name says, as hydrorig writes its result columns (``motor_speed_rad_s``:
    rad/s, ``pump_pressure_Pa``: Pa, ``swash_deg``: deg, ``t_s``: s); ``""`` otherwise (a bare
    ``_s`` ending is only read as seconds in ``t_s``)."""
    name = column.rsplit("/", 1)[-1]
    u = column_unit(name)
    return u if u != "s" or name == "t_s" else ""


def _si_of(label: str, col: str, unit: str) -> str:
    """The SI unit a column logged in ``unit`` goes to (a field read with SI unit None)."""
    try:
        return si_unit_for(unit)
    except UnitError as exc:
        raise DataError(label, col, f"unit {unit!r}: {exc}", "a unit pint knows, e.g. rpm, deg, MPa, l/min") from None


def _through_sensor(
    label: str, name: str, cs: ColumnSpec, raw: np.ndarray, header_unit: str, cal: SensorConversion, si_unit: str | None
) -> tuple[np.ndarray, str]:
    """Column (transducer output) -> calibration -> kind's input unit -> x factor -> field's SI unit."""
    col, kind = cs.column, cs.sensor
    src = str(getattr(cal, "source", "") or "")
    where = f" (from {src})" if src else ""
    out_u, in_u = str(cal.output_unit), str(cal.input_unit)
    unit = cs.unit or header_unit
    f_out = 1.0
    if unit and unit != out_u:
        try:
            f_out = to_si(f"1 {unit}", out_u)
        except UnitError as exc:
            raise DataError(
                label,
                col,
                f"--map {name}={cs.describe()}: the column's unit {unit!r} cannot go through the "
                f"'{kind}' calibration{where}, whose output is in {out_u}: {exc}",
                f"a column in {out_u} or a unit convertible to it (the transducer's raw output), "
                f"or map it without @{kind}",
            ) from None
    try:
        x = np.asarray(cal.convert(np.asarray(raw, dtype=float) * f_out), dtype=float)
    except (TypeError, ValueError, ArithmeticError) as exc:
        raise DataError(
            label, col, f"--map {name}={cs.describe()}: the '{kind}' calibration{where} failed: {exc}"
        ) from None
    got = f"({in_u})*({cs.scale_unit})" if cs.scale_unit else in_u
    if si_unit is None:
        si_unit = _si_of(label, col, got) if got else ""
    try:
        f_si = 1.0 if not got or got == si_unit else to_si(f"1 {got}", si_unit)
    except UnitError as exc:
        raise DataError(
            label,
            col,
            f"--map {name}={cs.describe()}: the '{kind}' calibration{where} gives {in_u}"
            + (f" (times the factor's {cs.scale_unit})" if cs.scale_unit else "")
            + f", which field '{name}' cannot take: {exc}",
            f"a quantity convertible to {si_unit or 'a plain number'}: another @KIND, or a factor with a unit",
        ) from None
    return x * (f_si * cs.scale), si_unit


def read_log(
    path: str | Path,
    fields: Mapping[str, str | None],
    mapping: Iterable[str] | Mapping[str, str] | None = None,
    *,
    optional: Sequence[str] = (),
    min_rows: int = 3,
    time_field: str | None = "t",
    sensors: Mapping[str, SensorConversion] | None = None,
    options: Mapping[str, str] | None = None,
) -> DataLog:
    """Read ``fields`` ({name: SI unit}) from a CSV or TDMS file through a column mapping.

    Parameters
    ----------
    path : str or Path
        ``.tdms`` is read with npTDMS; anything else as CSV.
    fields : mapping
        The signals wanted, name -> SI unit (``""`` for a plain number; ``None``: whatever the
        column's unit converts to, :func:`hydrorig.units.si_unit_for`, e.g. rpm -> rad/s; the unit
        is the mapping's, else the header's, else the one a hydrorig column name says
        (``motor_speed_rad_s``); ``DataLog.units`` says which SI unit each signal is in).
    mapping : list of ``FIELD=COLUMN[unit]*factor`` or dict, optional
        Where each field is (see the module docstring); fields it omits are looked up by
        name and in :data:`DEFAULT_COLUMNS`.  ``FIELD=COLUMN[V]@KIND`` reads the column
        (in the calibration's output unit, e.g. V) through ``sensors[KIND]``.
    optional : sequence of str
        Fields that may be absent.
    min_rows : int
        Fewer rows is an error ("too few points").
    time_field : str or None
        This field must be finite and strictly increasing; in a TDMS file it may come from a
        channel's waveform time track (``t=@time``, or unmapped).
    sensors : mapping of kind -> :class:`SensorConversion`, optional
        Transducer calibrations for ``@KIND`` in the mapping (e.g. the result of
        :func:`hydrorig.identify.load_sensor_calibrations`): each converts the column from its
        ``output_unit`` (V) into its ``input_unit`` (deg, MPa, ...), then into the field's SI unit.
    options : mapping of field -> str, optional
        The command-line option that names each field's column (``{"t": "--time"}``): messages
        then say "give it with --time COLUMN" instead of the ``--map`` syntax.

    Returns
    -------
    DataLog

    Raises
    ------
    DataError
        Naming the file and the column: missing, unreadable, NaN, non-increasing time, too few rows;
        an ``@KIND`` without a calibration in ``sensors`` (listing the kinds given), a column unit
        not convertible to the calibration's output unit.
    """
    label = str(path)
    cols, units, times, bad, shown = _read_any(path)
    spec = parse_mapping(mapping)
    unknown = [k for k in spec if k not in fields]
    if unknown:
        raise DataError(
            label, unknown[0], "the mapping names a field this procedure does not use", "fields: " + ", ".join(fields)
        )
    sensors = dict(sensors or {})
    for name, given_cs in spec.items():
        if given_cs.sensor and given_cs.sensor not in sensors:
            given = ("calibrations given: " + ", ".join(sorted(sensors))) if sensors else "no sensor calibrations given"
            raise DataError(
                label,
                given_cs.column,
                f"--map {name}={given_cs.describe()}: no calibration for sensor '{given_cs.sensor}'",
                f"{given}; pass the [sensors.{given_cs.sensor}] fragment of `hydrorig identify sensor "
                f"{given_cs.sensor}` with --sensors FILE",
            )
    signals: dict[str, Any] = {}  # arrays; None while a time track is resolved below
    sources: dict[str, str] = {}
    si_units: dict[str, str] = {}
    available = list(shown)
    options = dict(options or {})

    def missing(name: str, col: str) -> DataError:
        close = suggest(col, sorted(set(cols)), n=3, cutoff=0.5, sections=False, fallback="")
        hint = (
            (close + " " if close else "")
            + "columns in the file: "
            + ", ".join(available[:20])
            + (" ..." if len(available) > 20 else "")
        )
        if name in options:
            how = f"given with {options[name]}" if name in spec else f"give it with {options[name]} COLUMN"
            return DataError(label, col, f"missing ({how})", hint)
        return DataError(
            label,
            col,
            f"missing (field '{name}'"
            + (", mapped with --map" if name in spec else "; map it with --map " + name + "=COLUMN[unit]")
            + ")",
            hint,
        )

    for name, si in fields.items():
        cs = spec.get(name)
        if cs is not None and cs.column == "@time":
            signals[name] = None  # resolved below from a channel's time track
            sources[name] = "@time"
            continue
        if cs is None:
            for cand in (name,) + DEFAULT_COLUMNS.get(name, ()):
                m = _COL_RE.match(cand)
                assert m is not None, cand  # field names and the default columns are plain names
                col, unit = m.group("col"), m.group("unit") or ""
                if col in cols:
                    cs = ColumnSpec(col, unit)
                    break
        if cs is None:
            if name == time_field and times:
                signals[name] = None
                sources[name] = "@time"
                continue
            if name in optional:
                continue
            raise missing(name, name)
        if cs.column not in cols:
            if name in optional and name not in spec:
                continue
            raise missing(name, cs.column)
        if cs.column in bad:
            raise DataError(label, cs.column, f"not a number at line {bad[cs.column]}", "numeric values in every row")
        if cs.sensor:
            v, si = _through_sensor(label, name, cs, cols[cs.column], units.get(cs.column, ""), sensors[cs.sensor], si)
        else:
            unit = cs.product_unit(units.get(cs.column, ""))
            if si is None:
                if not unit and not cs.scale_unit:
                    unit = _name_unit(cs.column)
                si = _si_of(label, cs.column, unit)
            v = cols[cs.column] * (_factor(label, cs.column, unit, si) * cs.scale)
        signals[name] = v
        sources[name] = cs.describe()
        si_units[name] = si
    # time tracks (TDMS waveforms)
    for name, v in list(signals.items()):
        if v is None:
            ref = next((spec[k].column for k in spec if spec[k].column in times), None) or next(iter(times), None)
            if ref is None:
                raise DataError(
                    label,
                    name,
                    "no time column and no waveform timing (wf_increment) in the file",
                    "map a time column, e.g. --map t=Time[s]",
                )
            signals[name] = times[ref]
            sources[name] = f"time track of {ref}"
            si_units[name] = "s"
    n = {len(v) for v in signals.values()}
    if len(n) > 1:
        lens = ", ".join(f"{sources[k]}: {len(v)}" for k, v in signals.items())
        raise DataError(
            label, next(iter(sources.values())), f"columns of different lengths ({lens})", "one row per sample"
        )
    rows = n.pop() if n else 0
    if rows < min_rows:
        raise DataError(
            label, next(iter(sources.values()), "-"), f"too few points: {rows} rows", f"at least {min_rows}"
        )
    for name, v in signals.items():
        bad = ~np.isfinite(v)
        if bad.any():
            raise DataError(
                label,
                sources[name],
                f"NaN or empty value at data row {int(np.argmax(bad)) + 1}",
                "finite numbers in every row",
            )
    if time_field and time_field in signals:
        t = signals[time_field]
        d = np.diff(t)
        if (d <= 0).any():
            raise DataError(
                label,
                sources[time_field],
                f"time does not increase at data row {int(np.argmax(d <= 0)) + 2}",
                "a strictly increasing time column",
            )
    return DataLog(label, signals, sources, tuple(available), si_units)


def write_log_csv(
    path: str | Path,
    signals: Mapping[str, np.ndarray],
    units: Mapping[str, str] | None = None,
    header_comment: str = "",
) -> Path:
    """Write ``signals`` (name -> array) to ``path`` as a CSV with ``name [unit]`` headers (atomic),
    e.g. a virtual-rig log; ``units``: name -> unit of the header; ``header_comment``: lines
    written first, each as a ``#`` comment line."""
    names = list(signals)
    data = np.column_stack([np.asarray(signals[k], float) for k in names])
    units = units or {}
    head = ",".join(f"{k} [{units[k]}]" if units.get(k) else k for k in names)
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            if header_comment:
                for line in header_comment.splitlines():
                    fh.write(f"# {line}\n")
            fh.write(head + "\n")
            np.savetxt(fh, data, delimiter=",", fmt="%.9g")
    return Path(path)
