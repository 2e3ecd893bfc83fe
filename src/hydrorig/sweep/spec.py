"""Sweep files: what to vary, how to sample it, what to measure.

A sweep file is TOML::

    [sweep]
    name = "constant-load-campaign"
    scenario = "standard-step"        # a shipped scenario or a TOML file (relative to this file)
    params = "thesis-calibrated"      # optional: replaces the scenario's parameter set ("thesis": Appendix C literally)
    sampling = "grid"                 # grid (default) | random | lhs
    # samples = 64, seed = 1          # random / lhs: number of samples and the sampler's seed
    # batch = 8                       # runs per task (default: automatic)
    # keep_series = true              # keep each run's time series in OUT/series/
    # series_format = ["parquet", "mat"]   # the series' files: parquet (default), csv, mat (MATLAB)
    [base]                            # fixed overrides for every run (any scenario or parameter key)
    "scenario.duration" = "4 s"
    [axes]                            # grid axes: the product, in file order, the last varying fastest
    "load.backpressure" = { start = "0 MPa", step = "1.73 MPa", num = 8 }
    "scenario.seed" = [0, 1, 2]
    "bypass.enabled" = [true, false]
    [sample]                          # random / lhs: one distribution per key (crossed with the grid)
    "fluid.bulk_modulus" = { dist = "uniform", low = "0.8 GPa", high = "1.6 GPa" }
    [metrics]                         # see hydrorig.sweep.metrics
    rise_time = "rise_time"

Keys are the dotted keys of scenarios (``load.backpressure``, ``bypass.enabled``,
``scenario.seed``, ...) and of parameter sets (``fluid.bulk_modulus``,
``bypass_controller.kp``, ...), with units. Any problem with the file (unknown key, unit
mismatch, empty axis, unknown metric) raises ONE :class:`SweepError` naming the file, the key
and what is allowed, before anything is written. Values outside a key's range, or
combinations the scenario rejects, are not file errors: those runs are recorded as failed.

Each run has a deterministic id: a hash of the resolved base scenario and parameter set,
the run's own inputs in SI, and the metric definitions. Rerunning a sweep into the same folder
skips every run whose id is already there.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats
from scipy.stats import qmc

from ..engine.columns import RESULT_COLUMNS
from ..engine.result import COLUMNS
from ..params import ParameterError, shipped_sets
from ..params import load as load_params
from ..scenarios import Scenario, load_scenario, shipped_scenarios
from ..schema import read_toml, suggest
from ..units import UnitError, parse_quantity, to_si
from . import keys as K
from .errors import SweepError
from .metrics import MetricSpec, default_metrics, metrics_fingerprint, parse_metric
from .worker import RunContext

SAMPLINGS = ("grid", "random", "lhs")
DISTS = {
    "uniform": ("low", "high"),
    "loguniform": ("low", "high"),
    "normal": ("mean", "std"),
    "lognormal": ("median", "sigma"),
    "triangular": ("low", "mode", "high"),
    "choice": ("values",),
}
_DIST_OPTIONAL = {"normal": ("low", "high")}
_SWEEP_KEYS = (
    "name",
    "description",
    "scenario",
    "params",
    "sampling",
    "samples",
    "seed",
    "batch",
    "keep_series",
    "series_columns",
    "series_format",
    "metrics",
    "max_attempts",
)
#: file formats of the kept time series (``sweep.series_format``, ``--series-format``)
SERIES_FORMATS = ("parquet", "csv", "mat")
_TOP = ("sweep", "base", "axes", "sample", "metrics")
_AXIS_FIELDS = {"values", "start", "stop", "step", "num", "spacing"}


@dataclass(frozen=True)
class Axis:
    """One grid axis: its values in SI, as written, and as handed to the scenario builder."""

    key: str
    info: K.KeyInfo
    si: tuple
    written: tuple
    worker: tuple


@dataclass(frozen=True)
class Distribution:
    """One sampled key: a distribution with SI parameters (``choice``: a list of values)."""

    key: str
    info: K.KeyInfo
    dist: str
    params: Mapping[str, float]
    unit: str = ""  # unit of the written values
    choices_si: tuple = ()
    choices_written: tuple = ()
    choices_worker: tuple = ()

    def ppf(self, u: np.ndarray) -> list:
        """Values for uniform deviates ``u`` in (0, 1) (inverse CDF)."""
        p = self.params
        u = np.clip(np.asarray(u, float), 1e-12, 1 - 1e-12)
        if self.dist == "uniform":
            return list(p["low"] + u * (p["high"] - p["low"]))
        if self.dist == "loguniform":
            return list(np.exp(np.log(p["low"]) + u * (np.log(p["high"]) - np.log(p["low"]))))

        if self.dist == "normal":
            if "low" in p or "high" in p:
                lo = (p.get("low", -math.inf) - p["mean"]) / p["std"]
                hi = (p.get("high", math.inf) - p["mean"]) / p["std"]
                return list(stats.truncnorm.ppf(u, lo, hi, loc=p["mean"], scale=p["std"]))
            return list(stats.norm.ppf(u, loc=p["mean"], scale=p["std"]))
        if self.dist == "lognormal":
            return list(p["median"] * np.exp(p["sigma"] * stats.norm.ppf(u)))
        if self.dist == "triangular":
            w = p["high"] - p["low"]
            return list(stats.triang.ppf(u, (p["mode"] - p["low"]) / w, loc=p["low"], scale=w))
        n = len(self.choices_si)
        return [int(min(n - 1, math.floor(x * n))) for x in u]  # choice: indices


@dataclass(frozen=True)
class Run:
    """One run of a sweep: index in the sweep's order, id, and its inputs."""

    index: int
    run_id: str
    overrides: Mapping[str, Any]  # as handed to the scenario builder
    inputs: Mapping[str, Any]  # SI (what the table stores)
    written: Mapping[str, str]  # as written in the sweep file (or generated, with its unit)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep (build one with :func:`load_sweep`)."""

    name: str
    source: str
    base: Scenario
    axes: tuple[Axis, ...] = ()
    dists: tuple[Distribution, ...] = ()
    sampling: str = "grid"
    samples: int = 0
    seed: int = 0
    metrics: tuple[MetricSpec, ...] = ()
    base_overrides: Mapping[str, Any] = field(default_factory=dict)
    description: str = ""
    batch: int | None = None
    keep_series: bool = False
    series_columns: tuple[str, ...] | None = None
    series_formats: tuple[str, ...] = ("parquet",)
    max_attempts: int = 3
    text: str | None = field(default=None, repr=False)
    scenario_ref: str = ""
    params_ref: str | None = None

    # ------------------------------------------------------------------ identity
    @property
    def fingerprint(self) -> str:
        """Hash of the resolved base scenario and parameter set (SI values)."""
        d = {
            f.name: getattr(self.base, f.name)
            for f in fields(Scenario)
            if f.name not in ("raw", "origin", "description", "params")
        }
        d["params"] = sorted((k, v) for k, v in self.base.params.values.items())
        return hashlib.sha256(json.dumps(d, sort_keys=True, default=repr).encode()).hexdigest()[:16]

    @property
    def input_keys(self) -> tuple[str, ...]:
        """The keys the sweep varies: the axes', then the sampled distributions'."""
        return tuple(a.key for a in self.axes) + tuple(d.key for d in self.dists)

    def key_infos(self) -> dict[str, K.KeyInfo]:
        """What each varied key holds (kind, SI unit), by key."""
        return {**{a.key: a.info for a in self.axes}, **{d.key: d.info for d in self.dists}}

    @property
    def n_runs(self) -> int:
        """The number of runs: the grid's points, times the samples where distributions are drawn."""
        n = math.prod(len(a.si) for a in self.axes) if self.axes else 1
        return n * (self.samples if self.dists else 1)

    def context(self, hooks: Mapping[str, Any] | None = None) -> RunContext:
        """What the workers need to build and measure the runs (picklable); ``hooks``: extra
        callables by name for the workers."""
        return RunContext(
            self.fingerprint,
            dict(self.base.raw),
            self.base.params,
            self.metrics,
            self.series_columns if self.keep_series else None,
            dict(hooks or {}),
        )

    # ------------------------------------------------------------------ the runs
    def _sample_points(self) -> list[list[tuple[Any, str, Any]]]:
        if not self.dists:
            return [[]]
        d = len(self.dists)
        if self.sampling == "lhs":
            u = qmc.LatinHypercube(d=d, rng=np.random.default_rng(self.seed)).random(self.samples)
        else:
            u = np.random.default_rng(self.seed).random((self.samples, d))
        cols = []
        for j, dist in enumerate(self.dists):
            vals = dist.ppf(u[:, j])
            if dist.dist == "choice":
                cols.append([(dist.choices_si[i], dist.choices_written[i], dist.choices_worker[i]) for i in vals])
            else:
                fac = _factor(dist.unit, dist.info.unit)
                col = []
                for v in vals:
                    v = float(v)
                    if dist.info.kind == "int":
                        v = int(round(v))
                    w = f"{v / fac:.6g} {dist.unit}".strip() if dist.info.kind == "num" else str(v)
                    col.append((v, w, K.for_worker(dist.info, v)))
                cols.append(col)
        return [list(row) for row in zip(*cols)]

    def runs(self) -> list[Run]:
        """All runs in the sweep's order: samples outer, grid inner (last axis fastest)."""
        fp = self.fingerprint
        mfp = metrics_fingerprint(self.metrics)
        keys_ax = [a.key for a in self.axes]
        keys_d = [d.key for d in self.dists]
        grid = list(itertools.product(*[list(zip(a.si, a.written, a.worker)) for a in self.axes]))
        out: list[Run] = []
        i = 0
        for sample in self._sample_points():
            for point in grid:
                items = list(zip(keys_d, sample)) + list(zip(keys_ax, point))
                inputs = {k: v[0] for k, v in items}
                out.append(
                    Run(i, run_id(fp, inputs, mfp), {k: v[2] for k, v in items}, inputs, {k: v[1] for k, v in items})
                )
                i += 1
        return out


