"""Symbolic tracing of the Python that computes the circuit's constants and initial state.

The FMU has to recompute, in C, what hydrorig computes in Python before a run: the derived
constants of each part (``Component.derive``: 1/L, K_p from the pump speed, RV2's conductance
from its setting, ...), the controllers' derived constants, the feedforward constants, the
initial steady state, the plant step count and the set's consistency checks.  Rather than
rewriting that code, :func:`explore` runs it with symbolic values (:class:`Sym`): each
arithmetic operation, ``math`` function and compiled component function called on them is
recorded as an expression, and every branch taken on a symbolic condition is explored both
ways.  :func:`python_source` writes the result as a Python function in the subset that
:mod:`hydrorig.circuit.cprint` prints as C, so the C derivation is generated from the very code
the engine runs.

What cannot be traced raises :class:`TraceError` (a value converted to a plain ``float``
inside code that is not patched, an unsupported operation): the caller then restricts what is
tunable.  Exceptions the traced code raises on a path (``ParameterError``, ``SimulationError``)
become error returns of the generated function, with their messages.
"""

from __future__ import annotations

import builtins
import math
import operator
import types
import weakref
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["TraceError", "Sym", "leaf", "array_ref", "explore", "traced", "python_source", "Path", "depends"]


class TraceError(RuntimeError):
    """The code cannot be traced symbolically (the message says where)."""


# --------------------------------------------------------------------------- expressions

_PYOPS: dict[str, Callable[[Any, Any], Any]] = {
    "+": operator.add,
    "-": operator.sub,
    "*": operator.mul,
    "/": operator.truediv,
    "**": operator.pow,
    "//": operator.floordiv,
    "%": operator.mod,
    "<": operator.lt,
    "<=": operator.le,
    ">": operator.gt,
    ">=": operator.ge,
    "==": operator.eq,
    "!=": operator.ne,
}
_CMP = ("<", "<=", ">", ">=", "==", "!=")
_NEG_CMP = {"<": ">=", "<=": ">", ">": "<=", ">=": "<", "==": "!=", "!=": "=="}


class _State:
    intern: dict[tuple, Sym] = {}
    tracer: _Tracer | None = None


def _safe(fn: Callable[[], Any]) -> Any:
    try:
        return fn()
    except (ArithmeticError, ValueError, TypeError):
        return math.nan


class Sym:
    """A traced value: an interned expression node with its value at the export-time numbers.

    ``op`` is one of ``leaf`` (an array element), ``arr`` (a whole array, passed to a kernel
    function), ``const``, ``bin``, ``neg``, ``pos``, ``cmp``, ``call``, ``tcall`` (a call
    returning a tuple) and ``out`` (one element of a ``tcall``)."""

    __slots__ = ("op", "args", "v", "info")

    def __init__(self, op: str, args: tuple, v: Any, info: Any = None):
        self.op, self.args, self.v, self.info = op, args, v, info

    # ---- arithmetic
    def __add__(self, o):
        return _bin("+", self, o)

    def __radd__(self, o):
        return _bin("+", o, self)

    def __sub__(self, o):
        return _bin("-", self, o)

    def __rsub__(self, o):
        return _bin("-", o, self)

    def __mul__(self, o):
        return _bin("*", self, o)

    def __rmul__(self, o):
        return _bin("*", o, self)

    def __truediv__(self, o):
        return _bin("/", self, o)

    def __rtruediv__(self, o):
        return _bin("/", o, self)

    def __floordiv__(self, o):
        return _bin("//", self, o)

    def __rfloordiv__(self, o):
        return _bin("//", o, self)

    def __mod__(self, o):
        return _bin("%", self, o)

    def __rmod__(self, o):
        return _bin("%", o, self)

    def __pow__(self, o):
        return _bin("**", self, o)

    def __rpow__(self, o):
        return _bin("**", o, self)

    def __neg__(self):
        return _mk("neg", (self,), _safe(lambda: -self.v))

    def __pos__(self):
        return _mk("pos", (self,), _safe(lambda: +self.v))

    def __abs__(self):
        return _call(("builtin", "abs"), (self,), abs)

    # ---- comparisons (a branch on one is explored both ways)
    def __lt__(self, o):
        return _bin("<", self, o)

    def __le__(self, o):
        return _bin("<=", self, o)

    def __gt__(self, o):
        return _bin(">", self, o)

    def __ge__(self, o):
        return _bin(">=", self, o)

    def __eq__(self, o):
        return _bin("==", self, o)

    def __ne__(self, o):
        return _bin("!=", self, o)

    __hash__ = object.__hash__

    def __bool__(self) -> bool:
        node = self if self.op == "cmp" else _bin("!=", self, 0.0)
        if _State.tracer is None:
            raise TraceError("a symbolic condition outside a trace")
        return _State.tracer.decide(node)

    # ---- what must not happen silently
    def __float__(self):
        raise TraceError(f"a traced value was converted to a number ({self})")

    def __int__(self):
        raise TraceError(f"a traced value was converted to an integer ({self})")

    def __index__(self):
        raise TraceError(f"a traced value was used as an index ({self})")

    def __iter__(self):
        if self.op == "tcall":
            return iter(self.info[1])
        raise TraceError(f"a traced value was iterated ({self})")

    def __str__(self) -> str:
        return _text(self, {}, plain=True)

    __repr__ = __str__

    def __format__(self, spec: str) -> str:
        text = _text(self, {}, plain=True)
        return "<" + (text if len(text) <= 60 else text[:57] + "...") + ">"


