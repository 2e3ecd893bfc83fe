"""Files in and out: atomic writes, result tables (CSV, Parquet)."""

from .atomic import atomic_path, atomic_write_text

__all__ = ["atomic_path", "atomic_write_text"]