def run_id(fingerprint: str, inputs: Mapping[str, Any], metrics_fp: str = "") -> str:
    """Deterministic id of a run: hash of the base (``fingerprint``, :attr:`SweepSpec.fingerprint`),
    its SI ``inputs`` and the metric definitions (``metrics_fp``, their fingerprint)."""
    payload = json.dumps(
        [fingerprint, sorted((k, list(v) if isinstance(v, tuple) else v) for k, v in inputs.items()), metrics_fp],
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(payload.encode()).hexdigest()[:16]


def _factor(unit: str, si_unit: str) -> float:
    if not unit:
        return 1.0
    return to_si(f"1 {unit}", si_unit or "dimensionless")


# ====================================================================== parsing
def shipped_sweeps() -> list[str]:
    """Names of the sweep files shipped with hydrorig."""
    d = resources.files("hydrorig.sweep") / "data"
    return sorted(p.name[:-5] for p in d.iterdir() if p.name.endswith(".toml"))


def shipped_path(name: str) -> Path:
    """The path of the shipped sweep file ``name`` (``sweep/data/<name>.toml``)."""
    return Path(str(resources.files("hydrorig.sweep") / "data" / f"{name}.toml"))


def _flatten(d: Mapping[str, Any], prefix: str = "", leaf=lambda v: False) -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping) and not leaf(v):
            out += _flatten(v, key + ".", leaf)
        else:
            out.append((key, v))
    return out


