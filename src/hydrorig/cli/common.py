"""Shared CLI helpers: --set parsing, error reporting, output paths, Ctrl-C, progress bars."""

from __future__ import annotations

import functools
import inspect
import os
import shutil
import sys
import warnings
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import typer
from rich.console import Console
from rich.markup import escape
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

from ..engine import SimulationError
from ..io.atomic import remove_stale_temps
from ..params import ParameterError
from ..schema import BareNumberWarning, parse_assignments

console = Console(stderr=False)
err_console = Console(stderr=True)


#: what ``--set`` accepts, for the options' help
SET_HELP = (
    'override a key, units allowed: --set load.backpressure="6.9 MPa"; a list comma-separated: '
    '--set command.values="40 rad/s,100 rad/s" (or a TOML list); booleans true/false, yes/no, on/off; '
    "a bare number is SI (docs/keys.md)"
)


def parse_sets(items: list[str] | None) -> dict[str, str]:
    """``["load.backpressure=6.9 MPa", ...]`` -> dict; values stay strings (units allowed; a list
    comma-separated or as a TOML list, read by the key's converter)."""
    try:
        return parse_assignments(items)
    except ValueError as exc:
        raise typer.BadParameter(str(exc)) from None


def parse_formats(option: str, text: str, allowed: tuple[str, ...], none: bool = False) -> list[str]:
    """``"csv,mat"`` -> ``["csv", "mat"]`` (order kept, duplicates dropped); each one of
    ``allowed``.  With ``none``, ``"none"`` gives ``[]``."""
    items = [s.strip().lower() for s in str(text).split(",") if s.strip()]
    if none and items == ["none"]:
        return []
    bad = [s for s in items if s not in allowed]
    if bad or not items:
        raise typer.BadParameter(
            f"{option} {text!r}: allowed is a comma-separated list of "
            + ", ".join(allowed)
            + (" (or none)" if none else "")
        )
    return list(dict.fromkeys(items))


@contextmanager
def one_line_warnings() -> Iterator[None]:
    """Show hydrorig's input warnings (a bare number read as SI) as one yellow line each."""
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
    try:
        with one_line_warnings():
            yield
    except ParameterError as exc:
        err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
        raise typer.Exit(2) from None
    except SimulationError as exc:
        err_console.print(f"[bold red]simulation error:[/] {escape(str(exc))}", soft_wrap=True)
        raise typer.Exit(3) from None


def progress() -> Progress:
    return Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TimeRemainingColumn(),
        console=err_console,
        transient=not sys.stderr.isatty(),
    )


# --------------------------------------------------------------------------- output paths
#: the two kinds of output path: a folder (a command that writes several files) or a file
OUTPUT_KINDS = ("dir", "file")


class OutputError(Exception):
    """An output path the command cannot write (one line, naming the path); exit status 2."""


def _first_existing(p: Path) -> Path:
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_output(path: Path, kind: str, option: str = "--out", example: str = "") -> None:
    """Refuse an output path of the wrong kind or in a place that cannot be written, before
    anything runs or is created: ``kind`` is ``"dir"`` (a folder, new or existing, that the
    command writes several files into) or ``"file"`` (the one file it writes).  Raises
    :class:`OutputError` naming the path."""
    if kind not in OUTPUT_KINDS:
        raise ValueError(f"output kind {kind!r}; allowed: {', '.join(OUTPUT_KINDS)}")
    path = Path(path)
    if kind == "dir" and path.exists() and not path.is_dir():
        raise OutputError(
            f"{option} {path}: is a file; this command writes several files into a folder: "
            "give a folder (new or existing)"
        )
    if kind == "file" and path.is_dir():
        hint = f" (e.g. {path / example})" if example else ""
        raise OutputError(f"{option} {path}: is a folder; this command writes one file: give a file name{hint}")
    if kind == "file" and path.exists() and not path.is_file():
        raise OutputError(f"{option} {path}: is not a regular file; give a file name")
    folder = path if kind == "dir" else path.parent
    anc = _first_existing(folder)
    if not anc.is_dir():
        raise OutputError(f"{option} {path}: cannot be created: {anc} is a file, not a folder")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: cannot write there: {anc} is not writable (permission denied)")