def _mk(op: str, args: tuple, v: Any, info: Any = None) -> Sym:
    key = (op, tuple(id(a) for a in args), _info_key(info))
    node = _State.intern.get(key)
    if node is None:
        node = Sym(op, args, v, info)
        _State.intern[key] = node
    return node


def _info_key(info: Any) -> Any:
    if isinstance(info, tuple):
        return tuple(_info_key(i) for i in info)
    if isinstance(info, (str, int, float, bool, type(None))):
        return (type(info).__name__, repr(info))
    return ("obj", id(info))


def _lift(x: Any) -> Sym:
    if isinstance(x, Sym):
        return x
    if isinstance(x, (bool, np.bool_)):
        return _mk("const", (), bool(x), bool(x))
    if isinstance(x, (int, np.integer)):
        return _mk("const", (), int(x), int(x))
    if isinstance(x, (float, np.floating)):
        return _mk("const", (), float(x), float(x))
    raise TraceError(f"cannot trace a value of type {type(x).__name__} ({x!r})")


def _bin(op: str, a: Any, b: Any) -> Sym:
    a, b = _lift(a), _lift(b)
    return _mk("cmp" if op in _CMP else "bin", (a, b), _safe(lambda: _PYOPS[op](a.v, b.v)), op)


def _call(ref: tuple, args: Sequence[Any], fn: Callable) -> Any:
    """A call of a function on traced arguments: an expression node (a tuple of nodes if the
    function returns a tuple)."""
    if not any(isinstance(a, Sym) for a in args):
        return fn(*args)
    sargs = tuple(_lift(a) if not isinstance(a, Sym) else a for a in args)
    v = _safe(lambda: fn(*[a.v for a in sargs]))
    if isinstance(v, tuple):
        node = _mk("tcall", sargs, v, (ref, None))
        outs = tuple(_mk("out", (node,), vi, i) for i, vi in enumerate(v))
        node.info = (ref, outs)
        return outs
    return _mk("call", sargs, v, ref)


def leaf(array: str, index: int, value: float) -> Sym:
    """Element ``array[index]`` of an argument array of the generated function."""
    return _mk("leaf", (), value, (array, int(index)))


def array_ref(array: str, value: Any) -> Sym:
    """A whole argument array (passed on to a kernel function)."""
    return _mk("arr", (), value, array)


def depends(node: Any) -> set[tuple[str, int]]:
    """The array elements (``leaf``) an expression depends on."""
    out: set[tuple[str, int]] = set()
    seen: set[int] = set()

    def walk(n: Any) -> None:
        if not isinstance(n, Sym) or id(n) in seen:
            return
        seen.add(id(n))
        if n.op == "leaf":
            out.add(n.info)
        elif n.op == "arr":
            out.add((n.info, -1))
        for a in n.args:
            walk(a)

    walk(node)
    return out