def load_sweep(
    path_or_data: str | Path | Mapping[str, Any],
    *,
    params: str | None = None,
    base_dir: str | Path | None = None,
    where: str | None = None,
) -> SweepSpec:
    """Read and validate a sweep file: ``path_or_data`` is a path, a shipped name, or the TOML
    content as a dict.

    ``params`` (a shipped set or a parameter file) replaces the file's ``sweep.params``;
    ``base_dir``: where relative paths in a dict's content start (default the working folder);
    ``where``: the name errors give a dict's content.

    Raises
    ------
    SweepError
        One error naming the file, the key and what is allowed.
    """
    text = None
    if isinstance(path_or_data, Mapping):
        data = dict(path_or_data)
        label = where or "<sweep dict>"
        bdir = Path(base_dir) if base_dir else Path.cwd()
    else:
        s = str(path_or_data)
        if s in shipped_sweeps() and not Path(s).exists():
            path, label = shipped_path(s), f"{s}.toml"
        else:
            path, label = Path(s), s
        label = where or label

        data, text = read_toml(
            path,
            label,
            "a sweep TOML file or a shipped sweep (" + ", ".join(shipped_sweeps()) + ")",
            SweepError,
            text=True,
        )
        bdir = Path(base_dir) if base_dir else path.parent
    if params is not None:
        if not isinstance(data.get("sweep"), Mapping):
            raise SweepError(label, "sweep", "missing [sweep] table", 'a [sweep] table with at least scenario = "..."')
        data = {**data, "sweep": {**data["sweep"], "params": str(params)}}
    return _parse(data, label, bdir, text)


