"""Shared plumbing of the identification procedures: logs in, virtual-rig runs out (private)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from importlib import resources
from pathlib import Path

import numpy as np

from ..io import DataError, DataLog, read_log, write_log_csv
from ..params import ParameterSet
from ..params import load as load_params
from ..params.loader import read_toml
from ..units import from_si


def _b3_controller() -> dict[str, str]:
    """The preliminary controller of Appendix B.3 (identify/data/appendix-b3-controller.toml), with
    which the thesis ran the swashplate during the identification tests, as set overrides."""
    res = resources.files("hydrorig.identify").joinpath("data", "appendix-b3-controller.toml")
    with resources.as_file(res) as f:
        raw = read_toml(f, "controller file", "a TOML file of value tables")
    return {f"{sec}.{k}": v["value"] for sec, tab in raw.items() for k, v in tab.items()}


B3_CONTROLLER = _b3_controller()


def as_pset(params: ParameterSet | str | Path | None, overrides: Mapping | None = None) -> ParameterSet:
    p = params if isinstance(params, ParameterSet) else load_params(params or "thesis")
    return p.derive(overrides) if overrides else p


def as_logs(
    data,
    fields: Mapping[str, str],
    mapping=None,
    *,
    optional: Sequence[str] = (),
    min_rows: int = 20,
    sensors: Mapping | None = None,
) -> list[DataLog]:
    """DataLogs from DataLog objects or file paths (CSV / TDMS, through ``mapping``).

    ``sensors`` (kind -> calibration, :func:`hydrorig.identify.load_sensor_calibrations`) is
    passed to :func:`hydrorig.io.read_log` for ``FIELD=COLUMN[V]@KIND`` items of ``mapping``;
    DataLog objects are taken as they are (already in SI).
    """
    if isinstance(data, (str, Path, DataLog)):
        data = [data]
    logs = []
    for d in data:
        if isinstance(d, DataLog):
            missing = [f for f in fields if f not in d.signals and f not in optional]
            if missing:
                raise DataError(d.path, missing[0], "missing", "fields: " + ", ".join(fields))
            logs.append(d)
        else:
            logs.append(read_log(d, fields, mapping, optional=optional, min_rows=min_rows, sensors=sensors))
    if not logs:
        raise DataError("-", "-", "no data files given", "one or more CSV or TDMS files")
    return logs


def make_log(
    name: str,
    signals: Mapping[str, np.ndarray],
    units: Mapping[str, str],
    out_dir: str | Path | None,
    comment: str = "",
) -> DataLog:
    """A DataLog of a virtual-rig test; written as CSV under ``out_dir`` when given (display units)."""
    path = name
    if out_dir is not None:
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        path = str(out / f"{name}.csv")
        shown = {
            k: (from_si(np.asarray(v), units[k], _si(k, units)) if units.get(k) and units[k] != _si(k, units) else v)
            for k, v in signals.items()
        }
        write_log_csv(path, shown, units, comment)
    return DataLog(path, {k: np.asarray(v, float) for k, v in signals.items()}, {k: k for k in signals}, tuple(signals))


_SI = {
    "t": "s",
    "angle": "rad",
    "pressure": "Pa",
    "torque": "N*m",
    "speed": "rad/s",
    "current": "A",
    "opening": "",
    "reference": "",
    "output": "",
    "angle_cmd": "rad",
}


def _si(k: str, units: Mapping[str, str]) -> str:
    return _SI.get(k, units.get(k, ""))


def linear_profile(points: Sequence[tuple[float, float]]) -> tuple[list[float], list[float]]:
    """(times, values) of a piecewise-linear command through (t, value) points."""
    return [float(t) for t, _ in points], [float(v) for _, v in points]


def moving_average(x: np.ndarray, n: int) -> np.ndarray:
    n = max(1, int(n))
    if n == 1 or x.size < n:
        return x.copy()
    k = np.ones(n) / n
    pad = n // 2
    xp = np.concatenate([np.full(pad, x[0]), x, np.full(n - 1 - pad, x[-1])])
    return np.convolve(xp, k, mode="valid")


def fmt_files(logs: Iterable[DataLog]) -> tuple[str, ...]:
    return tuple(str(l.path) for l in logs)


DEG = math.pi / 180.0
MPA = 1e6
