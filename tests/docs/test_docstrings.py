"""Every public function and class has a docstring that names its parameters.

The public API is ``hydrorig.__all__`` and each subpackage's ``__all__`` (the packages of
:func:`hydrorig.docs.api_packages`).  A function's docstring must exist and mention each of its
parameters by name (``self``, ``cls``, ``*args`` and ``**kwargs`` aside), and where a parameter
is a number, say its unit: SI or a unit in brackets, e.g. ``[Pa]``, or a unit named beside it.
A class's docstring must exist, and so must those of its public methods.

``KNOWN_GAPS`` lists what does not meet this yet, as ``package.name`` or
``package.name.method`` (empty now: every public name is documented; keep it so by writing the
docstring with the code); the test warns about an entry that has been fixed, so that it can be
deleted.
"""

from __future__ import annotations

import importlib
import inspect
import re
import warnings

import hydrorig.docs as d

KNOWN_GAPS: tuple[str, ...] = ()

UNIT_HINT = re.compile(
    r"\[[^\]]*\]|\bSI\b|\bunits?\b|\b(s|ms|Pa|MPa|bar|rad|deg|Hz|V|A|N\s?m|m\^3|l/min|rad/s|"
    r"kg|W|J|%|dB)\b|\bfraction\b|\bseconds?\b|\bdegrees?\b"
)
NUMBER = (int, float)


def _params(fn):
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    return [
        p
        for p in sig.parameters.values()
        if p.name not in ("self", "cls")
        and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)
        and not p.name.startswith("_")
    ]


def _is_number(p) -> bool:
    ann = p.annotation
    if ann in (float, "float") or (isinstance(ann, str) and re.fullmatch(r"float( \| None)?", ann)):
        return True
    return p.annotation is inspect.Parameter.empty and isinstance(p.default, float) and not isinstance(p.default, bool)


def problems_of_function(fn) -> list[str]:
    doc = inspect.getdoc(fn) or ""
    if not doc.strip():
        return ["no docstring"]
    out = []
    for p in _params(fn):
        if not re.search(rf"(?<![\w]){re.escape(p.name)}(?![\w])", doc):
            out.append(f"parameter {p.name!r} not described")
        elif _is_number(p) and not UNIT_HINT.search(doc):
            out.append(f"parameter {p.name!r}: no unit")
    return out


def _public_methods(cls):
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        fn = member.fget if isinstance(member, property) else getattr(member, "__func__", member)
        if inspect.isfunction(fn):
            yield name, fn


def gaps() -> dict[str, list[str]]:
    """``{package.name: [problem, ...]}`` of the public API."""
    out: dict[str, list[str]] = {}
    seen: set[int] = set()
    for pkg, items in d.public_api().items():
        for name, obj in items:
            if id(obj) in seen or not (inspect.isclass(obj) or inspect.isfunction(obj) or callable(obj)):
                continue
            seen.add(id(obj))
            where = f"{pkg}.{name}"
            if inspect.isclass(obj):
                if not (obj.__doc__ or "").strip() or (obj.__doc__ == inspect.getdoc(object)):
                    out[where] = ["no docstring"]
                for mname, fn in _public_methods(obj):
                    if fn.__module__ and not fn.__module__.startswith("hydrorig"):
                        continue
                    pr = ["no docstring"] if not (inspect.getdoc(fn) or "").strip() else []
                    if pr:
                        out[f"{where}.{mname}"] = pr
            else:
                pr = problems_of_function(getattr(obj, "py_func", obj))
                if pr:
                    out[where] = pr
    return out


def test_every_public_function_and_class_has_a_docstring_with_its_parameters():
    found = gaps()
    new = {k: v for k, v in found.items() if k not in KNOWN_GAPS}
    fixed = [k for k in KNOWN_GAPS if k not in found]
    if fixed:
        warnings.warn(f"documented now, delete from KNOWN_GAPS: {', '.join(fixed)}", stacklevel=2)
    assert not new, "\n".join(f"{k}: {'; '.join(v)}" for k, v in sorted(new.items()))


def test_the_walk_sees_the_whole_public_api():
    api = d.public_api()
    assert set(api) == set(d.api_packages())
    import hydrorig

    assert "simulate" in dict(api["hydrorig"]) and len(hydrorig.__all__) >= 10
    for pkg in d.api_packages():
        mod = importlib.import_module(pkg)
        assert getattr(mod, "__all__", None), pkg
