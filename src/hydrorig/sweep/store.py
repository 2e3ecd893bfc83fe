"""The resumable result store of a sweep: one folder.

::

    OUT/
      sweep.toml          the sweep file as run (informative)
      runs/part-*.parquet one small Parquet file per finished batch, written atomically
      series/<run_id>.parquet   each run's time series (with keep_series), written before its part
                          (also or instead .csv / .mat with series_format: CSV, MATLAB)
      results.parquet     the consolidated table, sorted by run index (at the end of a sweep)
      summary.json        counts and timings of the last session (not part of the table)
      .lock               held while a sweep writes here

A run is finished when its row is in a part file. Files are only ever added or replaced
atomically (temporary name, then rename), so a sweep killed at any instant leaves every
finished run intact; stray temporary files of a killed session are removed at the next start.
Rows of runs that are not in the current sweep (after an edit of the sweep file) stay in
their part files and are left out of the table.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import IO, Any, Literal

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from ..batch import Outcome
from ..io import atomic_path
from ..io.matfile import write_mat
from .errors import SweepError
from .spec import Run, SweepSpec

FIXED = ("run_index", "run_id")
TAIL = ("status", "error", "warning")


def _arrow_type(kind: str) -> pa.DataType:
    return {
        "num": pa.float64(),
        "int": pa.int64(),
        "bool": pa.bool_(),
        "choice": pa.string(),
        "text": pa.string(),
        "list": pa.list_(pa.float64()),
    }[kind]


def schema(spec: SweepSpec) -> pa.Schema:
    """The table's columns: run_index, run_id, each input in SI and as written, each metric,
    status, error, warning. Field metadata holds the SI unit of each input."""
    infos = spec.key_infos()
    fs = [pa.field("run_index", pa.int64(), nullable=False), pa.field("run_id", pa.string(), nullable=False)]
    for k in spec.input_keys:
        fs.append(pa.field(k, _arrow_type(infos[k].kind), metadata={"unit": infos[k].unit, "role": "input (SI)"}))
    for k in spec.input_keys:
        fs.append(pa.field(f"{k}.written", pa.string(), metadata={"role": "input as written"}))
    for m in spec.metrics:
        fs.append(pa.field(m.name, pa.float64(), metadata={"role": "metric", "recipe": m.recipe}))
    fs += [
        pa.field("status", pa.string(), nullable=False),
        pa.field("error", pa.string()),
        pa.field("warning", pa.string()),
    ]
    meta = {
        "sweep": spec.name,
        "scenario": spec.base.name,
        "params": spec.base.params.name,
        "base_fingerprint": spec.fingerprint,
        "base_overrides": json.dumps(spec.base_overrides, default=str),
        "sampling": spec.sampling,
        "samples": str(spec.samples),
        "seed": str(spec.seed),
    }
    return pa.schema(fs, metadata=meta)


def rows(spec: SweepSpec, runs: Iterable[Run], outcomes: Mapping[str, Mapping[str, Any]]) -> list[dict]:
    out = []
    keys = spec.input_keys
    names = [m.name for m in spec.metrics]
    for r in runs:
        o = outcomes[r.run_id]
        row: dict[str, Any] = {"run_index": r.index, "run_id": r.run_id}
        for k in keys:
            v = r.inputs[k]
            row[k] = list(v) if isinstance(v, tuple) else v
        for k in keys:
            row[f"{k}.written"] = r.written[k]
        for n in names:
            row[n] = o["metrics"].get(n, float("nan"))
        row["status"], row["error"], row["warning"] = o["status"], o.get("error"), o.get("warning")
        out.append(row)
    return out


def table(spec: SweepSpec, runs: list[Run], outcomes: Mapping[str, Mapping[str, Any]]) -> pa.Table:
    """The consolidated table of ``runs`` (sorted by run index)."""
    runs = sorted(runs, key=lambda r: r.index)
    return pa.Table.from_pylist(rows(spec, runs, outcomes), schema=schema(spec))


def recorded_sweep(out_dir: str | Path) -> str | None:
    """The name of the sweep whose results ``out_dir`` holds (its results.parquet, else its
    summary.json), or None for a folder without sweep results."""
    root = Path(out_dir)
    try:
        meta = pq.read_schema(root / "results.parquet").metadata or {}
        if b"sweep" in meta:
            return meta[b"sweep"].decode()
    except (OSError, pa.ArrowException):
        pass
    try:
        name = json.loads((root / "summary.json").read_text()).get("name")
        return str(name) if name else None
    except (OSError, ValueError, AttributeError):
        return None


def outcome_dict(o: Outcome) -> dict[str, Any]:
    return {"status": o.status, "error": o.error, "warning": o.warning, "metrics": dict(o.metrics)}


class Store:
    """An output folder of one sweep, locked while open."""

    def __init__(self, out_dir: str | Path):
        self.root = Path(out_dir)
        if self.root.exists() and not self.root.is_dir():
            raise SweepError(str(self.root), "--out", "exists and is not a folder", "a new or existing folder")
        self.runs_dir = self.root / "runs"
        self.series_dir = self.root / "series"
        self._lock_fh: IO[str] | None = None
        self._seq = 0

    # ------------------------------------------------------------------ lock
    def open(self) -> Store:
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            fcntl = None  # type: ignore[assignment]  # no lock off POSIX
        fh = open(self.root / ".lock", "a+")
        if fcntl is not None:
            try:
                fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                raise SweepError(
                    str(self.root),
                    "--out",
                    "another sweep is writing to this folder",
                    "wait for it to finish, or use another --out folder",
                ) from None
        self._lock_fh = fh
        for d in (self.runs_dir, self.series_dir, self.root):
            if d.is_dir():
                for p in d.iterdir():  # temporary files of a killed session (atomic_path names)
                    if p.name.startswith(".") and p.name.endswith(".tmp"):
                        try:
                            p.unlink()
                        except OSError:
                            pass
        return self

    def close(self) -> None:
        if self._lock_fh is not None:
            self._lock_fh.close()
            self._lock_fh = None

    def __enter__(self) -> Store:
        return self.open()

    def __exit__(self, *exc) -> Literal[False]:
        self.close()
        return False

    # ------------------------------------------------------------------ reading
    def part_files(self) -> list[Path]:
        if not self.runs_dir.is_dir():
            return []
        return sorted(p for p in self.runs_dir.iterdir() if p.name.startswith("part-") and p.name.endswith(".parquet"))

    def finished(self, metric_names: Iterable[str]) -> tuple[dict[str, dict[str, Any]], list[str]]:
        """Outcomes of the runs already in part files (later files win over a failed row)."""
        names = list(metric_names)
        done: dict[str, dict[str, Any]] = {}
        problems: list[str] = []
        for p in self.part_files():
            try:
                tab = pq.read_table(p)
            except Exception as exc:  # noqa: BLE001 - an unreadable part: its runs are redone
                problems.append(f"{p.name}: {exc}")
                continue
            cols = set(tab.column_names)
            for row in tab.to_pylist():
                rid = row.get("run_id")
                if rid is None:
                    continue
                o = {
                    "status": row.get("status", "failed"),
                    "error": row.get("error"),
                    "warning": row.get("warning"),
                    "metrics": {n: row[n] for n in names if n in cols},
                }
                prev = done.get(rid)
                if prev is None or prev["status"] != "ok":
                    done[rid] = o
        return done, problems

    # ------------------------------------------------------------------ writing
    def write_part(self, spec: SweepSpec, runs: list[Run], outcomes: Mapping[str, Mapping[str, Any]]) -> Path:
        self._seq += 1
        name = f"part-{time.time_ns():020d}-{os.getpid()}-{self._seq:05d}.parquet"
        tab = table(spec, runs, outcomes)
        with atomic_path(self.runs_dir / name) as tmp:
            pq.write_table(tab, tmp, compression="zstd")
        return self.runs_dir / name

    def series_paths(self, run_id: str, formats: Iterable[str] = ("parquet",)) -> list[Path]:
        """Where the time series of ``run_id`` goes, one file per format."""
        return [self.series_dir / f"{run_id}.{f}" for f in formats]

    def write_series(
        self,
        run_id: str,
        columns: tuple[str, ...],
        data,
        meta: Mapping[str, Any] | None = None,
        formats: Iterable[str] = ("parquet",),
    ) -> Path:
        """One run's time series (``data``: rows x ``columns``, the result columns' units) in each
        of ``formats`` (parquet, csv, mat), atomically; returns the first file."""
        paths = self.series_paths(run_id, formats)
        for path in paths:
            fmt = path.suffix[1:]
            if fmt == "parquet":
                tab = pa.table({c: data[:, i] for i, c in enumerate(columns)})
                if meta:
                    tab = tab.replace_schema_metadata({k: str(v) for k, v in meta.items()})
                with atomic_path(path) as tmp:
                    pq.write_table(tab, tmp, compression="zstd")
            elif fmt == "csv":
                with atomic_path(path) as tmp:
                    np.savetxt(
                        tmp, np.asarray(data, float), delimiter=",", header=",".join(columns), comments="", fmt="%.9g"
                    )
            elif fmt == "mat":
                write_mat(path, {c: data[:, i] for i, c in enumerate(columns)}, meta=meta)
            else:
                raise ValueError(f"series format {fmt!r}; allowed: parquet, csv, mat")
        return paths[0]

    def write_results(self, tab: pa.Table) -> Path:
        path = self.root / "results.parquet"
        with atomic_path(path) as tmp:
            pq.write_table(tab, tmp)
        return path

    def write_text(self, name: str, text: str) -> None:
        with atomic_path(self.root / name) as tmp:
            tmp.write_text(text)