def _ref(value: str, bdir: Path, shipped: list[str]) -> str:
    if value in shipped:
        return value
    p = Path(value)
    if not p.is_absolute() and (bdir / p).exists():
        return str((bdir / p).resolve())
    return value


def _parse(data: dict, where: str, bdir: Path, text: str | None) -> SweepSpec:
    for top in data:
        if top not in _TOP:
            raise SweepError(where, top, "unknown table or key", "tables: " + ", ".join(f"[{t}]" for t in _TOP))
    sw = data.get("sweep")
    if not isinstance(sw, Mapping):
        raise SweepError(where, "sweep", "missing [sweep] table", 'a [sweep] table with at least scenario = "..."')
    for k in sw:
        if k not in _SWEEP_KEYS:
            raise SweepError(
                where,
                f"sweep.{k}",
                "unknown key",
                suggest(k, _SWEEP_KEYS, n=2, fallback="keys of [sweep]: " + ", ".join(_SWEEP_KEYS)),
            )
    if "scenario" not in sw or not isinstance(sw["scenario"], str):
        raise SweepError(
            where,
            "sweep.scenario",
            "missing or not text",
            "a shipped scenario (" + ", ".join(shipped_scenarios()) + ") or a scenario TOML file",
        )
    name = sw.get("name", Path(where).stem if where.endswith(".toml") else "sweep")
    if not isinstance(name, str) or not name:
        raise SweepError(where, "sweep.name", f"expected text, got {name!r}", "text")
    scenario_ref = _ref(sw["scenario"], bdir, shipped_scenarios())
    params_ref = sw.get("params")
    if params_ref is not None:
        if not isinstance(params_ref, str):
            raise SweepError(
                where,
                "sweep.params",
                f"expected text, got {params_ref!r}",
                "a shipped set (" + ", ".join(shipped_sets()) + ") or a parameter TOML file",
            )
        params_ref = _ref(params_ref, bdir, shipped_sets())

    # ---------------------------------------------------------------- base scenario
    try:
        pset = None
        if params_ref is not None:
            pset = load_params(params_ref)
        base0 = load_scenario(scenario_ref, params=pset)
    except ParameterError as exc:
        k = "sweep.params" if params_ref is not None and exc.source.startswith(str(params_ref)) else "sweep.scenario"
        raise SweepError(where, k, f"{exc}", "a loadable scenario and parameter set") from None
    base_tab = data.get("base", {})
    if not isinstance(base_tab, Mapping):
        raise SweepError(where, "base", "expected a table", "[base] with dotted keys and values")
    base_over: dict[str, Any] = {}
    for k, v in _flatten(base_tab):
        info = K.key_info(where, k, base0, f"base.{k}")
        K.convert(where, f"base.{k}", info, v)  # unit / choice check
        base_over[k] = v
    try:
        base = load_scenario(scenario_ref, base_over or None, params=pset) if base_over else base0
    except ParameterError as exc:
        k = f"base.{exc.key}" if exc.key in base_over else "base"
        raise SweepError(where, k, exc.problem, exc.allowed) from None

    # ---------------------------------------------------------------- axes
    axes_tab = data.get("axes", {})
    if not isinstance(axes_tab, Mapping):
        raise SweepError(where, "axes", "expected a table", "[axes] with one entry per key")
    axes = []
    for k, v in _flatten(axes_tab, leaf=lambda m: bool(_AXIS_FIELDS & set(m))):
        label = f"axes.{k}"
        info = K.key_info(where, k, base, label)
        if k in base_over:
            raise SweepError(where, label, "key also set in [base]", "a key either fixed in [base] or varied in [axes]")
        axes.append(_axis(where, label, info, v, bdir))

    # ---------------------------------------------------------------- sampling
    sampling = sw.get("sampling", "lhs" if "sample" in data else "grid")
    if sampling not in SAMPLINGS:
        raise SweepError(where, "sweep.sampling", f"unknown sampling {sampling!r}", "one of " + ", ".join(SAMPLINGS))
    samp_tab = data.get("sample", {})
    if not isinstance(samp_tab, Mapping):
        raise SweepError(where, "sample", "expected a table", "[sample] with one distribution per key")
    dists = []
    for k, v in _flatten(samp_tab, leaf=lambda m: "dist" in m):
        label = f"sample.{k}"
        info = K.key_info(where, k, base, label)
        if k in base_over or any(a.key == k for a in axes):
            raise SweepError(where, label, "key also set in [base] or [axes]", "each key in one place")
        dists.append(_dist(where, label, info, v))
    samples, seed = 0, 0
    if sampling == "grid":
        if dists:
            raise SweepError(
                where, "sweep.sampling", "[sample] needs random or lhs sampling", 'sampling = "lhs" or "random"'
            )
        for k in ("samples", "seed"):
            if k in sw:
                raise SweepError(
                    where, f"sweep.{k}", "only used with random or lhs sampling", 'sampling = "lhs" or "random"'
                )
    else:
        if not dists:
            raise SweepError(
                where,
                "sample",
                f"{sampling} sampling needs distributions",
                '[sample] with e.g. "fluid.bulk_modulus" = { dist = "uniform", low = "0.8 GPa", high = "1.6 GPa" }',
            )
        raw_samples = sw.get("samples")
        if isinstance(raw_samples, bool) or not isinstance(raw_samples, int) or raw_samples < 1:
            raise SweepError(
                where, "sweep.samples", f"expected a positive whole number, got {raw_samples!r}", "samples >= 1"
            )
        samples = raw_samples
        seed = sw.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise SweepError(where, "sweep.seed", f"expected a whole number >= 0, got {seed!r}", "an integer >= 0")

    # ---------------------------------------------------------------- metrics
    def ref_parser(label: str, raw: Any):
        if not isinstance(raw, Mapping):
            raise SweepError(where, label, f"expected a table, got {raw!r}", '{"bypass.enabled" = false}')
        worker, wr = [], []
        for k, v in _flatten(raw):
            info = K.key_info(where, k, base, f"{label}.{k}")
            si = K.convert(where, f"{label}.{k}", info, v)
            worker.append((k, K.for_worker(info, si)))
            wr.append((k, K.written(v)))
        return tuple(sorted(worker)), tuple(sorted(wr))

    m_raw = data.get("metrics", sw.get("metrics"))
    if "metrics" in data and "metrics" in sw:
        raise SweepError(where, "sweep.metrics", "metrics given twice", "either [metrics] or sweep.metrics = [...]")
    if m_raw is None:
        m_raw = default_metrics(base.circuit, base.command_kind)
    if isinstance(m_raw, list):
        if not all(isinstance(x, str) for x in m_raw):
            raise SweepError(
                where, "sweep.metrics", "expected a list of recipe names", 'e.g. ["rise_time", "percent_overshoot"]'
            )
        m_raw = {x: x for x in m_raw}
    if not isinstance(m_raw, Mapping):
        raise SweepError(where, "metrics", f"cannot read {m_raw!r}", "a [metrics] table")
    if not m_raw:
        raise SweepError(where, "metrics", "no metrics", 'at least one metric, e.g. rise_time = "rise_time"')
    metrics = tuple(parse_metric(where, n, v, ref_parser) for n, v in m_raw.items())

    # ---------------------------------------------------------------- execution options
    batch = sw.get("batch")
    if batch is not None and (isinstance(batch, bool) or not isinstance(batch, int) or batch < 0):
        raise SweepError(
            where, "sweep.batch", f"expected a whole number >= 0, got {batch!r}", "0 (automatic) or runs per task"
        )
    keep = sw.get("keep_series", False)
    if not isinstance(keep, bool):
        raise SweepError(where, "sweep.keep_series", f"expected true or false, got {keep!r}", "true, false")

    cols = sw.get("series_columns")
    if cols is not None:
        if not isinstance(cols, list) or not cols or any(c not in COLUMNS for c in cols):
            bad = next((c for c in (cols if isinstance(cols, list) else [cols]) if c not in COLUMNS), cols)
            raise SweepError(
                where, "sweep.series_columns", f"unknown column {bad!r}", "a list of: " + ", ".join(COLUMNS)
            )
        cols = tuple(dict.fromkeys(["t_s", *cols]))
    fmts = parse_series_formats(where, "sweep.series_format", sw.get("series_format", "parquet"))
    max_att = sw.get("max_attempts", 3)
    if isinstance(max_att, bool) or not isinstance(max_att, int) or max_att < 1:
        raise SweepError(
            where, "sweep.max_attempts", f"expected a whole number >= 1, got {max_att!r}", "an integer >= 1"
        )
    desc = sw.get("description", "")
    spec = SweepSpec(
        name=name,
        source=where,
        base=base,
        axes=tuple(axes),
        dists=tuple(dists),
        sampling=sampling,
        samples=samples,
        seed=seed,
        metrics=metrics,
        base_overrides=base_over,
        description=str(desc),
        batch=batch or None,
        keep_series=keep,
        series_columns=cols or tuple(RESULT_COLUMNS),
        series_formats=fmts,
        max_attempts=max_att,
        text=text,
        scenario_ref=scenario_ref,
        params_ref=params_ref,
    )
    return spec


