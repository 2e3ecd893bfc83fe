"""Calibration targets files: what a whole-circuit calibration fits and to which claims.

A targets file names the published claims (``data/claims.csv``, scored by :mod:`hydrorig.claims`)
and the measured metrics of scenario runs a parameter set is fitted to, the free parameters with
their bounds and justifications, and the deviations held.  It lives with the claims because both
read it: the calibration (:mod:`hydrorig.calibration`) fits what it names, and the claims' scoring
calls a claim *fitted* for a set whose sources name the file.  The format::


    [calibration]
    base = "thesis"                          # set to start from
    basis = ["prediction"]                   # claims of this basis (claims.csv column) ...
    claims = ["*"]                           # ... matching these ids (glob patterns)
    exclude = ["F512-*"]                     # not fitted (say why in a comment)
    maxiter = 12                             # global stage (generations)
    popsize = 4                              # population = popsize x number of free parameters
    stall = 2                                # end it after 2 generations without a 0.1 % gain (0: never)
    loss = "normalised"                      # (default) sum of squared normalised errors; "count", "squared"

    [calibration.weights]                    # a claim's weight (exact id or glob; default 1)
    "T33-*" = 0.5

    [sigma]                                  # normalised loss: each fitted claim's scatter, with its source
    "F38-*" = { abs = 1.0, why = "Figure 3.8 read to +/- 1 ms" }      # in the claim's unit
    "T31-k*" = { rel = 0.05, why = "Table 3.1: two digits" }           # a fraction of the value

    [fixed]                                  # deviations held, not fitted (value and justification)
    "amplifier.voltage_limited" = { value = "yes", why = "..." }

    [free."fluid.bulk_modulus"]              # free parameters (or --free KEY[lo:hi] on the command line)
    lo = "0.5 GPa"
    hi = "1.45 GPa"
    why = "effective bulk modulus with hoses and entrained air"

    [experiments.constant-load-campaign]     # what the fit runs (operating points, methods)
    points = ["0 MPa", "3.46 MPa", "6.92 MPa", "10.38 MPa"]

    [holdout.experiments.constant-load-campaign]   # the same claims at other points: checked, not fitted
    points = ["1.73 MPa", "5.19 MPa", "8.65 MPa", "12.11 MPa"]

    [[target]]                               # a measured metric of a scenario run
    name = "rise at 5.18 MPa"
    scenario = "standard-step"
    set = { "load.backpressure" = "5.18 MPa", "bypass.enabled" = false }
    metric = "rise_time"                     # rise_time | percent_overshoot | final | peak | ...
    column = "motor_speed_rad_s"
    value = "34 ms"
    tolerance = 0.1                          # relative (or "2 ms")
    weight = 1.0
"""

from __future__ import annotations

import fnmatch
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..analysis.registry import METRICS as _REGISTRY
from ..analysis.registry import MetricSpec, measure
from ..engine.result import COLUMNS
from ..params import SPECS, ParameterError
from ..params.loader import read_toml
from ..schema import suggest
from ..schema import to_si as schema_to_si
from ..units import UnitError, from_si, to_si

__all__ = [
    "R_CLIP",
    "LOSSES",
    "CalibrationError",
    "FreeParameter",
    "parse_free",
    "METRICS",
    "MetricTarget",
    "metric_of",
    "Limit",
    "Sigma",
    "parse_sigma",
    "sigma_for",
    "TargetSpec",
    "load_targets",
    "find_targets",
]

#: a residual is clipped at this many tolerances
R_CLIP = 3.0
LOSSES = ("squared", "count", "normalised")


def find_targets(name: str, pset=None) -> Path | None:
    """A targets file named in a set's sources: the name as a path, beside the set's file, or a
    shipped one (``hydrorig/calibration/data``, ``hydrorig/params/data``); None if not found.

    ``pset``: the set whose file's folder is searched too (None: only the name and the shipped ones).
    """
    cands = [Path(name)]
    if pset is not None and pset.origin:
        cands.append(Path(pset.origin).parent / name)
    shipped = resources.files("hydrorig")  # the data folders as files: nothing above this floor is imported
    for folder in ("calibration", "params"):
        cands.append(Path(str(shipped / folder / "data" / name)))
    return next((p for p in cands if p.is_file()), None)