# --------------------------------------------------------------------------- patched globals


class _SymMath:
    """``math`` for traced code: its functions record calls on traced values."""

    def __getattr__(self, name: str) -> Any:
        obj = getattr(math, name)
        if not callable(obj):
            return obj

        def f(*args):
            return _call(("math", name), args, obj)

        return f


class _SymFunction:
    """A compiled (numba) function for traced code: called on traced values, a call node."""

    def __init__(self, fn: Any):
        self.fn = fn
        self.py_func = getattr(fn, "py_func", fn)

    def __call__(self, *args):
        return _call(("func", self.fn), args, self.py_func)


class _NumpyProxy:
    """``numpy`` for traced code: ``zeros``/``full`` give lists (which can hold traced values)."""

    def zeros(self, n, *a, **k):
        return [0.0] * int(n)

    def full(self, n, value, *a, **k):
        return [value] * int(n)

    def __getattr__(self, name: str) -> Any:
        return getattr(np, name)


def _sym_minmax(name: str, pick: Callable) -> Callable:
    base = getattr(builtins, name)

    def f(*args, **kw):
        items = list(args[0]) if len(args) == 1 else list(args)
        if kw or not any(isinstance(a, Sym) for a in items):
            return base(*args, **kw)
        if not items:
            raise ValueError(f"{name}() of an empty sequence")
        acc = items[0]
        for it in items[1:]:
            acc = _call(("builtin", name), (acc, it), pick)
        return acc

    return f


def _sym_conv(name: str) -> Callable:
    base = getattr(builtins, name)

    def f(*args):
        if len(args) == 1 and isinstance(args[0], Sym):
            return _call(("builtin", name), args, base)
        return base(*args)

    return f


_SYM_BUILTINS = {
    "min": _sym_minmax("min", lambda a, b: b if b < a else a),
    "max": _sym_minmax("max", lambda a, b: b if b > a else a),
    "abs": _sym_conv("abs"),
    "int": _sym_conv("int"),
    "float": _sym_conv("float"),
}
_MATH_PROXY = _SymMath()
_NP_PROXY = _NumpyProxy()
#: original -> patched clone (weak keys: a freed function's id may be reused by another)
_TRACED: weakref.WeakKeyDictionary[types.FunctionType, types.FunctionType] = weakref.WeakKeyDictionary()


def _code_names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for c in code.co_consts:
        if isinstance(c, types.CodeType):
            names |= _code_names(c)
    return names


def traced(fn: Any) -> Any:
    """``fn`` with its globals patched for tracing: ``math`` and ``numpy`` replaced, compiled
    functions recording calls, ``min``/``max``/``abs``/``int``/``float`` aware of traced
    values, and the hydrorig Python functions it calls patched the same way."""
    if isinstance(fn, types.MethodType):
        return types.MethodType(traced(fn.__func__), fn.__self__)
    if not isinstance(fn, types.FunctionType):
        return fn
    hit = _TRACED.get(fn)
    if hit is not None:
        return hit
    g = dict(fn.__globals__)
    new = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    new.__kwdefaults__ = fn.__kwdefaults__
    _TRACED[fn] = new
    for n in _code_names(fn.__code__):
        if n in g:
            g[n] = _patch(g[n])
        elif n in _SYM_BUILTINS:
            g[n] = _SYM_BUILTINS[n]
    if fn.__closure__:
        cells = []
        for cell in fn.__closure__:
            try:
                val = cell.cell_contents
            except ValueError:
                cells.append(cell)
                continue
            cells.append(types.CellType(_patch(val)))
        new = types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, tuple(cells))
        new.__kwdefaults__ = fn.__kwdefaults__
        _TRACED[fn] = new
    return new


def _patch(v: Any) -> Any:
    if v is math:
        return _MATH_PROXY
    if v is np:
        return _NP_PROXY
    if hasattr(v, "py_func") and callable(v):
        return _SymFunction(v)
    if isinstance(v, types.FunctionType) and (v.__module__ or "").startswith("hydrorig"):
        return traced(v)
    return v


