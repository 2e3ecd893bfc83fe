"""The package's floors: which subpackage may import which (tests/test_import_floors.py holds the
code to them; docs/contributing.md shows the map).

Each floor may import its own and the floors below it, never one above, at a module's top or
inside a function.  The order follows the data: the foundations (units, keys, files, the
thesis's tables), the figures' drawing, the component equations, the parameter sets that
collect the components' keys, the scenarios, the circuit, the controllers, the engine, the
package's top-level names, the analysis of results, the batch runner, tuning, the experiments,
the identifications from logs, the claims' scoring, the whole-circuit calibration, the sweeps
and studies, the report's assembly, the exports and the dashboard, and the command line.

Only the standard library is imported here, so the checker runs on a source tree without
importing it.
"""

from __future__ import annotations

import ast
from collections.abc import Iterable, Iterator
from pathlib import Path

__all__ = ["FLOORS", "ROOT", "floor_of", "imports_of", "check_source", "check_tree", "module_graph", "cycles"]

ROOT = "hydrorig"

#: (floor, subpackages and modules on it, what it holds), lowest first; ``""`` is the package's
#: own ``__init__`` (its top-level names: ``hydrorig.simulate`` and the rest)
FLOORS: tuple[tuple[str, tuple[str, ...], str], ...] = (
    (
        "foundations",
        ("_version", "floors", "units", "citations", "tables", "schema", "io"),
        "units and quantities, the key schema, file helpers and rig logs, the thesis's tables and claims file",
    ),
    ("plotting", ("plotting",), "figures drawn (matplotlib on first use)"),
    ("components", ("components",), "the component equations and their declarations"),
    ("params", ("params",), "parameter sets; their schema collects the components' keys"),
    ("scenarios", ("scenarios",), "scenario files: the test's inputs and the rig's options"),
    ("circuit", ("circuit",), "circuit files, their compiler and steady state"),
    ("control", ("control",), "the 1 kHz controllers"),
    ("engine", ("engine",), "the simulation and its result"),
    ("api", ("",), "the package's top-level names (hydrorig.simulate, ...)"),
    ("analysis", ("analysis",), "metrics, spectra, efficiencies of results"),
    ("batch", ("batch",), "many runs in this process, a local pool or a Dask cluster"),
    ("tuning", ("tuning",), "controller design (Ziegler-Nichols, linearisation, schedules)"),
    ("experiments", ("experiments",), "the thesis's tests as experiment files and procedures"),
    ("identify", ("identify",), "parameters identified from rig logs"),
    ("claims", ("claims",), "the published claims scored; the calibration targets files"),
    ("calibration", ("calibration",), "the whole circuit fitted to the claims"),
    ("studies", ("sweep", "study"), "parameter sweeps and studies over many runs"),
    ("report", ("report",), "the reproduction report assembled"),
    ("exports", ("fmu", "dashboard", "docs"), "the FMU export, the dashboard, the documentation build"),
    ("cli", ("cli",), "the hydrorig command"),
)

_LEVEL = {member: i for i, (_, members, _) in enumerate(FLOORS) for member in members}


def floor_of(module: str) -> int | None:
    """The floor (index into :data:`FLOORS`) of a module of the package; None outside it or for
    a subpackage the table does not name."""
    parts = module.split(".")
    if parts[0] != ROOT:
        return None
    return _LEVEL.get(parts[1] if len(parts) > 1 else "")


def _is_module(root: Path | None, dotted: str) -> bool:
    """Whether ``dotted`` (``hydrorig.x.y``) is a module or package file under ``root`` (the
    folder holding ``hydrorig/``); without a root, a lower-case last part counts as a module."""
    if root is None:
        return dotted.rsplit(".", 1)[-1].islower()
    p = root.joinpath(*dotted.split("."))
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def imports_of(
    source: str, module: str, is_package: bool = False, root: Path | None = None
) -> Iterator[tuple[str, int, str]]:
    """(imported module, line, where) for every import statement of ``source`` (the text of
    ``module``; ``is_package`` for an ``__init__``); where is ``"top"``, ``"function"`` or
    ``"typing"`` (under ``if TYPE_CHECKING:``, never run).  ``from pkg import name`` is
    ``pkg.name`` where that is a module, else ``pkg``."""
    tree = ast.parse(source)
    where: dict[int, str] = {}
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            where.update((id(s), "typing") for s in ast.walk(node) if isinstance(s, (ast.Import, ast.ImportFrom)))
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            where.update((id(s), "function") for s in ast.walk(node) if isinstance(s, (ast.Import, ast.ImportFrom)))
    package = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(tree):
        inside = where.get(id(node), "top")
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno, inside
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base_parts = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                base = ".".join(base_parts + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            subs = [f"{base}.{a.name}" for a in node.names if a.name != "*" and _is_module(root, f"{base}.{a.name}")]
            if len(subs) < len(node.names) or not subs:
                yield base, node.lineno, inside
            for s in subs:
                yield s, node.lineno, inside


def check_source(source: str, module: str, is_package: bool = False, root: Path | None = None) -> list[str]:
    """Every import of ``source`` (module ``module``) that reaches a higher floor, as text."""
    own = floor_of(module)
    if own is None:
        return [f"{module}: no floor; add its subpackage to hydrorig.floors.FLOORS"]
    out = []
    for target, line, kind in imports_of(source, module, is_package, root):
        level = floor_of(target)
        if level is not None and level > own:
            where = {"function": "inside a function", "typing": "for typing"}.get(kind, "at the top")
            out.append(
                f"{module}:{line} imports {target} {where}: floor {FLOORS[own][0]!r} "
                f"may not import floor {FLOORS[level][0]!r} above it"
            )
    return out


def _modules(root: Path) -> Iterator[tuple[str, Path, bool]]:
    for path in sorted((root / ROOT).rglob("*.py")):
        rel = path.relative_to(root).with_suffix("").parts
        is_package = rel[-1] == "__init__"
        yield ".".join(rel[:-1] if is_package else rel), path, is_package


def check_tree(root: Path | str) -> list[str]:
    """:func:`check_source` over every module under ``root`` (the folder holding ``hydrorig/``)."""
    root = Path(root)
    out: list[str] = []
    for module, path, is_package in _modules(root):
        out.extend(check_source(path.read_text(encoding="utf-8"), module, is_package, root))
    return out


def module_graph(root: Path | str) -> dict[str, set[str]]:
    """module -> the package's modules it imports when it is imported (at its top; not inside a
    function, not for typing only)."""
    root = Path(root)
    graph: dict[str, set[str]] = {}
    for module, path, is_package in _modules(root):
        graph[module] = {
            target
            for target, _, kind in imports_of(path.read_text(encoding="utf-8"), module, is_package, root)
            if kind == "top" and target.split(".")[0] == ROOT and target != module
        }
    return graph


def cycles(graph: dict[str, Iterable[str]]) -> list[list[str]]:
    """The import cycles of ``graph`` (strongly connected parts with more than one module)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out
