"""Shared CLI helpers: --set parsing, error reporting, progress bars."""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Iterator

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

console = Console(stderr=False)
err_console = Console(stderr=True)


#: what ``--set`` accepts, for the options' help
SET_HELP = ('override a key, units allowed: --set load.backpressure="6.9 MPa"; a list comma-separated: '
            '--set command.values="40 rad/s,100 rad/s" (or a TOML list); booleans true/false, yes/no, on/off; '
            'a bare number is SI (docs/keys.md)')


def parse_sets(items: list[str] | None) -> dict[str, str]:
    """``["load.backpressure=6.9 MPa", ...]`` -> dict; values stay strings (units allowed; a list
    comma-separated or as a TOML list, read by the key's converter)."""
    out: dict[str, str] = {}
    for item in items or []:
        if "=" not in item:
            raise typer.BadParameter(f"--set {item!r}: expected KEY=VALUE, e.g. load.backpressure=\"6.9 MPa\"")
        k, v = item.split("=", 1)
        out[k.strip()] = v.strip().strip('"').strip("'")
    return out


def parse_formats(option: str, text: str, allowed: tuple[str, ...], none: bool = False) -> list[str]:
    """``"csv,mat"`` -> ``["csv", "mat"]`` (order kept, duplicates dropped); each one of
    ``allowed``.  With ``none``, ``"none"`` gives ``[]``."""
    items = [s.strip().lower() for s in str(text).split(",") if s.strip()]
    if none and items == ["none"]:
        return []
    bad = [s for s in items if s not in allowed]
    if bad or not items:
        raise typer.BadParameter(f"{option} {text!r}: allowed is a comma-separated list of "
                                 + ", ".join(allowed) + (" (or none)" if none else ""))
    return list(dict.fromkeys(items))


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Show hydrorig's input warnings (a bare number read as SI) as one yellow line each."""
    import warnings

    from ..schema import BareNumberWarning

    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, BareNumberWarning):
                err_console.print(f"[yellow]warning:[/] {escape(str(message))}", soft_wrap=True)
            else:
                shown(message, category, filename, lineno, file, line)

        warnings.showwarning = show
        yield


@contextmanager
def user_errors() -> Iterator[None]:
    """Turn hydrorig's input errors into one clear line and exit code 2 (and its input warnings
    into one line each)."""
    from ..engine import SimulationError
    from ..params import ParameterError

    try:
        with one_line_warnings():
            yield
    except ParameterError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
        raise typer.Exit(2)
    except SimulationError as exc:
        err_console.print(f"[bold red]simulation error:[/] {escape(str(exc))}", soft_wrap=True)
        raise typer.Exit(3)


def progress() -> Progress:
    return Progress(TextColumn("[progress.description]{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TimeRemainingColumn(), console=err_console, transient=not sys.stderr.isatty())