class CalibrationError(ParameterError):
    """A targets file or free-parameter specification that cannot be used."""


# ----------------------------------------------------------------------------- free parameters
@dataclass(frozen=True)
class FreeParameter:
    """A parameter the fit may move: key, bounds (SI), log scale, and the physical justification."""

    key: str
    lo: float
    hi: float
    why: str = ""
    log: bool = False

    def to_unit(self, x: float) -> float:
        """SI value -> [0, 1] on the fit's scale."""
        if self.log:
            return (math.log(x) - math.log(self.lo)) / (math.log(self.hi) - math.log(self.lo))
        return (x - self.lo) / (self.hi - self.lo)

    def from_unit(self, u: float) -> float:
        """The SI value at ``u`` in [0, 1] over the bounds (log scale where ``log``; clipped to [0, 1])."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return math.exp(math.log(self.lo) + u * (math.log(self.hi) - math.log(self.lo)))
        return self.lo + u * (self.hi - self.lo)

    def shown(self, x: float) -> str:
        """``x`` [SI] in the parameter's display unit, as text."""
        sp = SPECS[self.key]
        u = sp.display_unit
        return f"{from_si(x, u, sp.unit):.6g} {u}".strip() if sp.unit else f"{x:.6g}"

    @property
    def bounds_text(self) -> str:
        """The bounds as text in the parameter's display unit: ``[lo, hi]``."""
        return f"[{self.shown(self.lo)}, {self.shown(self.hi)}]"


def _si(where: str, key: str, raw: Any) -> float:
    """A bound of a free parameter, read by the one converter (unit, range: as in a parameter file)."""
    sp = SPECS.get(key)
    if sp is None:
        raise CalibrationError(
            where,
            key,
            "not a parameter-set key",
            suggest(key, SPECS, fallback="a dotted key of a parameter set, e.g. fluid.bulk_modulus"),
        )
    if not sp.numeric:
        raise CalibrationError(where, key, "a text-valued key cannot be fitted", "a numeric key")
    return float(schema_to_si(raw, sp, where, error=CalibrationError))


def parse_free(text: str, where: str = "--free", why: str = "") -> FreeParameter:
    """``"fluid.bulk_modulus[0.5 GPa:1.45 GPa]"`` (``log:`` prefix inside the brackets for a log scale).

    ``text``: the specification; ``where``: what an error names; ``why``: the justification.
    """
    s = text.strip()
    if "[" not in s or not s.endswith("]"):
        raise CalibrationError(
            where,
            s,
            "expected KEY[lo:hi]",
            'e.g. fluid.bulk_modulus["0.5 GPa":"1.45 GPa"] or fluid.bulk_modulus[0.5 GPa:1.45 GPa]',
        )
    key, rng = s[:-1].split("[", 1)
    key = key.strip()
    log = False
    if rng.startswith("log:"):
        log, rng = True, rng[4:]
    parts = [p.strip().strip('"').strip("'") for p in rng.split(":")]
    if len(parts) != 2:
        raise CalibrationError(where, key, f"bounds {rng!r}: expected lo:hi", "e.g. [0.5 GPa:1.45 GPa]")
    return _free(where, key, parts[0], parts[1], why, log)


def _free(where: str, key: str, lo_raw: Any, hi_raw: Any, why: str, log: bool) -> FreeParameter:
    lo, hi = _si(where, key, lo_raw), _si(where, key, hi_raw)
    if not lo < hi:
        raise CalibrationError(where, key, f"bounds {lo_raw!r}:{hi_raw!r} must satisfy lo < hi", "finite lo < hi")
    if log and lo <= 0:
        raise CalibrationError(where, key, "a log scale needs lo > 0", "lo > 0")
    return FreeParameter(key, lo, hi, why, log)


# ----------------------------------------------------------------------------- metric targets
# the metrics a metric target may name: entries of the one registry (hydrorig.analysis.registry)
METRICS = (
    "rise_time",
    "rise_time_10_90",
    "percent_overshoot",
    "overshoot",
    "undershoot_percent",
    "settling_time",
    "final",
    "peak",
    "peak_time",
    "mean",
    "max",
    "min",
    "limit_cycle",
)
assert all(m in _REGISTRY for m in METRICS)


