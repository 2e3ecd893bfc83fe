"""``hydrorig experiment``: the thesis's test procedures, one by name."""

from __future__ import annotations

from pathlib import Path

import typer
from rich.table import Table

from ..params import load as load_params
from .common import check_output, cli_command, console, progress, user_errors

app = typer.Typer(help="The thesis's test campaign, one experiment at a time (Chapters 3-5).", no_args_is_help=True)


@app.command("list")
def list_cmd() -> None:
    """List the shipped experiments (name, thesis reference, title)."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..experiments import load_experiment, shipped_experiments

    t = Table(title="experiments (hydrorig experiment run NAME --out DIR)")
    t.add_column("name", no_wrap=True)
    t.add_column("thesis")
    t.add_column("title")
    with user_errors():
        for n in shipped_experiments():
            e = load_experiment(n)
            t.add_row(n, e.thesis, e.title)
    console.print(t)


def _summary(o) -> Table:
    t = Table(title=f"{o.name} ({o.params}): {o.runs} runs in {o.elapsed_s:.2f} s")
    t.add_column("quantity")
    t.add_column("unit")
    t.add_column("values over the operating points")
    for name, s in o.series.items():
        if s.y.size == 0 or name.endswith(":limit_cycle") and not s.y.any():
            continue
        vals = ", ".join("-" if v != v else f"{v:.4g}" + ("*" if lc else "") for v, lc in zip(s.y, s.lc))
        t.add_row(name, s.unit, vals)
    for k, v in o.scalars.items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            t.add_row(k, "", f"{v:.5g}")
    return t


@cli_command(
    {"out": "dir"},
    interrupted="stopped; its partial output in {out} was removed; rerun the same command "
    "(--quick for the shortened version)",
)
def run_cmd(
    name: str = typer.Argument(
        ..., help="shipped experiment (see `hydrorig experiment list`) or an experiment TOML file"
    ),
    params: str = typer.Option(
        "thesis-calibrated",
        "--params",
        help="parameter set name or TOML file (thesis: Appendix C literally, which limit-cycles "
        "after the Chapter 5 step)",
    ),
    out: Path = typer.Option(
        Path("out/experiments"),
        "--out",
        "-o",
        help="folder to write into: a subfolder NAME with several files "
        "(created if missing; an existing file is refused)",
    ),
    quick: bool = typer.Option(False, "--quick", help="the file's shortened [quick] version"),
    data: str = typer.Option(
        "parquet",
        "--data",
        help="time series of every run: parquet, csv, mat (MATLAB), several comma-separated (csv,mat) or none",
    ),
    figures: bool = typer.Option(True, help="write the PNG figures"),
) -> None:
    """Run one experiment: metrics.csv, thesis-style figures and every run's time series in OUT/NAME."""
    from ..experiments import load_experiment, plan_steps, run_experiment
    from ..experiments.runner import data_formats

    try:
        data_formats(data)
    except ValueError:
        raise typer.BadParameter(
            f"--data {data!r}: allowed parquet, csv, mat, a comma-separated list of them, or none"
        ) from None
    with user_errors():
        exp = load_experiment(name)
        pset = load_params(params)
        dest = out / exp.name
        check_output(dest, "dir", "--out")
        with progress() as bar:
            task = bar.add_task(f"{exp.name} ({pset.name})", total=plan_steps(exp, quick))
            o = run_experiment(
                exp, pset, dest, quick=quick, data=data, figures=figures, advance=lambda n: bar.advance(task, n)
            )
    console.print(f"parameter set: [bold]{o.params}[/]")
    console.print(_summary(o))
    for n in o.notes:
        console.print(f"[dim]- {n}[/]")
    if o.failed_runs:
        console.print(f"[yellow]{o.failed_runs} run(s) left the physical domain; first: {o.errors[0][:200]}[/]")
    console.print(
        f"wrote {dest / 'metrics.csv'}, {len(o.figures)} figure(s)"
        + (f", {len(o.data_files)} time series" if o.data_files else "")
        + "  (* = limit cycle)"
    )


app.command("run")(run_cmd)
