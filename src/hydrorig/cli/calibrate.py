"""``hydrorig calibrate``: fit bounded uncertain parameters to published claims or measured metrics.

    hydrorig calibrate --targets TARGETS.toml [--free KEY[lo:hi] ...] --out SET.toml

The targets file names the base set, the claims (or measured metrics) to fit, held deviations
and free parameters with their justification (docs/calibration.md); ``--free`` adds or replaces
free parameters.  Prints the fitted values with their bounds and sensitivities, the misfit and
the claims agreement before and after (fitted and held-out), and writes the set.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Optional

import typer
from rich.table import Table

from ..io import atomic_write_text
from ..params import load as load_params
from .common import cli_command, console, progress, user_errors


@cli_command(
    {"out": "file", "report": "file", "leave_one_out": "file"},
    examples={"out": "calibrated.toml", "report": "summary.json", "leave_one_out": "loo.csv"},
    interrupted="the calibration stopped; {out} was not written; rerun the same command (a smaller --maxiter or "
    "--popsize runs shorter)",
)
def calibrate_cmd(
    targets: Path = typer.Option(..., "--targets", "-t", help="targets file (TOML, docs/calibration.md)"),
    free: Optional[list[str]] = typer.Option(
        None,
        "--free",
        help="KEY\\[lo:hi] free parameter, repeatable, e.g. "
        "'fluid.bulk_modulus\\[0.5 GPa:1.45 GPa]' (log scale: 'KEY\\[log:lo:hi]')",
    ),
    out: Optional[Path] = typer.Option(
        None,
        "--out",
        "-o",
        help="parameter-set TOML file to write (one file; an existing folder is refused); required unless --check",
    ),
    name: str = typer.Option("", help="\\[meta] name of the set (default: the file's stem)"),
    workers: int = typer.Option(0, "--workers", "-j", help="worker processes (0: the cores, at most 2)"),
    maxiter: Optional[int] = typer.Option(None, help="generations of the global stage (default: the targets file's)"),
    popsize: Optional[int] = typer.Option(None, help="population per free parameter (default: the targets file's)"),
    seed: Optional[int] = typer.Option(None, help="seed of the global stage"),
    no_local: bool = typer.Option(False, "--no-local", help="skip the local (least-squares) stage"),
    start: Optional[str] = typer.Option(None, help="start from this set's values of the free parameters"),
    report: Optional[Path] = typer.Option(
        None, "--report", help="also write a JSON summary to this file (one file; an existing folder is refused)"
    ),
    leave_one_out: Optional[Path] = typer.Option(
        None,
        "--leave-one-out",
        help="after the fit, refit once per experiment without its claims and write the table of their "
        "prediction scores to this CSV file (many fits: see --loo-maxiter)",
    ),
    loo_maxiter: Optional[int] = typer.Option(
        None, "--loo-maxiter", help="generations of each leave-one-out fit (default: as the full fit)"
    ),
    check: Optional[str] = typer.Option(
        None,
        "--check",
        help="no fit: the misfit and the diagnostics (bound flags, correlations, amplifier check) at this "
        "set's values of the free parameters",
    ),
) -> None:
    """Fit free parameters to targets (global then local stage, parallel evaluations); write the set."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..calibration import load_targets, parse_free

    with user_errors():
        spec = load_targets(targets)
        frees = list(spec.free)
        for f in free or []:
            fp = parse_free(f)
            old = next((x for x in frees if x.key == fp.key), None)
            frees = [x for x in frees if x.key != fp.key] + [
                fp if not old or fp.why else type(fp)(fp.key, fp.lo, fp.hi, old.why, fp.log)
            ]
        start_set = load_params(start) if start else None
        if check is not None:
            checked = load_params(check)
            _check(spec, frees, checked, workers, report)
            if leave_one_out is not None:  # the checked set is the full fit of the table (not refitted)
                _loo(spec, frees, None, leave_one_out, workers, loo_maxiter, popsize, seed, not no_local, None, checked)
            return
        if out is None:
            raise typer.BadParameter("--out SET.toml is required (unless --check SET)", param_hint="--out")
        res = _run(spec, frees, workers, maxiter, popsize, seed, not no_local, start_set)
        stem = name or out.stem
        header = ""
        if out.exists():
            # keep a hand-written comment block at the top of an existing set file
            lines = []
            for ln in out.read_text().splitlines():
                if not ln.startswith("#"):
                    break
                if ln.startswith(_WRITTEN):  # the lines the calibration writes: replaced, not kept
                    continue
                lines.append(ln)
            header = "\n".join(lines)

        atomic_write_text(
            out,
            res.to_toml(stem, spec.description or f"calibrated by hydrorig calibrate against {targets.name}", header),
        )
        load_params(str(out))  # the written set loads
    _print(res)
    console.print(f"wrote {out}")
    if report is not None:
        atomic_write_text(report, json.dumps(res.summary(), indent=2, default=str))
        console.print(f"wrote {report}")
    if leave_one_out is not None:
        _loo(spec, frees, res, leave_one_out, workers, loo_maxiter, popsize, seed, not no_local, start_set)