# --------------------------------------------------------------------------- exploration


class _Tracer:
    def __init__(self, forced: tuple[bool, ...]):
        self.forced = forced
        self.decisions: list[tuple[Sym, bool]] = []
        self.decided: dict[int, bool] = {}

    def decide(self, node: Sym) -> bool:
        if id(node) in self.decided:
            return self.decided[id(node)]
        i = len(self.decisions)
        out = self.forced[i] if i < len(self.forced) else bool(node.v)
        self.decisions.append((node, out))
        self.decided[id(node)] = out
        return out


@dataclass
class Path:
    """One path through the traced code: the conditions met, and its result or exception."""

    decisions: tuple[tuple[Sym, bool], ...]
    result: Any = None
    error: BaseException | None = None


def explore(run: Callable[[], Any], limit: int = 256) -> list[Path]:
    """Run ``run()`` along every path its symbolic conditions allow; the paths found."""
    _State.intern = {}
    paths: list[Path] = []
    pending: list[tuple[bool, ...]] = [()]
    while pending:
        forced = pending.pop()
        tr = _Tracer(forced)
        prev, _State.tracer = _State.tracer, tr
        try:
            try:
                path = Path((), run())
            except TraceError:
                raise
            except RecursionError:
                raise
            except Exception as exc:  # an error path of the traced code
                path = Path((), None, exc)
        finally:
            _State.tracer = prev
        path.decisions = tuple(tr.decisions)
        for i in range(len(forced), len(path.decisions)):
            pending.append(tuple(o for _, o in path.decisions[:i]) + (not path.decisions[i][1],))
        paths.append(path)
        if len(paths) > limit:
            raise TraceError(f"more than {limit} paths")
    return paths


def fresh_session() -> None:
    """Forget interned expressions (before building leaves for a new :func:`explore`)."""
    _State.intern = {}


# --------------------------------------------------------------------------- Python source


def _ref_text(ref: tuple, imports: dict[str, str]) -> str:
    kind = ref[0]
    if kind == "math":
        return f"math.{ref[1]}"
    if kind == "builtin":
        return ref[1]
    if kind == "func":
        f = getattr(ref[1], "py_func", ref[1])
        mod = f.__module__
        alias = imports.setdefault(mod, "m_" + mod.replace(".", "_") + "_")
        return f"{alias}.{f.__name__}"
    raise TraceError(f"unknown call {ref!r}")


def _const_text(v: Any) -> str:
    if isinstance(v, bool):
        return "True" if v else "False"
    if isinstance(v, int):
        return repr(v)
    if math.isnan(v):
        return "math.nan"
    if math.isinf(v):
        return "math.inf" if v > 0 else "(-math.inf)"
    r = repr(float(v))
    return f"({r})" if r.startswith("-") else r


def _text(n: Sym, names: dict[int, str], imports: dict[str, str] | None = None, plain: bool = False) -> str:
    """Python text of ``n``, with already-named sub-expressions by name."""
    imp = {} if imports is None else imports
    if id(n) in names:
        return names[id(n)]
    if n.op == "leaf":
        return f"{n.info[0]}[{n.info[1]}]"
    if n.op == "arr":
        return str(n.info)
    if n.op == "const":
        return _const_text(n.info)
    a = [_text(x, names, imp, plain) for x in n.args]
    if n.op in ("bin", "cmp"):
        return f"({a[0]} {n.info} {a[1]})"
    if n.op == "neg":
        return f"(-{a[0]})"
    if n.op == "pos":
        return f"(+{a[0]})"
    if n.op == "call":
        if plain:
            return f"{n.info[1] if n.info[0] != 'func' else getattr(n.info[1], '__name__', '?')}({', '.join(a)})"
        return f"{_ref_text(n.info, imp)}({', '.join(a)})"
    if n.op == "out":
        return f"{_text(n.args[0], names, imp, plain)}[{n.info}]"
    if n.op == "tcall":
        ref = n.info[0]
        name = ref[1] if ref[0] != "func" else getattr(ref[1], "__name__", "?")
        return f"{name}({', '.join(a)})" if plain else f"{_ref_text(ref, imp)}({', '.join(a)})"
    raise TraceError(f"unknown node {n.op}")