def parse_series_formats(where: str, key: str, raw: Any) -> tuple[str, ...]:
    """``"parquet"``, ``"csv,mat"`` or ``["parquet", "mat"]`` -> a tuple of :data:`SERIES_FORMATS`."""
    items = raw.split(",") if isinstance(raw, str) else raw
    if not isinstance(items, (list, tuple)) or not all(isinstance(x, str) for x in items):
        raise SweepError(where, key, f"expected a format or a list of formats, got {raw!r}", ", ".join(SERIES_FORMATS))
    out = tuple(dict.fromkeys(x.strip().lower() for x in items if x.strip()))
    bad = [x for x in out if x not in SERIES_FORMATS]
    if bad or not out:
        raise SweepError(
            where,
            key,
            f"unknown format {bad[0] if bad else raw!r}",
            "one or more of " + ", ".join(SERIES_FORMATS) + ', e.g. ["parquet", "mat"]',
        )
    return out


def _num_written(where: str, label: str, info: K.KeyInfo, x: Any) -> tuple[float, str]:
    """(SI value, the unit the user wrote) of one range bound."""
    si = (
        K.convert(where, label, K.KeyInfo(info.key, "num", info.unit, require_unit=info.require_unit), x)
        if info.kind == "num"
        else float(K.convert(where, label, info, x))
    )
    unit = ""
    if isinstance(x, str):
        try:
            unit = parse_quantity(x)[1]
        except UnitError:
            unit = ""
    return si, unit


