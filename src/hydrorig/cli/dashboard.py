"""``hydrorig dashboard``: the virtual rig as a local web page."""

from __future__ import annotations

from typing import Optional

import typer

from ..params import load as load_params
from .common import console, err_console, user_errors


def dashboard_cmd(
    port: int = typer.Option(5006, "--port", help="port on 127.0.0.1"),
    params: Optional[str] = typer.Option(
        None, "--params", help="parameter set name or TOML file to start with (default: thesis-calibrated)"
    ),
    no_browser: bool = typer.Option(False, "--no-browser", help="do not open the page in the web browser"),
) -> None:
    """Serve a live virtual rig on http://127.0.0.1:PORT/ : change a field, see the run (Ctrl+C stops it)."""
    # the command's subsystem is imported when the command runs: the CLI's start (hydrorig --help) stays fast
    from ..dashboard import serve

    if params is not None:
        with user_errors():
            load_params(params)
    if not 0 < port < 65536:
        raise typer.BadParameter(f"--port {port}: allowed is 1-65535")
    try:
        from ..dashboard import app  # noqa: F401  (the web library)
    except ImportError as exc:
        err_console.print(
            f"[bold red]error:[/] the dashboard needs Panel and Bokeh ({exc}); "
            'install them with: pip install "hydrorig[dashboard]"'
        )
        raise typer.Exit(2) from None

    console.print(f"parameter set: [bold]{params or 'thesis-calibrated'}[/]")
    serve(port=port, params=params, open_browser=not no_browser)