def expr_text(v: Any) -> str:
    """Python text of a traced value or a number (no temporaries)."""
    return _text(v, {}) if isinstance(v, Sym) else _const_text(v)


class _Emitter:
    def __init__(self) -> None:
        self.names: dict[int, str] = {}
        self.count = 0
        self.imports: dict[str, str] = {}

    def need(self, n: Any, done: set[int], lines: list[str], ind: str) -> str:
        """Text for ``n``, emitting temporaries for its sub-expressions not yet in ``done``."""
        if not isinstance(n, Sym):
            return _const_text(n) if not isinstance(n, Sym) else ""
        if n.op in ("leaf", "arr", "const"):
            return _text(n, {}, self.imports)
        if n.op == "out":
            self.need(n.args[0], done, lines, ind)
            return f"{self.names[id(n.args[0])]}_{n.info}"
        if id(n) in done:
            return self.names[id(n)]
        for a in n.args:
            self.need(a, done, lines, ind)
        if id(n) not in self.names:
            self.count += 1
            self.names[id(n)] = f"_t{self.count}"
        nm = self.names[id(n)]
        local = {id(a): self.need(a, done, lines, ind) for a in n.args}
        if n.op == "tcall":
            outs = n.info[1]
            args = ", ".join(local[id(a)] for a in n.args)
            targets = ", ".join(f"{nm}_{i}" for i in range(len(outs)))
            if len(outs) == 1:
                targets = f"({targets},)"
            lines.append(f"{ind}{targets} = {_ref_text(n.info[0], self.imports)}({args})")
        else:
            lines.append(f"{ind}{nm} = {_text(n, local, self.imports)}")
        done.add(id(n))
        return nm


def _tree(paths: list[Path], depth: int = 0) -> Any:
    ends = [p for p in paths if len(p.decisions) == depth]
    if ends:
        if len(paths) != 1:
            raise TraceError("paths diverge without a condition")
        return ("leaf", ends[0])
    cond = paths[0].decisions[depth][0]
    if any(p.decisions[depth][0] is not cond for p in paths):
        raise TraceError("paths diverge at different conditions")
    yes = [p for p in paths if p.decisions[depth][1]]
    no = [p for p in paths if not p.decisions[depth][1]]
    return ("if", cond, _tree(yes, depth + 1) if yes else None, _tree(no, depth + 1) if no else None)


def python_source(
    name: str,
    args: Sequence[str],
    paths: list[Path],
    stores: Callable[[Any], Iterable[tuple[str, Any]]],
    errors: list[str],
    doc: str = "",
) -> tuple[str, dict[str, str]]:
    """A Python function ``name(*args)`` (the cprint subset) that does what the traced paths
    did: ``stores(result)`` gives the (target text, value) pairs of a path's result; a path
    that raised returns its error number (1-based index of its message, appended to
    ``errors``), else 0.0.  Returns (source, imports: module -> alias)."""
    em = _Emitter()
    body: list[str] = []

    def emit(tree: Any, done: set[int], ind: str) -> None:
        if tree is None:
            body.append(f"{ind}return -1.0")
            return
        if tree[0] == "leaf":
            p: Path = tree[1]
            if p.error is not None:
                msg = str(p.error)
                if msg not in errors:
                    errors.append(msg)
                body.append(f"{ind}return {float(errors.index(msg) + 1)!r}")
                return
            for target, value in stores(p.result):
                body.append(f"{ind}{target} = {em.need(value, done, body, ind)}")
            body.append(f"{ind}return 0.0")
            return
        _, cond, yes, no = tree
        c = em.need(cond, done, body, ind)
        body.append(f"{ind}if {c}:")
        emit(yes, set(done), ind + "    ")
        body.append(f"{ind}else:")
        emit(no, set(done), ind + "    ")

    emit(_tree(paths), set(), "    ")
    head = f"def {name}({', '.join(args)}):\n"
    if doc:
        head += f'    """{doc}"""\n'
    return head + "\n".join(body) + "\n", em.imports