def _axis(where: str, label: str, info: K.KeyInfo, v: Any, bdir: Path) -> Axis:
    if isinstance(v, Mapping):
        bad = sorted(set(v) - _AXIS_FIELDS)
        if bad:
            raise SweepError(
                where,
                f"{label}.{bad[0]}",
                "unknown axis field",
                'values = [...], or start with stop/step/num (and spacing = "linear" or "log")',
            )
        if "values" in v:
            if len(v) > 1:
                raise SweepError(where, label, "values together with start/stop/step/num", "either values or a range")
            v = v["values"]
        else:
            v = _range(where, label, info, v)
            si = tuple(x[0] for x in v)
            return Axis(info.key, info, si, tuple(x[1] for x in v), tuple(K.for_worker(info, s) for s in si))
    if not isinstance(v, list):
        v = [v]
    if len(v) == 0:
        raise SweepError(where, label, "empty axis", "at least one value: a list [a, b, ...] or {start, stop, num}")
    si_l, wr_l, wk_l = [], [], []
    for x in v:
        s = K.convert(where, label, info, x)
        if info.key == "scenario.params":
            wk = _ref(s, bdir, shipped_sets())
        else:
            wk = K.for_worker(info, s)
        if s in si_l:
            raise SweepError(where, label, f"duplicate value {x!r}", "distinct values on an axis")
        si_l.append(s)
        wr_l.append(K.written(x))
        wk_l.append(wk)
    return Axis(info.key, info, tuple(si_l), tuple(wr_l), tuple(wk_l))