def _check(spec, frees, pset, workers, report) -> None:
    from ..calibration import check_set

    ev, d = check_set(spec, pset, frees, workers=workers or None)
    console.print(f"{pset.name}: misfit {ev.misfit:.4g} ({spec.loss}) of {Path(spec.origin).name}'s targets")
    _print_diagnostics(d)
    if report is not None:
        atomic_write_text(
            report,
            json.dumps(
                {
                    "set": pset.name,
                    "targets": spec.origin,
                    "loss": spec.loss,
                    "misfit": ev.misfit,
                    "diagnostics": d.as_dict(),
                },
                indent=2,
                default=str,
            ),
        )
        console.print(f"wrote {report}")


def _print_diagnostics(d) -> None:
    for fl in d.flags:
        console.print(("[bold red]bound flag[/]: " if fl.beyond else "at a bound: ") + fl.text)
    if not d.flags:
        console.print("no fitted parameter at a bound")
    for ka, kb, r, what in d.correlations.pairs:
        console.print(f"correlated (r = {r:+.2f}): {ka} and {kb} trade; identified: {what}")
    if d.correlations.undetermined:
        console.print("not determined by the targets: " + ", ".join(d.correlations.undetermined))
    if d.correlations.at_bound:
        console.print("left out of the correlations (held by a bound): " + ", ".join(d.correlations.at_bound))
    for c in d.amplifier:
        console.print(
            f"amplifier check, {c.name}: {c.value} against {c.against}: {'holds' if c.holds else 'FAILS'}; {c.text}"
        )


def _loo(spec, frees, full, path, workers, maxiter, popsize, seed, local, start, full_set=None) -> None:
    from ..calibration.loo import leave_one_out, write_loo_csv

    with progress() as bar:
        task = {"id": None}

        def on_stage(name, total):
            if name.startswith("without"):
                console.print(f"leave one out: {name}")
            if task["id"] is not None:
                bar.update(task["id"], completed=bar.tasks[task["id"]].total)
            task["id"] = bar.add_task(name, total=max(total, 1))

        def on_eval(n, best):
            if task["id"] is not None:
                bar.update(task["id"], advance=n)

        _, rows = leave_one_out(
            spec,
            frees,
            full=full,
            full_set=full_set,
            workers=workers or None,
            maxiter=maxiter,
            popsize=popsize,
            seed=seed,
            local=local,
            start=start,
            progress=on_eval,
            on_stage=on_stage,
        )
    t = Table(title="leave one experiment out: its claims predicted (fit without them) and fitted ('yes' / judged)")
    for c in ("experiment", "predicted", "misfit", "fitted", "misfit", "moved most"):
        t.add_column(c)
    for r in rows:
        t.add_row(
            r.experiment,
            f"{r.predicted[0]}/{r.predicted[1]}",
            f"{r.predicted_misfit:.4g}",
            f"{r.fitted[0]}/{r.fitted[1]}",
            f"{r.fitted_misfit:.4g}",
            "; ".join(f"{k} {a} -> {b}" for k, a, b, _ in r.moved),
        )
    console.print(t)
    write_loo_csv(path, rows)
    console.print(f"wrote {path}")


