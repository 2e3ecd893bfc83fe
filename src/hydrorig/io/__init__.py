"""Files in and out: atomic writes, result tables (CSV, Parquet, MATLAB .mat), measured rig logs (CSV, NI TDMS)."""

from .atomic import atomic_path, atomic_write_text
from .matfile import column_unit, write_mat
from .readers import (
    DEFAULT_COLUMNS,
    ColumnSpec,
    DataError,
    DataLog,
    SensorConversion,
    parse_mapping,
    read_columns,
    read_log,
    write_log_csv,
)

__all__ = [
    "atomic_path",
    "atomic_write_text",
    "DataError",
    "DataLog",
    "ColumnSpec",
    "parse_mapping",
    "read_log",
    "read_columns",
    "write_log_csv",
    "DEFAULT_COLUMNS",
    "SensorConversion",
    "write_mat",
    "column_unit",
]