def _range(where: str, label: str, info: K.KeyInfo, v: Mapping[str, Any]) -> list[tuple[Any, str]]:
    if info.kind not in ("num", "int"):
        raise SweepError(where, label, f"a range needs a numeric key; {info.key} holds {info.kind}", "values = [...]")
    if "start" not in v:
        raise SweepError(
            where, label, "range without start", "{start, stop, num}, {start, step, num} or {start, stop, step}"
        )
    start, unit = _num_written(where, f"{label}.start", info, v["start"])
    has = {k for k in ("stop", "step", "num") if k in v}
    if len(has) != 2:
        raise SweepError(
            where,
            label,
            "a range needs exactly two of stop, step, num",
            "{start, stop, num}, {start, step, num} or {start, stop, step}",
        )
    num = v.get("num")
    if num is not None and (isinstance(num, bool) or not isinstance(num, int) or num < 0):
        raise SweepError(where, f"{label}.num", f"expected a whole number, got {num!r}", "num >= 1")
    spacing = v.get("spacing", "linear")
    if spacing not in ("linear", "log"):
        raise SweepError(where, f"{label}.spacing", f"unknown spacing {spacing!r}", "'linear' or 'log'")
    if num == 0:
        raise SweepError(where, label, "empty axis (num = 0)", "num >= 1")
    stop = _num_written(where, f"{label}.stop", info, v["stop"])[0] if "stop" in v else None
    step = _num_written(where, f"{label}.step", info, v["step"])[0] if "step" in v else None
    if spacing == "log":
        if stop is None or num is None:
            raise SweepError(
                where,
                f"{label}.spacing",
                "log spacing needs start, stop and num",
                '{start, stop, num, spacing = "log"}',
            )
        if start <= 0 or stop <= 0:
            raise SweepError(where, label, "log spacing needs positive start and stop", "start > 0, stop > 0")
        vals = list(np.geomspace(start, stop, num))
    elif num is not None and stop is not None:
        vals = list(np.linspace(start, stop, num))
    elif num is not None:
        assert step is not None  # exactly two of stop, step, num
        if step == 0:
            raise SweepError(where, f"{label}.step", "step is zero", "a non-zero step")
        vals = [start + i * step for i in range(num)]
    else:
        assert stop is not None  # exactly two of stop, step, num
        if step == 0 or step is None or (stop - start) / step < -1e-9:
            raise SweepError(
                where,
                label,
                "empty axis: the step does not lead from start to stop",
                "a step with the sign of stop - start",
            )
        n = int(math.floor((stop - start) / step + 1e-9)) + 1
        vals = [start + i * step for i in range(n)]
    if not vals:
        raise SweepError(where, label, "empty axis", "at least one value")
    fac = _factor(unit, info.unit) if info.kind == "num" else 1.0
    out: list[tuple[Any, str]] = []
    for x in vals:
        x = float(x)
        if info.kind == "int":
            if abs(x - round(x)) > 1e-9:
                raise SweepError(where, label, f"value {x:g} is not a whole number", "whole-number start and step")
            x = int(round(x))
            out.append((x, str(x)))
        else:
            out.append((x, f"{x / fac:.6g} {unit}".strip()))
    if len({o[0] for o in out}) != len(out):
        raise SweepError(where, label, "duplicate values in the range", "distinct values")
    return out


