"""``hydrorig params``: list and show parameter sets with units and sources."""

from __future__ import annotations

from typing import Optional

import typer
from rich.table import Table

from ..params import SPECS, load, shipped_sets
from .common import console, parse_sets, user_errors

app = typer.Typer(help="Parameter sets: list, show.", no_args_is_help=True)


@app.command("list")
def list_cmd() -> None:
    """The shipped parameter sets."""
    for name in shipped_sets():
        console.print(f"[bold]{name}[/]: {load(name).description}")


@app.command("show")
def show_cmd(
    name: str = typer.Argument("thesis", help="set name or TOML file"),
    set_: Optional[list[str]] = typer.Option(None, "--set", help="override values before showing"),
) -> None:
    """Print every value of a set with its unit, symbol and source."""
    with user_errors():
        p = load(name, parse_sets(set_))
    t = Table(title=f"parameter set {p.name} ({p.origin})", show_lines=False)
    for col in ("key", "symbol", "value", "source"):
        t.add_column(col, overflow="fold")
    for key in SPECS:
        t.add_row(key, SPECS[key].symbol, p.display(key), p.sources.get(key, ""))
    console.print(t)
