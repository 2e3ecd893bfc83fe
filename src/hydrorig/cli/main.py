"""Entry point of the ``hydrorig`` command."""

from __future__ import annotations

import typer

from ..citations import CITATIONS
from ..scenarios import load_scenario, shipped_scenarios
from . import experiment as experiment_cli
from . import export as export_cli
from . import identify as identify_cli
from . import params as params_cli
from . import study as study_cli
from . import tune as tune_cli
from .analyze import analyze_cmd
from .calibrate import calibrate_cmd
from .common import console
from .dashboard import dashboard_cmd
from .reproduce import reproduce_cmd
from .simulate import simulate_cmd
from .standard import standard_cmd
from .sweep import sweep_cmd

app = typer.Typer(
    help="hydrorig: a virtual test rig for the thesis's pump-controlled hydraulic drive.",
    no_args_is_help=True,
    add_completion=False,
)
app.command("simulate")(simulate_cmd)
app.command("standard-test")(standard_cmd)
app.add_typer(params_cli.app, name="params")
app.command("sweep")(sweep_cmd)
app.add_typer(tune_cli.app, name="tune")
app.add_typer(identify_cli.app, name="identify")
app.command("calibrate")(calibrate_cmd)
app.add_typer(experiment_cli.app, name="experiment")
app.add_typer(export_cli.app, name="export")
app.add_typer(study_cli.app, name="study")
app.command("reproduce")(reproduce_cmd)
app.command("analyze")(analyze_cmd)
app.command("dashboard")(dashboard_cmd)


@app.command("scenarios")
def scenarios_cmd() -> None:
    """List the shipped scenarios."""
    for name in shipped_scenarios():
        console.print(f"[bold]{name}[/]: {load_scenario(name).description}")


@app.command("citations")
def citations_cmd() -> None:
    """The sources hydrorig implements."""
    for c in CITATIONS:
        console.print(f"- {c}")


if __name__ == "__main__":
    app()
