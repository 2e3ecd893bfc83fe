"""The thesis's tables (3.1, 3.2, 3.3, 4.1; errata noted in the files) and its published claims
(``claims.csv``), shipped as CSV data in ``hydrorig/data``.

A foundation: the component models (Table 3.2's T_e), the parameter sets, tuning, the
experiments' figures and the claims' scoring read them, so it imports nothing of hydrorig
(``hydrorig.params.thesis_table`` and ``hydrorig.claims.load_claims`` are these functions).
"""

from __future__ import annotations

import csv
import io
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["thesis_table", "load_claims"]

_FILES = {"3.1": "table_3_1.csv", "3.2": "table_3_2.csv", "3.3": "table_3_3.csv", "4.1": "table_4_1.csv"}


def thesis_table(number: str) -> dict[str, Any]:
    """Columns of thesis Table ``number`` ("3.1", "3.2", "3.3" or "4.1"); numeric columns as
    float arrays, the others as lists of texts (which, the data says: typed ``Any``)."""
    if number not in _FILES:
        raise KeyError(f"no shipped table {number!r}; shipped: {', '.join(_FILES)}")
    text = (resources.files("hydrorig") / "data" / _FILES[number]).read_text()
    rows = list(csv.DictReader(line for line in text.splitlines() if not line.startswith("#")))
    out: dict[str, Any] = {}
    for col in rows[0]:
        vals = [r[col] for r in rows]
        try:
            out[col] = np.array([float(v) if v != "" else np.nan for v in vals])
        except ValueError:
            out[col] = vals
    return out


def load_claims(path: str | Path | None = None) -> list[dict]:
    """The published claims (package data ``hydrorig/data/claims.csv`` unless ``path``)."""
    if path is None:
        text = (resources.files("hydrorig") / "data" / "claims.csv").read_text()
    else:
        with open(path) as fh:
            text = fh.read()
    return list(csv.DictReader(io.StringIO(text)))
