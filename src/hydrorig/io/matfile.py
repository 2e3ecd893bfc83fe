"""MATLAB ``.mat`` files out (``scipy.io.savemat``), beside CSV and Parquet.

One variable per column, named as the column (hydrorig's column names are valid MATLAB
names: ``t_s``, ``motor_speed_rad_s``, ...), each a column vector of doubles; a ``units``
struct (column name -> unit string, ``""`` for a plain number); a ``columns`` cell array of
the names in file order; and a ``meta`` struct of strings (scenario, parameter set, ...).
In MATLAB::

    d = load("standard-step.mat");
    plot(d.t_s, d.motor_speed_rad_s); ylabel(d.units.motor_speed_rad_s)
    d.columns{1}            % 't_s'
    d.meta.params           % 'thesis-calibrated'

Written atomically (temporary name, then rename): a failed write leaves any earlier file intact.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from .atomic import atomic_path

__all__ = ["write_mat", "column_unit", "MAT_RESERVED"]

#: variable names the file uses besides the columns
MAT_RESERVED = ("units", "columns", "meta")
_MATLAB_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,62}$")

# suffix -> unit of hydrorig's result columns (SI, the two angle columns in degrees); the
# longest suffixes first so that "_rad_s" is not read as "_s"
_SUFFIX_UNITS = (
    ("_rad_s", "rad/s"),
    ("_m3_s", "m^3/s"),
    ("_deg", "deg"),
    ("_Pa", "Pa"),
    ("_rad", "rad"),
    ("_A", "A"),
    ("_V", "V"),
    ("_s", "s"),
)
_NAMED_UNITS = {"valve_cmd": "V"}


def column_unit(column: str) -> str:
    """The unit a hydrorig result column is stored in, from its name (``"pump_pressure_Pa"`` ->
    ``"Pa"``, ``"t_s"`` -> ``"s"``, ``"swash_deg"`` -> ``"deg"``, ``"valve_cmd"`` -> ``"V"``);
    ``""`` when the name carries no unit."""
    if column in _NAMED_UNITS:
        return _NAMED_UNITS[column]
    for suffix, unit in _SUFFIX_UNITS:
        if column.endswith(suffix):
            return unit
    return ""


def write_mat(
    path: str | Path,
    columns: Mapping[str, np.ndarray],
    units: Mapping[str, str] | None = None,
    meta: Mapping[str, str] | None = None,
) -> Path:
    """Write named columns to a MATLAB ``.mat`` file (format 5, atomic).

    Parameters
    ----------
    path : str or Path
        The file to write (``.mat``).
    columns : mapping of name -> 1-D array
        The data, one variable each (column vectors of doubles, in the columns' own units).
        Names must be valid MATLAB names (a letter, then letters, digits, ``_``; at most 63)
        and not one of :data:`MAT_RESERVED`.
    units : mapping of name -> str, optional
        Unit of each column (default: :func:`column_unit` of its name), stored in the
        ``units`` struct.
    meta : mapping of str -> str, optional
        Stored as the ``meta`` struct of strings.

    Returns
    -------
    Path

    Raises
    ------
    ValueError
        An invalid or reserved name, columns of different lengths.
    """
    names = list(columns)
    if not names:
        raise ValueError("no columns to write")
    for n in names:
        if not _MATLAB_NAME.match(n) or n in MAT_RESERVED:
            raise ValueError(
                f"column {n!r} cannot be a MATLAB variable: allowed are a letter, then letters, digits "
                f"or '_', at most 63 characters, and not {', '.join(MAT_RESERVED)}"
            )
    data = {n: np.asarray(columns[n], dtype=float).reshape(-1, 1) for n in names}
    lengths = {v.shape[0] for v in data.values()}
    if len(lengths) > 1:
        raise ValueError("columns of different lengths: " + ", ".join(f"{n}: {v.shape[0]}" for n, v in data.items()))
    units = dict(units or {})
    unit_struct = {n: str(units.get(n, column_unit(n))) for n in names}
    cell = np.empty((1, len(names)), dtype=object)
    cell[0, :] = names
    content: dict[str, object] = {**data, "units": unit_struct, "columns": cell}
    if meta:
        content["meta"] = {str(k): str(v) for k, v in meta.items()}
    from scipy.io import savemat  # lazy: scipy.io (about 0.5 s) only for a .mat export; import hydrorig does not pay

    with atomic_path(path) as tmp:
        with open(tmp, "wb") as fh:
            savemat(fh, content, format="5", do_compression=True, oned_as="column")
    return Path(path)