@dataclass
class _Target:
    """An output path of a command, and what was there before it ran (to undo a failed run)."""

    path: Path
    kind: str
    option: str
    existed: bool = False
    before: set[str] = field(default_factory=set)
    created: list[Path] = field(default_factory=list)  # folders above (and, for "dir", the folder) made by the run

    def snapshot(self) -> None:
        folder = self.path if self.kind == "dir" else self.path.parent
        p, missing = folder, []
        while not p.exists() and p != p.parent:
            missing.append(p)
            p = p.parent
        self.created = missing[::-1]
        self.existed = self.path.exists()
        if self.kind == "dir" and self.existed:
            remove_stale_temps(self.path, recursive=True)
            self.before = set(os.listdir(self.path))
        elif self.kind == "file" and folder.is_dir():
            remove_stale_temps(folder, target=self.path.name)
            self.before = set(os.listdir(folder))

    def undo(self) -> None:
        """Remove what the failed run left: a folder it created, the entries it added to an
        existing folder, a file it wrote; files that were there before stay."""

        def rm(p: Path) -> None:
            try:
                if p.is_dir() and not p.is_symlink():
                    shutil.rmtree(p, ignore_errors=True)
                elif p.exists() or p.is_symlink():
                    p.unlink()
            except OSError:
                pass

        if self.kind == "dir":
            if self.created:
                rm(self.created[0])
                return
            if self.path.is_dir():
                for name in set(os.listdir(self.path)) - self.before:
                    rm(self.path / name)
                remove_stale_temps(self.path, recursive=True)
            return
        folder = self.path.parent
        if folder.is_dir() and not self.created:
            name = self.path.name
            for entry in set(os.listdir(folder)) - self.before:
                if entry == name or _temp_of(entry, name):
                    rm(folder / entry)
        elif self.created:
            rm(self.path)
            for d in reversed(self.created):  # the folders made for it, if nothing else is in them
                try:
                    for entry in os.listdir(d):
                        if _temp_of(entry, self.path.name):
                            rm(d / entry)
                    d.rmdir()
                except OSError:
                    break


def _temp_of(entry: str, name: str) -> bool:
    """A temporary file of a writer of ``name`` (``.NAME.*.tmp``, or ``NAME.*.tmp``)."""
    return entry.endswith(".tmp") and (entry.startswith(f".{name}.") or entry.startswith(f"{name}."))


def _under(filename: Any, targets: Iterable[_Target]) -> bool:
    if filename is None:
        return False
    f = Path(os.fsdecode(filename)).absolute()
    for t in targets:
        p = t.path.absolute()
        if f == p or p in f.parents or (t.kind == "file" and f.parent == p.parent):
            return True
    return False


def _os_error_text(exc: OSError, targets: list[_Target]) -> str:
    why = exc.strerror or str(exc)
    if exc.filename is not None:
        name = os.fsdecode(exc.filename)
        return f"cannot write {name}: {why}" if _under(exc.filename, targets) else f"{name}: {why}"
    if targets:
        return f"cannot write {', '.join(str(t.path) for t in targets)}: {why}"
    return why


def _option_name(fn: Callable, param: str) -> str:
    default = inspect.signature(fn).parameters[param].default
    decls = [d for d in getattr(default, "param_decls", ()) or () if d.startswith("--")]
    return decls[0] if decls else "--" + param.replace("_", "-")


def cli_command(
    outputs: dict[str, str] | None = None,
    *,
    interrupted: str = "nothing was written; rerun the same command",
    cleanup: bool | Callable[[Path], bool] = True,
    examples: dict[str, str] | None = None,
    extra: Callable[[dict], list[tuple[Path, str, str]]] | None = None,
) -> Callable:
    """Wrap a command function: one rule for its output paths, Ctrl-C and write errors.

    ``outputs`` maps the function's parameters to ``"dir"`` or ``"file"`` (see
    :func:`check_output`); each given path is checked before the command runs, stale temporary
    files of earlier killed runs are removed from it, and if the command fails (an error, a bad
    value, Ctrl-C) what it wrote there is removed again (``cleanup=False`` keeps it; a function
    of the path says, after the failure, whether to remove: a sweep keeps its finished runs).
    ``extra(kwargs)`` adds paths the command derives (path, kind, option).
    Ctrl-C prints ``interrupted: `` and ``interrupted`` (formatted with the arguments) and exits
    with 130; an ``OSError`` prints one line naming the path and exits with 2.
    """
    outputs = dict(outputs or {})
    examples = dict(examples or {})

    def deco(fn: Callable) -> Callable:
        options = {p: _option_name(fn, p) for p in outputs}

        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            targets = [
                _Target(Path(kwargs[p]), kind, options[p]) for p, kind in outputs.items() if kwargs.get(p) is not None
            ]
            try:
                if extra is not None:
                    targets += [_Target(Path(p), kind, opt) for p, kind, opt in extra(kwargs)]
                for t in targets:
                    name = next((p for p, o in options.items() if o == t.option), "")
                    check_output(t.path, t.kind, t.option, examples.get(name, ""))
                for t in targets:
                    t.snapshot()
            except OutputError as exc:
                err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
                raise typer.Exit(2) from None

            def undo() -> None:
                for t in targets:
                    if cleanup is True or (callable(cleanup) and cleanup(t.path)):
                        t.undo()

            try:
                return fn(*args, **kwargs)
            except OutputError as exc:
                undo()
                err_console.print(f"[bold red]error:[/] {escape(str(exc))}", soft_wrap=True)
                raise typer.Exit(2) from None
            except KeyboardInterrupt:
                undo()
                text = interrupted.format(**kwargs)
                err_console.print(f"[yellow]interrupted:[/] {escape(text)}", soft_wrap=True)
                raise typer.Exit(130) from None
            except OSError as exc:
                undo()
                err_console.print(f"[bold red]error:[/] {escape(_os_error_text(exc, targets))}", soft_wrap=True)
                raise typer.Exit(2) from None
            except typer.Exit as exc:
                if getattr(exc, "exit_code", 1):
                    undo()
                raise
            except BaseException:
                undo()
                raise

        return wrapper

    return deco
