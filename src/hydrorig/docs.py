"""Build hydrorig's documentation site: ``python -m hydrorig.docs``.

The site's source is the repository's ``docs/`` folder (Sphinx with MyST Markdown, the
PyData theme, napoleon for the NumPy-style sections of the docstrings and sphinx-gallery for
the examples, which run while the site is built).  Three kinds of page are generated from the
code at every build, so that they cannot drift from it:

- ``docs/components/<module>.rst``: one page per module of :mod:`hydrorig.components`, from
  its docstring and its ``declare()`` (parameters with their set keys and units, states,
  ports, equations with their source, events, records);
- ``docs/controllers/<module>.rst``: one page per module of :mod:`hydrorig.control` that
  declares controllers (``CONTROLLERS``);
- ``docs/api/<package>.rst``: the API reference of ``hydrorig.__all__`` and of each
  subpackage's ``__all__``;
- ``docs/reference/parameter-keys.rst``, ``docs/reference/scenario-keys.rst``: every parameter-set and scenario
  key with its unit and range (and the literal set's value and source).

``python -m hydrorig.docs`` writes the HTML into ``docs/_build/html`` with every warning an
error; ``--no-gallery`` skips running the examples, ``--out`` chooses the folder.  The doc tools
come with the ``test`` extras (``pip install -e ".[test]"``).
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import inspect
import pkgutil
import re
import sys
import textwrap
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import hydrorig

from . import components, control
from .components.declare import Component, Equation, Options
from .control.declare import ControllerOptions
from .params import SPECS, load
from .scenarios import SCENARIO_KEYS, load_scenario

#: the repository's ``docs/`` folder (an editable install or a checkout)
DOCS_DIR = Path(__file__).resolve().parents[2] / "docs"

#: the packages whose ``__all__`` make the API reference, in the order of its pages; any other
#: subpackage with an ``__all__`` follows (:func:`api_packages`)
API_ORDER = (
    "hydrorig",
    "hydrorig.engine",
    "hydrorig.params",
    "hydrorig.scenarios",
    "hydrorig.schema",
    "hydrorig.analysis",
    "hydrorig.experiments",
    "hydrorig.tuning",
    "hydrorig.identify",
    "hydrorig.claims",
    "hydrorig.calibration",
    "hydrorig.sweep",
    "hydrorig.batch",
    "hydrorig.io",
    "hydrorig.circuit",
    "hydrorig.control",
    "hydrorig.fmu",
    "hydrorig.plotting",
    "hydrorig.dashboard",
)


def api_packages() -> tuple[str, ...]:
    """``hydrorig`` and every subpackage that declares an ``__all__``, in :data:`API_ORDER`
    first, then by name."""
    found = []
    for m in sorted(pkgutil.iter_modules(hydrorig.__path__), key=lambda m: m.name):
        if m.ispkg and getattr(importlib.import_module(f"hydrorig.{m.name}"), "__all__", None):
            found.append(f"hydrorig.{m.name}")
    ordered = [p for p in API_ORDER if p == "hydrorig" or p in found]
    return tuple(ordered + [p for p in found if p not in ordered])


#: modules of :mod:`hydrorig.components` that declare no part (the declaration types, the compiler)
NOT_PARTS = ("declare", "_jit")


# ------------------------------------------------------------------------------------------ rst helpers


def _title(text: str, char: str = "=") -> str:
    return f"{text}\n{char * len(text)}\n\n"


def _lit(value: object) -> str:
    """``value`` as an inline literal (empty cell for an empty value)."""
    s = str(value).replace("\n", " ").strip()
    return f"``{s}``" if s else ""


def _cell(text: object) -> str:
    return _inline(" ".join(str(text).split()))


def _table(header: Sequence[str], rows: Iterable[Sequence[object]], widths: str = "auto") -> str:
    rows = list(rows)
    if not rows:
        return ""
    out = [f".. list-table::\n   :header-rows: 1\n   :widths: {widths}\n\n"]
    for row in [list(header), *rows]:
        first = True
        for cell in row:
            lead = "   * - " if first else "     - "
            out.append(f"{lead}{_cell(cell)}\n")
            first = False
    return "".join(out) + "\n"


def _doc(obj: object) -> str:
    d = inspect.getdoc(obj) or ""
    return rst_safe(d.strip())


# Docstrings are reST written as prose: equations set off by indentation, lists that start right
# after a sentence, |x| for an absolute value.  rst_safe() reads them as their authors meant
# them, so that Sphinx builds them without a warning: an indented block after a sentence is a
# literal block (the equations), a list gets its blank lines, |x| and name_ are literal text.
_SECTION = re.compile(
    r"^(Parameters|Returns|Yields|Raises|Warns|Notes|Examples|See Also|Attributes|Methods|"
    r"References|Other Parameters|Receives|Warnings)$"
)
_LITERAL = re.compile(r"(``.+?``|:[\w:.-]+:`[^`]+`|`[^`]+`_{0,2})")
_ITEM = re.compile(r"^([-*+]|\d+[.)]|\(\w\))\s")


def _inline(text: str) -> str:
    """Escape what reST would read as markup by accident, outside literals and roles."""
    parts = _LITERAL.split(text)
    for i in range(0, len(parts), 2):
        t = parts[i].replace("|", "\\|")
        t = re.sub(
            r"(?<![\w*\\])\*\*?(?=[A-Za-z_][\w]*(?![\w*]))(?![^*]*\*(?:\s|$|[.,;:)]))",
            lambda m: "\\" + "\\".join(m.group(0)),
            t,
        )
        t = re.sub(r"(?<=\w)_(?=[\s,.;:)\]]|$)", "\\_", t)
        parts[i] = t
    return "".join(parts)


def rst_safe(doc: str) -> str:
    """A docstring as reST that builds without warnings (see the comment above); NumPy-style
    sections (``Parameters`` / ``----------``) are left to napoleon, their text escaped only."""
    lines = doc.split("\n")
    out: list[str] = []
    prev = "blank"  # blank, para, list, block (literal, directive, doctest), quote
    block_indent = -1
    in_sections = False
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip(" "))
        nxt = lines[i + 1].strip() if i + 1 < len(lines) else ""
        if not in_sections and _SECTION.match(stripped) and nxt and set(nxt) == {"-"}:
            in_sections = True
            if out and out[-1].strip():
                out.append("")
        if in_sections:
            out.append(_inline(line) if not (stripped.startswith(">>>") or stripped.startswith("...")) else line)
            continue
        if not stripped:
            out.append(line)
            if prev != "block":
                prev = "blank"
            continue
        if prev == "block":
            if indent > block_indent:
                out.append(line)
                continue
            if out and out[-1].strip():
                out.append("")
            prev = "blank"
        if stripped.startswith(">>>"):
            if prev != "blank":
                out.append("")
            out.append(line)
            prev, block_indent = "block", indent - 1
            continue
        if stripped.startswith(".. "):
            if prev != "blank":
                out.append("")
            out.append(line)
            prev, block_indent = "block", indent
            continue
        if indent > 0 and prev == "para":
            last = out[-1].rstrip()
            if not last.endswith("::"):
                if last.endswith(":"):
                    out[-1] = last + ":"
                    out.append("")
                else:
                    out.extend(["", "::", ""])
            else:
                out.append("")
            out.append(line)
            prev, block_indent = "block", 0
            continue
        if indent > 0 and prev in ("list", "quote"):
            out.append(_inline(line))
            continue
        if indent > 0:  # after a blank line: a block quote
            out.append(_inline(line))
            prev = "quote"
            continue
        if _ITEM.match(stripped):
            if prev in ("para", "quote"):
                out.append("")
            out.append(_inline(line))
            prev = "list"
            continue
        if prev in ("list", "quote"):
            out.append("")
        out.append(_inline(line))
        if stripped.endswith("::"):
            prev, block_indent = "block", indent
            out.append("") if nxt else None
        else:
            prev = "para"
    return "\n".join(out)


def _py(fn: Callable[..., Any]) -> Callable[..., Any]:
    """The Python function behind a numba dispatcher (or ``fn`` itself)."""
    return getattr(fn, "py_func", fn)


def _source_block(fn: Callable[..., Any]) -> str:
    try:
        src = inspect.getsource(_py(fn))
    except (OSError, TypeError):
        return ""
    src = textwrap.dedent(src)
    return ".. code-block:: python\n\n" + textwrap.indent(src.rstrip() + "\n", "   ") + "\n"


def _write(path: Path, text: str) -> bool:
    """Write ``text`` to ``path`` unless it holds it already (keeps Sphinx's incremental build)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.exists() and path.read_text(encoding="utf-8") == text:
        return False
    path.write_text(text, encoding="utf-8")
    return True


def _prune(folder: Path, keep: set[str]) -> None:
    for p in folder.glob("*.rst"):
        if p.name not in keep:
            p.unlink()


# ------------------------------------------------------------------------------------------ components


def _options() -> Any:
    """The build-time options a part is declared with on its page: the literal set, the
    standard scenario, exact friction."""
    return Options(params=load("thesis"), scenario=load_scenario("standard-step"))


def _equation_section(title: str, eqs: Sequence[Any], note: str = "") -> str:
    eqs = [e for e in eqs if e is not None]
    if not eqs:
        return ""
    out = [_title(title, "~")]
    if note:
        out.append(note + "\n\n")
    for e in eqs:
        fn = _py(e.fn)
        outputs = ", ".join(e.outputs)
        out.append(f"``{fn.__name__}({', '.join(e.args)})`` -> ``{outputs}``\n\n")
        doc = _doc(fn)
        if doc:
            out.append(textwrap.indent(doc, "   ") + "\n\n")
        out.append(_source_block(fn))
    return "".join(out)


_EVENT_NOTES = {
    "held": "Evaluated once at the start of each plant step and held over it.",
    "after": "Sets states at the end of a plant step (stops, the end of a slide, the floor).",
    "initial": "The part's states in equilibrium with its inputs at t = 0.",
    "events": "Margins whose sign change marks an event; the engine splits the plant step there.",
}


def component_page(module_name: str) -> str:
    """The reST page of one module of :mod:`hydrorig.components`, generated from its
    docstring and from what its ``declare()`` functions return (``COMPONENTS``)."""
    mod = importlib.import_module(f"hydrorig.components.{module_name}")
    doc = _doc(mod)
    first, _, rest = doc.partition("\n")
    out = [f".. _component-{module_name}:\n\n", _title(f"{module_name}: {first.rstrip('.')}")]
    out.append(
        f"Module :mod:`hydrorig.components.{module_name}` (``src/hydrorig/components/{module_name}.py``); "
        "this page is generated from its docstrings and declarations.\n\n"
    )
    if rest.strip():
        out.append(rest.strip() + "\n\n")
    registry: dict[str, Callable[[Any], Component]] = getattr(mod, "COMPONENTS", {})
    opts = _options() if registry else None
    for type_name, declare in registry.items():
        comp = declare(opts)
        out.append(_title(f"Part type ``{type_name}``", "-"))
        out.append(f"Declared by ``{declare.__name__}(options)``: {_doc(declare)}\n\n")
        out.append(
            _table(
                ["parameter", "set key", "unit", "meaning"],
                [
                    (
                        _lit(p.name),
                        _lit(" + ".join(p.key) if isinstance(p.key, tuple) else (p.key or "")),
                        _lit(p.unit),
                        p.doc,
                    )
                    for p in comp.params
                ],
            )
        )
        if comp.derived:
            out.append("Derived constants (computed from the parameters when the circuit is built):\n\n")
            out.append(
                _table(["constant", "unit", "meaning"], [(_lit(p.name), _lit(p.unit), p.doc) for p in comp.derived])
            )
        if comp.states:
            out.append(_table(["state", "unit", "meaning"], [(_lit(s.name), _lit(s.unit), s.doc) for s in comp.states]))
        if comp.ports:
            rows = []
            for p in comp.ports:
                notes = [p.doc] if p.doc else []
                if p.default is not None:
                    notes.append(f"default {p.default:g}")
                if p.many:
                    notes.append("sums every connected output")
                if p.state:
                    notes.append(f"the state {p.state}")
                rows.append((_lit(p.name), p.kind, p.direction, _lit(p.unit), "; ".join(notes)))
            out.append(_table(["port", "kind", "direction", "unit", "notes"], rows))
        out.append(
            _equation_section(
                "Equations", comp.equations, "The right-hand side; a state's rate is the output ``d_<state>``."
            )
        )
        out.append(_equation_section("Held equations", comp.held, _EVENT_NOTES["held"]))
        after_note = _EVENT_NOTES["after"] + (f" Volumes booked: {', '.join(comp.books)}." if comp.books else "")
        out.append(_equation_section("After each step", [comp.after], after_note))
        out.append(_equation_section("Initial state", [comp.initial], _EVENT_NOTES["initial"]))
        out.append(_equation_section("Events", [comp.events], _EVENT_NOTES["events"]))
        known = {
            "type",
            "doc",
            "params",
            "states",
            "ports",
            "equations",
            "held",
            "after",
            "books",
            "records",
            "derived",
            "initial",
            "events",
        }
        for f in dataclasses.fields(comp):
            value = getattr(comp, f.name)
            if f.name in known or not value:
                continue
            if isinstance(value, Equation):
                out.append(_equation_section(f"``{f.name}``", [value]))
            elif isinstance(value, tuple) and all(isinstance(v, Equation) for v in value):
                out.append(_equation_section(f"``{f.name}``", list(value)))
            elif isinstance(value, tuple) and all(isinstance(v, str) for v in value):
                out.append(f"``{f.name}``: {', '.join(_lit(v) for v in value)}\n\n")
        if comp.records:
            out.append("Signals it offers for the result table (``[record]`` of a circuit file):\n\n")
            out.append(
                _table(["signal", "unit", "meaning"], [(_lit(r.signal), _lit(r.unit), r.doc) for r in comp.records])
            )
    if not registry:
        out.append(_title("Functions", "-"))
        out.append("This module declares no part of its own: its functions are called by the engine.\n\n")
        for name, fn in _module_functions(mod):
            out.append(f"``{name}{_signature(fn)}``\n\n")
            d = _doc(fn)
            if d:
                out.append(textwrap.indent(d, "   ") + "\n\n")
            out.append(_source_block(fn))
    return "".join(out)


def _module_functions(mod: Any) -> list[tuple[str, Callable[..., Any]]]:
    out = []
    for name, obj in vars(mod).items():
        fn = _py(obj)
        if name.startswith("_") or not inspect.isfunction(fn) or fn.__module__ != mod.__name__:
            continue
        out.append((name, obj))
    return out


def _signature(fn: Callable[..., Any]) -> str:
    try:
        return str(inspect.signature(_py(fn)))
    except (TypeError, ValueError):
        return "(...)"


def component_modules() -> list[str]:
    """The modules of :mod:`hydrorig.components` that hold parts, by name."""
    return sorted(m.name for m in pkgutil.iter_modules(components.__path__) if m.name not in NOT_PARTS)


# ------------------------------------------------------------------------------------------ controllers


def controller_page(module_name: str) -> str:
    """The reST page of one module of :mod:`hydrorig.control` that declares controllers."""
    mod = importlib.import_module(f"hydrorig.control.{module_name}")
    doc = _doc(mod)
    first, _, rest = doc.partition("\n")
    out = [f".. _controller-{module_name}:\n\n", _title(f"{module_name}: {first.rstrip('.')}")]
    out.append(
        f"Module :mod:`hydrorig.control.{module_name}` (``src/hydrorig/control/{module_name}.py``); "
        "this page is generated from its docstrings and declarations.\n\n"
    )
    if rest.strip():
        out.append(rest.strip() + "\n\n")
    opts = ControllerOptions(params=_options().params)
    for (role, kind), declare in getattr(mod, "CONTROLLERS", {}).items():
        c = declare(opts)
        out.append(_title(f"``{role}`` controller ``{kind}``", "-"))
        out.append(f"Declared by ``{declare.__name__}(options)``. {c.doc or _doc(declare)}\n\n")
        out.append(
            _table(
                ["parameter", "set key", "unit", "meaning"],
                [
                    (
                        _lit(p.name),
                        _lit(" + ".join(p.key) if isinstance(p.key, tuple) else (p.key or "")),
                        _lit(p.unit),
                        p.doc,
                    )
                    for p in c.params
                ],
            )
        )
        if c.fixed:
            out.append(
                "Fixed constants of the kind: " + ", ".join(f"``{k} = {v:g}``" for k, v in c.fixed.items()) + "\n\n"
            )
        if c.derived:
            out.append(
                _table(
                    ["derived constant", "unit", "meaning"], [(_lit(p.name), _lit(p.unit), p.doc) for p in c.derived]
                )
            )
        if c.states:
            states = ", ".join(_lit(s) + (" (started at the holding command)" if s == c.hold else "") for s in c.states)
            out.append(f"States: {states}.\n\n")
        if c.records:
            out.append("Result columns: " + ", ".join(f"{_lit(k)} ({v})" for k, v in c.records.items()) + ".\n\n")
        fn = _py(c.step)
        out.append(f"Step ``{fn.__name__}({', '.join(c.args)})``: returns the output [V], then the new states.\n\n")
        d = _doc(fn)
        if d:
            out.append(textwrap.indent(d, "   ") + "\n\n")
        out.append(_source_block(fn))
    return "".join(out)


def controller_modules() -> list[str]:
    """The modules of :mod:`hydrorig.control` that declare controllers (``CONTROLLERS``)."""
    names = []
    for m in sorted(pkgutil.iter_modules(control.__path__), key=lambda m: m.name):
        mod = importlib.import_module(f"hydrorig.control.{m.name}")
        if getattr(mod, "CONTROLLERS", None):
            names.append(m.name)
    return names


# ------------------------------------------------------------------------------------------ API reference


def public_api() -> dict[str, list[tuple[str, object]]]:
    """``{package: [(name, object), ...]}`` for hydrorig and each package of
    :func:`api_packages`, from their ``__all__`` (dunder names left out)."""
    out: dict[str, list[tuple[str, object]]] = {}
    for pkg in api_packages():
        mod = importlib.import_module(pkg)
        out[pkg] = [(n, getattr(mod, n)) for n in getattr(mod, "__all__", ()) if not n.startswith("__")]
    return out


def _kind(obj: object) -> str:
    if inspect.isclass(obj):
        return "autoexception" if issubclass(obj, BaseException) else "autoclass"
    if callable(obj):
        return "autofunction"
    return "autodata"


def _comment_doc(module: Any, name: str) -> str:
    """The ``#:`` comment above ``name = ...`` in ``module``'s source, or the comment after it."""
    try:
        lines = inspect.getsource(module).split("\n")
    except (OSError, TypeError):
        return ""
    pat = re.compile(rf"^{re.escape(name)}\s*(:[^=]+)?=")
    for i, line in enumerate(lines):
        if not pat.match(line):
            continue
        above: list[str] = []
        j = i - 1
        while j >= 0 and lines[j].lstrip().startswith("#:"):
            above.insert(0, lines[j].lstrip()[2:].strip())
            j -= 1
        if above:
            return " ".join(above)
        m = re.search(r"#\s*(.+)$", line)
        if m and "noqa" not in m.group(1) and "type:" not in m.group(1):
            return m.group(1).strip()
    return ""


def data_doc(pkg: str, name: str, obj: object) -> str:
    """A constant's description: its ``#:`` comment where it is defined, its type and size."""
    doc = ""
    for modname, module in sorted(sys.modules.items()):
        if module is None or not (modname == pkg or modname.startswith(pkg + ".")):
            continue
        if vars(module).get(name) is obj:
            doc = _comment_doc(module, name)
            if doc:
                break
    what = type(obj).__name__
    if isinstance(obj, (dict, tuple, list, set, frozenset)):
        what += f", {len(obj)} entries"
        if isinstance(obj, dict) and all(isinstance(k, str) for k in obj):
            keys = list(obj)
            what += ": " + ", ".join(f"``{k}``" for k in keys[:8]) + (", ..." if len(keys) > 8 else "")
    elif isinstance(obj, (str, int, float)):
        what += f" ``{obj!r}``"
    return rst_safe(doc + ("." if doc and not doc.endswith(".") else "")) + f" ({what})" if doc else f"A {what}."


def api_pages() -> dict[str, str]:
    """``{file name: reST}`` of the API reference; an object exported by several packages is
    described once, where it is exported first, and linked from the others."""
    seen: dict[int, str] = {}
    pages: dict[str, str] = {}
    for pkg, items in public_api().items():
        mod = importlib.import_module(pkg)
        first = (_doc(mod).split("\n\n")[0] or pkg).replace("\n", " ")
        out = [
            f".. _api-{pkg}:\n\n",
            _title(f"``{pkg}``"),
            f".. module:: {pkg}\n   :no-index:\n\n",
            f".. currentmodule:: {pkg}\n\n",
            first + "\n\n",
        ]
        again = []
        for name, obj in items:
            key = id(obj)
            if _kind(obj) != "autodata" and key in seen:
                again.append(f":py:obj:`{name} <{seen[key]}>` (``{seen[key]}``)")
                continue
            full = f"{pkg}.{name}"
            if _kind(obj) != "autodata":
                seen[key] = full
            kind = _kind(obj)
            if kind == "autodata":
                out.append(f".. py:data:: {full}\n\n" + textwrap.indent(data_doc(pkg, name, obj), "   ") + "\n\n")
                continue
            out.append(f".. {kind}:: {full}\n")
            if kind in ("autoclass", "autoexception"):
                out.append("   :members:\n   :show-inheritance:\n")
            out.append("\n")
        if again:
            out.append(_title("Also exported here", "-"))
            out.extend(f"- {a}\n" for a in again)
            out.append("\n")
        pages[f"{pkg}.rst"] = "".join(out)
    return pages


# ------------------------------------------------------------------------------------------ keys


def parameter_keys_page() -> str:
    """Every parameter-set key (:data:`hydrorig.params.SPECS`) with its unit, range and meaning,
    and its value and source in the literal set."""
    thesis = load("thesis")
    out = [
        ".. _all-parameter-keys:\n\n",
        _title("All parameter keys"),
        "Every key of a parameter set, generated from :data:`hydrorig.params.SPECS`: its SI unit (the unit "
        "shown to users in brackets where it differs), the allowed values and its meaning, then its value "
        "in the literal set ``thesis`` (Appendix C) with the source that the set file cites.\n\n",
    ]
    groups: dict[str, list[Any]] = {}
    for key, sp in SPECS.items():
        groups.setdefault(key.split(".")[0], []).append(sp)
    for group, specs in groups.items():
        out.append(_title(f"``[{group}]``", "-"))
        rows = []
        for sp in specs:
            unit = sp.unit + (f" [{sp.edge_unit}]" if sp.edge_unit and sp.edge_unit != sp.unit else "")
            value = thesis.display(sp.key) if sp.key in thesis.values else ""
            rows.append(
                (
                    _lit(sp.key),
                    _lit(unit),
                    sp.allowed(),
                    f"{sp.symbol}: {sp.meaning}" if sp.symbol else sp.meaning,
                    _lit(value),
                    thesis.sources.get(sp.key, ""),
                )
            )
        out.append(_table(["key", "unit", "allowed", "meaning", "thesis", "source"], rows, widths="18 10 12 25 10 25"))
    return "".join(out)


def _scenario_key_row(key: str, info: Any) -> tuple[str, ...]:
    """One row of the scenario keys' table, from a key declaration (its ``kind``, ``unit``,
    ``allowed()`` and ``meaning``) or from a ``(kind, unit or choices, lo, hi)`` tuple."""
    if isinstance(info, tuple):
        kind, unit, lo, hi = info
        if kind == "choice":
            return (_lit(key), kind, "", " | ".join(str(c) for c in unit), "")
        allowed = f"{lo:g} to {hi:g}" if kind in ("num", "int") else ""
        return (_lit(key), str(kind), _lit(unit or ""), allowed, "")
    kind = str(getattr(info, "kind", ""))
    if getattr(info, "is_list", False):
        kind = f"list of {kind}"
    unit = getattr(info, "display_unit", "") or getattr(info, "unit", "")
    allowed = info.allowed() if callable(getattr(info, "allowed", None)) else ""
    return (_lit(key), kind, _lit(unit), allowed, str(getattr(info, "meaning", "")))


def scenario_keys_page() -> str:
    """Every scenario key (:data:`hydrorig.scenarios.SCENARIO_KEYS`) with its kind, unit and range."""
    out = [
        ".. _all-scenario-keys:\n\n",
        _title("All scenario keys"),
        "Every key of a scenario file (and of ``--set``, sweep axes and ``overrides=``), generated from "
        ":data:`hydrorig.scenarios.SCENARIO_KEYS`; any parameter-set key may appear too "
        "(:ref:`all-parameter-keys`); the rules every key follows are in :doc:`/keys`.\n\n",
    ]
    rows = [_scenario_key_row(key, info) for key, info in SCENARIO_KEYS.items()]
    out.append(_table(["key", "kind", "unit", "allowed", "meaning"], rows))
    return "".join(out)


# ------------------------------------------------------------------------------------------ generate, build


def generate(docs_dir: Path | str = DOCS_DIR) -> list[Path]:
    """Write the generated pages (components, controllers, API) under ``docs_dir``; return the
    files that changed.  The Sphinx configuration calls it before every build."""
    docs_dir = Path(docs_dir)
    changed: list[Path] = []
    groups: dict[str, dict[str, str]] = {
        "components": {f"{m}.rst": component_page(m) for m in component_modules()},
        "controllers": {f"{m}.rst": controller_page(m) for m in controller_modules()},
        "api": api_pages(),
        "reference": {"parameter-keys.rst": parameter_keys_page(), "scenario-keys.rst": scenario_keys_page()},
    }
    for folder, pages in groups.items():
        d = docs_dir / folder
        for name, text in pages.items():
            if _write(d / name, text):
                changed.append(d / name)
        _prune(d, set(pages))
    return changed


def build(
    out: Path | str | None = None,
    *,
    gallery: bool = True,
    strict: bool = True,
    docs_dir: Path | str = DOCS_DIR,
    builder: str = "html",
    quiet: bool = False,
    rerun: bool = False,
) -> int:
    """Build the site from ``docs_dir`` into ``out`` (default ``docs/_build/html``).

    Parameters
    ----------
    out : path, optional
        Output folder of the HTML.
    gallery : bool
        Run the examples of ``docs/examples`` (sphinx-gallery); ``False`` builds the pages alone.
    strict : bool
        Turn every warning into an error (``-W --keep-going``).
    docs_dir : path
        The site's source folder.
    builder : str
        The Sphinx builder (``html``).
    quiet : bool
        Print only warnings and errors.
    rerun : bool
        Run every example again, also those whose source has not changed since the last build
        (sphinx-gallery otherwise keeps their earlier output).

    Returns
    -------
    int
        Sphinx's exit status (0: built without a warning).
    """
    docs_dir = Path(docs_dir)
    if not (docs_dir / "conf.py").exists():
        raise FileNotFoundError(
            f"{docs_dir}: no conf.py (the site's source is the repository's docs/ folder; "
            "build from a checkout with an editable install)"
        )
    out = Path(out) if out is not None else docs_dir / "_build" / builder
    args = ["-b", builder, str(docs_dir), str(out)]
    if strict:
        args[:0] = ["-W", "--keep-going"]
    if quiet:
        args[:0] = ["-q"]
    if not gallery:
        args[:0] = ["-D", "plot_gallery=0"]
    elif rerun:
        args[:0] = ["-D", "sphinx_gallery_conf.run_stale_examples=1"]
    from sphinx.cmd.build import build_main  # lazy: Sphinx is a doc tool (the test extras), not a dependency

    return build_main(args)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m hydrorig.docs [--out DIR] [--no-gallery] [--allow-warnings]``."""
    ap = argparse.ArgumentParser(prog="python -m hydrorig.docs", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=None, help="output folder (default docs/_build/html)")
    ap.add_argument("--no-gallery", action="store_true", help="do not run the examples")
    ap.add_argument("--rerun-examples", action="store_true", help="run every example, changed or not")
    ap.add_argument("--allow-warnings", action="store_true", help="do not turn warnings into errors")
    ap.add_argument("--quiet", "-q", action="store_true", help="print only warnings and errors")
    ns = ap.parse_args(argv)
    try:
        return build(
            ns.out, gallery=not ns.no_gallery, strict=not ns.allow_warnings, quiet=ns.quiet, rerun=ns.rerun_examples
        )
    except (ImportError, FileNotFoundError) as exc:
        print(f'error: {exc} (install the doc tools with: pip install -e ".[test]")', file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