@dataclass(frozen=True)
class MetricTarget:
    """A measured metric of one scenario run: ``metric`` of ``column`` after the command's step."""

    name: str
    scenario: str
    keys: Mapping[str, Any]
    metric: str
    column: str
    value: float
    tolerance: float
    relative: bool = True
    weight: float = 1.0
    window: tuple[float, float] | None = None

    def residual(self, sim: float) -> float:
        """The normalised residual of the simulated value ``sim`` [the metric's SI unit], clipped at
        :data:`R_CLIP` (a missing or non-finite value: the clip).
        """
        if sim is None or not math.isfinite(sim):
            return R_CLIP
        scale = self.tolerance * (abs(self.value) if self.relative else 1.0)
        return max(-R_CLIP, min(R_CLIP, (sim - self.value) / scale)) if scale > 0 else 0.0


def metric_of(result, target: MetricTarget) -> float:
    """Evaluate ``target.metric`` on a :class:`~hydrorig.Result` (SI; the step is the command's first change),
    by the registry's definition (:mod:`hydrorig.analysis.registry`): step metrics with the final value
    the Eq 2.1 mean over the window (default: the second half of the post-step record); ``mean``,
    ``max``, ``min`` over the window, both ends included; ``limit_cycle`` from the window's start
    to the end of the record.  Raises ValueError when the metric cannot be computed.

    ``result``: the run measured.
    """
    sc = result.scenario
    t = result.t
    ts = [x for x, a, b in zip(sc.command_times[1:], sc.command_values, sc.command_values[1:]) if a != b]
    t_step = ts[0] if ts else sc.command_times[0]
    w0, w1 = target.window or (t_step + 0.5 * (t[-1] - t_step), t[-1])
    name = target.metric
    if name in ("mean", "max", "min"):
        # the last sample at or before w1 is inside: half a period past it
        spec = MetricSpec(
            name, name, column=target.column, window=(("abs", w0), ("abs", w1 + 0.5 * float(t[1] - t[0])))
        )
    elif name == "limit_cycle":
        spec = MetricSpec(name, name, column=target.column, window=(("abs", w0), ("abs", float(t[-1]))))
    else:
        spec = MetricSpec(name, name, column=target.column, t_step=t_step, final_window=(w0, t[-1] + 1e-9))
    vals, notes = measure(result, (spec,))
    if notes:
        raise ValueError(notes[0])
    return float(vals[name])


@dataclass(frozen=True)
class Limit:
    """A constraint on experiment series: every point of ``series`` must stay <= ``max``
    (e.g. no limit cycle, ``limit_cycle <= 0.5``); each point over it costs ``weight``."""

    name: str
    experiment: str
    series: tuple[str, ...]
    max: float
    weight: float = 5.0


# ----------------------------------------------------------------------------- scatter of the published values
@dataclass(frozen=True)
class Sigma:
    """The normalising scatter of the claims matching ``pattern`` (a glob of claim ids) in a
    normalised fit: ``abs`` in the claim's unit, or ``rel`` (a fraction of the published value,
    or of a test's threshold); ``why``: where it comes from (the published scatter, or the
    reading accuracy of the table or figure)."""

    pattern: str
    abs: float | None = None
    rel: float | None = None
    why: str = ""

    def of(self, ref: float) -> float:
        """sigma in the claim's unit for the published value (or threshold) ``ref``."""
        if self.abs is not None:
            return self.abs
        assert self.rel is not None
        return self.rel * max(abs(ref), 1e-12)


