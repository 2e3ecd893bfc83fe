"""``hydrorig export fmu``: the circuit and its controllers as an FMI 2.0 co-simulation FMU."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from .common import cli_command, console, err_console, parse_sets, user_errors

app = typer.Typer(help="Export the model for other tools.", no_args_is_help=True)


@app.command("fmu")
@cli_command(
    {"out": "file"},
    examples={"out": "standard.fmu"},
    interrupted="stopped; {out} was not written; rerun the same command",
)
def fmu_cmd(
    out: Path = typer.Option(
        ..., "--out", "-o", help="the FMU file to write (FILE.fmu; one file; an existing folder is refused)"
    ),
    circuit: Optional[str] = typer.Option(
        None,
        "--circuit",
        help="circuit (default: the scenario's, 'full'); the FMU is made of the full circuits: full, full-accumulator",
    ),
    params: Optional[str] = typer.Option(
        None, "--params", help="parameter set name or TOML file (default: the scenario's, thesis-calibrated)"
    ),
    set_: Optional[list[str]] = typer.Option(
        None, "--set", help='override a key, units allowed: --set fluid.bulk_modulus="1.2 GPa"'
    ),
    controllers: str = typer.Option(
        "thesis",
        "--controllers",
        help="thesis: the 1 kHz controllers inside (input: the "
        "motor speed command); none: the actuators are the inputs (drive and valve "
        "commands, prime mover speed, backpressure)",
    ),
    scenario: str = typer.Option("standard-step", "--scenario", help="scenario whose options the FMU takes"),
    source_only: bool = typer.Option(False, "--source-only", help="write the C sources only, no binary"),
) -> None:
    """Write an FMI 2.0 co-simulation FMU (C sources and, built here with cc, a binary for this platform)."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..fmu import ExportError, export_fmu
    from ..fmu.export import platform_folder

    if controllers not in ("thesis", "none"):
        raise typer.BadParameter(f"--controllers {controllers!r}: allowed is thesis or none")
    with user_errors():
        try:
            path = export_fmu(
                scenario,
                out,
                circuit=circuit,
                params=params,
                overrides=parse_sets(set_),
                controllers=controllers,
                compile=not source_only,
            )
        except ExportError as exc:
            err_console.print(f"[bold red]error:[/] {exc}", soft_wrap=True)
            raise typer.Exit(2) from None
    what = "sources only" if source_only else f"sources and a {platform_folder()} binary"
    console.print(f"wrote {path} (FMI 2.0 co-simulation, controllers {controllers}, {what})")
