"""``hydrorig sweep``: run a sweep file on local cores or a Dask cluster, resumable."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Optional

import typer
from rich.markup import escape

from ..params import ParameterError
from .common import cli_command, console, err_console, one_line_warnings


@contextmanager
def user_errors() -> Iterator[None]:
    """One red line and exit status 2 for a bad sweep (file, key, what is allowed).

    Like :func:`hydrorig.cli.common.user_errors`, with the message escaped: sweep messages
    name TOML tables such as ``[base]``, which rich would otherwise take for markup.
    """
    try:
        with one_line_warnings():
            yield
    except ParameterError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}")
        raise typer.Exit(2) from None


def _nothing_finished(out: Path) -> bool:
    """A failed sweep leaves nothing behind unless it finished runs (kept to resume)."""
    return not any((out / "runs").glob("part-*.parquet"))


@cli_command({"out": "dir"}, cleanup=_nothing_finished)
def sweep_cmd(
    spec: Optional[str] = typer.Argument(None, help="sweep TOML file or a shipped sweep (see --list)"),
    out: Optional[Path] = typer.Option(
        None,
        "--out",
        "-o",
        help="result folder (several files; created if missing, an existing file is refused); rerun into it to resume",
    ),
    workers: Optional[int] = typer.Option(
        None, "--workers", "-w", help="local worker processes (default: all cores; 0: this process)"
    ),
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", help="Dask scheduler address, e.g. tcp://127.0.0.1:8786"
    ),
    params: Optional[str] = typer.Option(
        None,
        "--params",
        help="parameter set name or TOML file (replaces the sweep's; "
        "the shipped sweeps and scenarios use thesis-calibrated, thesis is Appendix C literally)",
    ),
    batch: Optional[int] = typer.Option(None, "--batch", help="runs per task (default: automatic)"),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="redo runs recorded as failed"),
    keep_series: Optional[bool] = typer.Option(
        None, "--keep-series/--no-keep-series", help="keep each run's time series in OUT/series/"
    ),
    series_format: Optional[str] = typer.Option(
        None,
        "--series-format",
        help="files of the kept series, comma-separated: parquet (default), csv, "
        "mat (MATLAB: one variable per column, a units struct)",
    ),
    dry_run: bool = typer.Option(
        False,
        "--dry-run",
        help="validate the file and every run (each key's range, the "
        "relations between keys: the errors the real run would record), list the runs, run nothing",
    ),
    list_: bool = typer.Option(False, "--list", help="list the shipped sweep files"),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="no progress bar"),
    force: bool = typer.Option(
        False, "--force", help="run into a folder that holds another sweep's results (its results.parquet is replaced)"
    ),
) -> None:
    """Run the sweep SPEC into OUT: one row per run in OUT/results.parquet (inputs, metrics,
    status, error). Finished runs are kept as they finish (OUT/runs/); rerunning the same
    command after an interruption skips them."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..sweep import execute_sweep, load_sweep, shipped_sweeps
    from ..sweep.keys import check_runs
    from ..sweep.store import recorded_sweep

    if list_:
        for name in shipped_sweeps():
            with user_errors():
                sp = load_sweep(name)
            console.print(f"[bold]{name}[/] ({sp.n_runs} runs): {sp.description}")
        return
    if spec is None:
        raise typer.BadParameter("give a sweep file (or --list)", param_hint="SPEC")
    if params is not None and Path(params).exists():
        params = str(Path(params).resolve())
    with user_errors():
        sp = load_sweep(spec, params=params)
    if dry_run:
        runs = sp.runs()
        console.print(
            f"sweep [bold]{sp.name}[/]: {len(runs)} runs of scenario {sp.base.name!r} "
            f"(parameter set {sp.base.params.name!r}); metrics: {', '.join(m.name for m in sp.metrics)}"
        )
        for r in runs[:10]:
            console.print(f"  {r.index:5d} {r.run_id}  " + ", ".join(f"{k} = {v}" for k, v in r.written.items()))
        if len(runs) > 10:
            console.print(f"  ... and {len(runs) - 10} more")

        with user_errors():
            bad = check_runs(sp)
        for r, text in bad[:10]:
            err_console.print(f"  [red]invalid[/] run {r.index} {r.run_id}: {escape(text)}", soft_wrap=True)
        if len(bad) > 10:
            err_console.print(f"  ... and {len(bad) - 10} more invalid runs")
        if bad:
            err_console.print(
                f"[bold red]error:[/] {len(bad)} of {len(runs)} runs are invalid (the real run records "
                f"them as failed); first: {escape(bad[0][1])}",
                soft_wrap=True,
            )
            raise typer.Exit(2)
        return
    if out is None:
        raise typer.BadParameter("give the result folder", param_hint="--out")

    other = recorded_sweep(out)
    if other is not None and other != sp.name and not force:
        err_console.print(
            f"[bold red]error:[/] --out {escape(str(out))}: holds the results of sweep {escape(repr(other))}, "
            f"not {escape(repr(sp.name))}; give another folder, or --force to replace its results.parquet",
            soft_wrap=True,
        )
        raise typer.Exit(2)
    try:
        with user_errors():
            res = execute_sweep(
                sp,
                out,
                workers,
                scheduler,
                batch=batch,
                retry_failed=retry_failed,
                keep_series=keep_series,
                series_format=series_format,
                progress=not quiet,
            )
    except KeyboardInterrupt:
        err_console.print(
            f"[yellow]interrupted[/]: finished runs are saved in {out / 'runs'}; rerun the same command to resume"
        )
        raise typer.Exit(130) from None
    s = res.stats
    console.print(
        f"sweep [bold]{s.name}[/] (parameter set [bold]{sp.base.params.name}[/]): {s.total} runs: {s.new} run now, {s.reused} already done; "
        f"{s.ok} ok, [red]{s.failed} failed[/]"
    )
    if s.new:
        console.print(
            f"  {s.wall_s:.1f} s wall ({s.startup_s:.1f} s starting {s.workers} {s.backend} "
            f"worker{'s' if s.workers != 1 else ''}, then {s.throughput:.1f} runs/s; "
            f"{s.batches} batches of up to {s.batch_size})"
            + (f"; {s.worker_restarts} worker restarts" if s.worker_restarts else "")
        )

    for e in s.errors[:5]:
        console.print(f"  [red]failed[/] {escape(e)}")
    if len(s.errors) > 5:
        console.print(f"  ... {s.failed - 5} more failed runs: see the error column")
    console.print(f"results: {Path(out) / 'results.parquet'}")
    if s.failed:
        console.print(
            f"[red]{s.failed} run{'s' if s.failed != 1 else ''} failed[/] (the error column says why; "
            "--retry-failed redoes them)"
        )
        raise typer.Exit(1)