def parse_sigma(where: str, raw: Mapping[str, Any]) -> list[Sigma]:
    """The ``[sigma]`` table of a targets file (pattern -> ``{abs | rel, why}``); errors name ``where``."""
    out = []
    for pat, v in raw.items():
        if not isinstance(v, Mapping) or ("abs" in v) == ("rel" in v):
            raise CalibrationError(
                where, f"sigma.{pat}", "expected { abs = ... } or { rel = ... }, and a why", "one of abs, rel"
            )
        if not str(v.get("why", "")).strip():
            raise CalibrationError(
                where, f"sigma.{pat}", "a scatter needs its source", 'why = "Figure 3.8 read to ..."'
            )
        a = float(v["abs"]) if "abs" in v else None
        r = float(v["rel"]) if "rel" in v else None
        if (a is not None and not a > 0) or (r is not None and not r > 0):
            raise CalibrationError(where, f"sigma.{pat}", "the scatter must be > 0", "a positive number")
        out.append(Sigma(str(pat), a, r, str(v["why"])))
    return out


def sigma_for(sigmas: Sequence[Sigma], claim_id: str) -> Sigma | None:
    """The sigma of ``claim_id``: the one named exactly, else the first whose glob matches; None if none."""
    for s in sigmas:
        if s.pattern == claim_id:
            return s
    return next((s for s in sigmas if fnmatch.fnmatchcase(claim_id, s.pattern)), None)


# ----------------------------------------------------------------------------- the target spec
@dataclass
class TargetSpec:
    """A parsed targets file (module docstring)."""

    origin: str = "python"
    base: str = "thesis"
    fixed: dict[str, dict[str, Any]] = field(default_factory=dict)
    free: list[FreeParameter] = field(default_factory=list)
    basis: tuple[str, ...] = ("prediction",)
    claims: tuple[str, ...] = ()
    exclude: tuple[str, ...] = ()
    experiments: dict[str, dict[str, Any]] = field(default_factory=dict)
    holdout_experiments: dict[str, dict[str, Any]] = field(default_factory=dict)
    holdout_claims: tuple[str, ...] = ()
    metrics: list[MetricTarget] = field(default_factory=list)
    limits: list[Limit] = field(default_factory=list)
    weights: dict[str, float] = field(default_factory=dict)
    maxiter: int = 10
    popsize: int = 4
    seed: int = 1
    local: bool = True
    description: str = ""
    recalibrate_amplifier: bool = False
    loss: str = "squared"
    sigma: list[Sigma] = field(default_factory=list)
    stall: int = 0  # end the global stage after this many generations without a 0.1 % gain (0: never)

    @property
    def uses_claims(self) -> bool:
        """Whether the targets include published claims (else only metric targets)."""
        return bool(self.claims)


_CAL_KEYS = {
    "base",
    "basis",
    "claims",
    "exclude",
    "maxiter",
    "popsize",
    "seed",
    "local",
    "description",
    "weights",
    "recalibrate_amplifier",
    "loss",
    "stall",
}