def _dist(where: str, label: str, info: K.KeyInfo, v: Any) -> Distribution:
    if not isinstance(v, Mapping) or "dist" not in v:
        raise SweepError(
            where,
            label,
            f"cannot read {v!r}",
            '{ dist = "uniform", low = ..., high = ... }; dists: ' + ", ".join(DISTS),
        )
    dist = v["dist"]
    if dist not in DISTS:
        raise SweepError(where, f"{label}.dist", f"unknown distribution {dist!r}", "one of " + ", ".join(DISTS))
    need = DISTS[dist]
    allowed = set(need) | set(_DIST_OPTIONAL.get(dist, ())) | {"dist"}
    bad = sorted(set(v) - allowed)
    if bad:
        raise SweepError(
            where,
            f"{label}.{bad[0]}",
            f"not a parameter of {dist!r}",
            "parameters: " + ", ".join(sorted(allowed - {"dist"})),
        )
    miss = [k for k in need if k not in v]
    if miss:
        raise SweepError(
            where, f"{label}.{miss[0]}", f"missing parameter of {dist!r}", "parameters: " + ", ".join(need)
        )
    if dist == "choice":
        ax = _axis(where, f"{label}.values", info, v["values"], Path.cwd())
        return Distribution(info.key, info, dist, {}, "", ax.si, ax.written, ax.worker)
    if info.kind not in ("num", "int"):
        raise SweepError(
            where, f"{label}.dist", f"{info.key} holds {info.kind} values", 'dist = "choice", values = [...]'
        )
    params: dict[str, float] = {}
    unit = ""
    for k in need + tuple(x for x in _DIST_OPTIONAL.get(dist, ()) if x in v):
        if k == "sigma":
            x = v[k]
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not x > 0:
                raise SweepError(
                    where,
                    f"{label}.sigma",
                    f"expected a positive number, got {x!r}",
                    "sigma > 0 (log-space standard deviation)",
                )
            params[k] = float(x)
            continue
        if k == "std":
            si, u = _num_written(where, f"{label}.std", K.KeyInfo(info.key, "num", info.unit), v[k])
        else:
            si, u = _num_written(where, f"{label}.{k}", info, v[k])
        params[k] = si
        if not unit and u:
            unit = u
    p = params
    if dist in ("uniform", "loguniform") and not p["low"] < p["high"]:
        raise SweepError(where, label, "low must be below high", "low < high")
    if dist == "loguniform" and p["low"] <= 0:
        raise SweepError(where, f"{label}.low", "loguniform needs low > 0", "0 < low < high")
    if dist == "normal" and not p["std"] > 0:
        raise SweepError(where, f"{label}.std", "std must be positive", "std > 0")
    if dist == "normal" and p.get("low", -math.inf) >= p.get("high", math.inf):
        raise SweepError(where, label, "low must be below high", "low < high")
    if dist == "lognormal" and p["median"] <= 0:
        raise SweepError(where, f"{label}.median", "median must be positive", "median > 0")
    if (
        dist == "triangular"
        and not p["low"] <= p["mode"] <= p["high"]
        or dist == "triangular"
        and p["low"] == p["high"]
    ):
        raise SweepError(where, label, "need low <= mode <= high and low < high", "low <= mode <= high")
    return Distribution(info.key, info, dist, params, unit if info.kind == "num" else "")
