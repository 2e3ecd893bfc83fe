"""``hydrorig simulate``: run one scenario and write its data and plot."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ..engine import simulate
from ..scenarios import load_scenario
from .common import SET_HELP, cli_command, console, parse_formats, parse_sets, user_errors

FORMATS = ("csv", "parquet", "mat")


@cli_command({"out": "dir"}, interrupted="stopped; its partial output in {out} was removed; rerun the same command")
def simulate_cmd(
    scenario: str = typer.Argument(..., help="shipped scenario name (see `hydrorig scenarios`) or a TOML file"),
    out: Path = typer.Option(
        Path("out"),
        "--out",
        "-o",
        help="folder to write the data and plot into (several files; created if missing; an existing file is refused)",
    ),
    set_: Optional[list[str]] = typer.Option(None, "--set", help=SET_HELP),
    params: Optional[str] = typer.Option(
        None,
        "--params",
        help="parameter set name or TOML file (replaces the scenario's; "
        "the shipped scenarios use thesis-calibrated; --params thesis for Appendix C literally)",
    ),
    plot: bool = typer.Option(True, help="write a PNG plot"),
    format_: str = typer.Option(
        "csv,parquet",
        "--format",
        "-f",
        help="data files to write, comma-separated: csv, parquet, mat (MATLAB: one variable per "
        "column, a units struct, a columns cell array)",
    ),
    parquet: bool = typer.Option(True, hidden=True, help="--no-parquet: leave Parquet out of --format"),
) -> None:
    """Run one scenario; write <name>.csv, <name>.parquet (and <name>.mat with --format ...,mat) and <name>.png to OUT."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..analysis import step_metrics

    formats = parse_formats("--format", format_, FORMATS)
    if not parquet and "parquet" in formats:
        formats.remove("parquet")
    with user_errors():
        sc = load_scenario(scenario, parse_sets(set_), params=params)
        # the files and the plot need no energy account: a loop without it compiles faster (the
        # first run of a fresh install) and runs faster; the API's simulate() keeps it by default
        r = simulate(sc, energy=False)
    out.mkdir(parents=True, exist_ok=True)
    stem = sc.name
    writers = {"csv": r.write_csv, "parquet": r.write_parquet, "mat": r.write_mat}
    for f in formats:
        writers[f](out / f"{stem}.{f}")
    if plot:
        r.plot(out / f"{stem}.png")
    written = [f".{f}" for f in formats] + ([".png"] if plot else [])
    console.print(f"parameter set: [bold]{sc.params.name}[/]")
    if written:
        console.print(f"wrote {out / stem}{written[0]}" + "".join(f", {w}" for w in written[1:]))
    ts = sc.command_times
    # the summary line needs a step: a profile may hold its first value (the dashboard exports such files)
    if (
        len(ts) > 1
        and sc.circuit == "full"
        and sc.command_kind == "speed"
        and sc.command_values[1] != sc.command_values[0]
    ):
        m = step_metrics(r.t, r["motor_speed_rad_s"], ts[1], final=sc.command_values[1], initial=sc.command_values[0])
        console.print(
            f"motor speed ({sc.params.name}): rise time {m.rise_time * 1e3:.1f} ms, "
            f"overshoot {m.percent_overshoot:.1f} %, final {r['motor_speed_rad_s'][-1]:.2f} rad/s"
        )