def load_targets(path: str | Path) -> TargetSpec:
    """Read and check a targets file; one :class:`CalibrationError` names the file and key.

    ``path``: the targets file (TOML).
    """
    label = str(path)

    data = read_toml(path, label, "a targets TOML file (docs/calibration.md)", CalibrationError)
    known = {"calibration", "fixed", "free", "experiments", "holdout", "target", "limit", "sigma"}
    for k in data:
        if k not in known:
            raise CalibrationError(label, k, "unknown section", "sections: " + ", ".join(sorted(known)))
    cal = data.get("calibration", {})
    for k in cal:
        if k not in _CAL_KEYS:
            raise CalibrationError(label, f"calibration.{k}", "unknown key", "keys: " + ", ".join(sorted(_CAL_KEYS)))
    spec = TargetSpec(origin=label)
    spec.base = str(cal.get("base", "thesis"))
    spec.basis = tuple(cal.get("basis", ["prediction"]))
    spec.claims = tuple(cal.get("claims", []))
    spec.exclude = tuple(cal.get("exclude", []))
    spec.maxiter = int(cal.get("maxiter", 10))
    spec.popsize = int(cal.get("popsize", 4))
    spec.seed = int(cal.get("seed", 1))
    spec.local = bool(cal.get("local", True))
    spec.description = str(cal.get("description", ""))
    spec.recalibrate_amplifier = bool(cal.get("recalibrate_amplifier", False))
    spec.loss = str(cal.get("loss", "normalised"))  # a file's default: the continuous misfit
    if spec.loss not in LOSSES:
        raise CalibrationError(label, "calibration.loss", f"unknown loss {spec.loss!r}", "one of " + ", ".join(LOSSES))
    spec.weights = {str(k): float(v) for k, v in (cal.get("weights") or {}).items()}
    spec.sigma = parse_sigma(label, data.get("sigma") or {})
    spec.stall = int(cal.get("stall", 0))
    for key, raw in (data.get("fixed") or {}).items():
        if key not in SPECS:
            _si(f"{label} [fixed]", key, 0.0)
        if not isinstance(raw, Mapping) or "value" not in raw:
            raise CalibrationError(
                label, f"fixed.{key}", "expected { value = ..., why = ... }", "a value and its justification"
            )
        if not str(raw.get("why", "")).strip():
            raise CalibrationError(label, f"fixed.{key}", "a held deviation needs its justification", 'why = "..."')
        spec.fixed[key] = {"value": raw["value"], "why": str(raw["why"])}
    for key, raw in (data.get("free") or {}).items():
        if not isinstance(raw, Mapping) or "lo" not in raw or "hi" not in raw:
            raise CalibrationError(
                label, f"free.{key}", "expected { lo = ..., hi = ..., why = ... }", "bounds and a justification"
            )
        spec.free.append(
            _free(f"{label} [free]", key, raw["lo"], raw["hi"], str(raw.get("why", "")), bool(raw.get("log", False)))
        )
    spec.experiments = {str(k): dict(v) for k, v in (data.get("experiments") or {}).items()}
    ho = data.get("holdout") or {}
    spec.holdout_experiments = {str(k): dict(v) for k, v in (ho.get("experiments") or {}).items()}
    spec.holdout_claims = tuple(ho.get("claims", []))
    for i, t in enumerate(data.get("limit") or []):
        where = f"{label} [[limit]] #{i + 1}"
        try:
            ser = t["series"]
            spec.limits.append(
                Limit(
                    str(t.get("name", f"limit {i + 1}")),
                    str(t["experiment"]),
                    tuple([ser] if isinstance(ser, str) else ser),
                    float(t["max"]),
                    float(t.get("weight", 5.0)),
                )
            )
        except KeyError as exc:
            raise CalibrationError(
                where, str(exc.args[0]), "missing key", "experiment, series, max (weight, name)"
            ) from None
    for i, t in enumerate(data.get("target") or []):
        where = f"{label} [[target]] #{i + 1}"
        try:
            name = str(t.get("name", f"target {i + 1}"))
            metric = t["metric"]
            if metric not in METRICS:
                raise CalibrationError(where, "metric", f"unknown metric {metric!r}", "one of " + ", ".join(METRICS))
            col = str(t.get("column", "motor_speed_rad_s"))
            if col not in COLUMNS:
                raise CalibrationError(
                    where, "column", f"unknown column {col!r}", "a result column: " + ", ".join(COLUMNS)
                )
            unit = _metric_unit(metric, col)
            value = to_si(t["value"], unit) if isinstance(t["value"], str) else float(t["value"])
            tol_raw = t.get("tolerance", 0.1)
            relative = not isinstance(tol_raw, str)
            tol = float(tol_raw) if relative else to_si(tol_raw, unit)
            win = t.get("window")
            window = (to_si(win[0], "s"), to_si(win[1], "s")) if win else None
            spec.metrics.append(
                MetricTarget(
                    name,
                    str(t.get("scenario", "standard-step")),
                    dict(t.get("set", {})),
                    metric,
                    col,
                    value,
                    tol,
                    relative,
                    float(t.get("weight", 1.0)),
                    window,
                )
            )
        except KeyError as exc:
            raise CalibrationError(
                where, str(exc.args[0]), "missing key", "name, scenario, set, metric, column, value, tolerance"
            ) from None
        except UnitError as exc:
            raise CalibrationError(where, "value", str(exc), "a quantity in the metric's unit") from None
    return spec


def _metric_unit(metric: str, column: str) -> str:
    """The unit a target's value is written in: the registry's unit of the metric (% as a plain number)."""
    u = _REGISTRY[metric].unit_for(column)
    return "dimensionless" if u in ("", "%") else u