#: the comment lines a calibration writes above ``[meta]`` (replaced when the file is rewritten)
_WRITTEN = (
    "# calibrated with hydrorig calibrate",
    "# misfit",
    "# held out",
    "# bound:",
    "# correlated",
    "# not determined",
    "# amplifier check",
)


def _run(spec, frees, workers, maxiter, popsize, seed, local, start):
    from ..calibration import calibrate

    with progress() as bar:
        task = {"id": None}

        def on_stage(name, total):
            if task["id"] is not None:
                bar.update(task["id"], completed=bar.tasks[task["id"]].total)
            task["id"] = bar.add_task(name, total=total)

        t0 = time.perf_counter()
        count = {"n": 0}

        def on_eval(n, best):
            count["n"] += n
            rate = count["n"] / max(time.perf_counter() - t0, 1e-9)
            if task["id"] is not None:
                bar.update(
                    task["id"],
                    advance=n,
                    description=f"{bar.tasks[task['id']].description.split(' [')[0]} [best {best:.4g}, {rate:.2f} eval/s]",
                )

        return calibrate(
            spec,
            frees,
            workers=workers or None,
            maxiter=maxiter,
            popsize=popsize,
            seed=seed,
            local=local,
            start=start,
            progress=on_eval,
            on_stage=on_stage,
        )


def _history_text(history, n: int = 8) -> str:
    """The best misfit at ``n`` points of the calibration (evaluations: misfit)."""
    idx = sorted({int(round(k * (len(history) - 1) / max(n - 1, 1))) for k in range(n)})
    return ", ".join(f"{history[i][0]}: {history[i][2]:.4g}" for i in idx)


def _print(res) -> None:
    t = Table(title="calibrated parameters")
    for c in ("key", "base", "fitted", "bound", "misfit at -/+10 % of range", "moves most"):
        t.add_column(c)
    sens = {s.key: s for s in res.sensitivities}
    p = res.problem
    for f in p.free:
        s = sens.get(f.key)
        t.add_row(
            f.key,
            p.base.display(f.key),
            res.pset.display(f.key),
            f.bounds_text,
            f"{s.misfit_minus:.4g} / {s.misfit_plus:.4g}" if s else "-",
            ", ".join(k for k, _ in (s.top if s else [])[:3]),
        )
    console.print(t)
    console.print(
        f"misfit at the fit: {res.after.misfit:.4g} (a minimum along a parameter when both neighbours are higher)"
    )
    b, a, lit = res.before, res.after, res.literal or res.before
    m = Table(title="misfit and claims agreement ('yes' / judged)")
    for c in ("", f"{p.spec.base} (literal)", "start", "after"):
        m.add_column(c)
    m.add_row("misfit (fitted targets)", f"{lit.misfit:.4g}", f"{b.misfit:.4g}", f"{a.misfit:.4g}")
    for basis in ("prediction", "derived", None):
        rows = [e.n_yes(basis) for e in (lit, b, a)]
        if any(n for _, n in rows):
            m.add_row(f"fitted claims, {basis or 'all'}", *(f"{y}/{n}" for y, n in rows))
    if res.holdout_after is not None:
        hl = res.holdout_literal or res.holdout_before
        for basis in ("prediction", None):
            rows = [e.n_yes(basis) for e in (hl, res.holdout_before, res.holdout_after)]
            if any(n for _, n in rows):
                m.add_row(f"held-out claims, {basis or 'all'}", *(f"{y}/{n}" for y, n in rows))
    console.print(m)
    console.print(
        f"{res.evaluations} evaluations in {res.seconds:.0f} s; stages: "
        + ", ".join(f"{s['stage']} {s['misfit']:.4g}" for s in res.stages)
    )
    if res.history:
        console.print("misfit history (best so far): " + _history_text(res.history))
    console.print(f"{res.rate:.2f} evaluations per second")
    if res.diagnostics is not None:
        _print_diagnostics(res.diagnostics)
    worst = sorted(a.terms, key=lambda x: -x.weight * x.residual**2)[:8]
    if worst:
        console.print(
            "largest remaining residuals: "
            + ", ".join(f"{x.name} {x.residual:.2f} ({x.verdict or 'metric'})" for x in worst)
        )
