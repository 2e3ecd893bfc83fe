"""C printer for scalar kernels: a small Python subset -> C99, compiled through ctypes.

``c_source(entry)`` translates a Python function (or numba dispatcher: its ``py_func``) and,
recursively, every function it calls that resolves through its globals or closure, each printed
once, callees before callers; entries are exported, callees ``static inline``, named
``<module_tail>__<func>``.  The C keeps Python's evaluation order and parenthesisation and
follows what numba compiles, so that, built without fast-math (``compile_shared``: ``-O2
-ffp-contract=off``), a kernel reproduces the numba result bit for bit.

Subset (anything else raises ``CPrintError`` naming the function, the line and the construct):

- positional parameters (constant defaults allowed), all ``double``; a parameter named in
  ``arrays=`` (entries), annotated ``np.ndarray`` or passed an array by its caller is a
  ``const double *`` (``double *`` if the function stores into it).  An array whose length is
  read (``len(a)``, ``a.shape[0]``, ``a.size``, ``a[-k]``) gets a ``long long a_len`` parameter
  right after it.  Functions return ``double``; ``return a, b`` makes ``void f(..., double *out)``.
- locals: ``long long`` when every assignment gives an integer (numba's unification), else
  ``double``; all declared at the top.
- statements: assignment (chained, ``a, b = x, y`` through temporaries, ``a, b = f(...)``,
  ``e = f(...)`` of a tuple-returning ``f``, then read by constant index ``e[0]``, ``a[i] = x``), augmented assignment, ``if/elif/else``, ``for i in range(...)``, ``while``,
  ``break``, ``continue``, ``pass``, ``return``, call statements.
- expressions: int/float/bool constants, numeric globals and global-tuple items (frozen, as in
  numba), ``+ - * /`` (true division), ``//`` and ``%`` with Python's floor semantics, ``**``,
  unary ``- + not``, comparisons (chained), ``and``/``or`` (Python's value semantics outside
  conditions), ``x if c else y``, calls of translated functions (keywords allowed), ``min``/``max``
  (Python's order: ``min(nan, 1.0)`` is nan, ``min(1.0, nan)`` is 1.0, unlike ``fmin``), ``abs``,
  ``float``, ``int``, ``bool``, ``round``, ``len`` and ``MATH_FUNCTIONS`` (``math.floor``/``ceil``/
  ``trunc`` give integers, as in numba).
- ``**`` as numba compiles it: an integer exponent by square-and-multiply (``x**3`` is
  ``x*(x*x)``, not ``pow``); a float one by ``pow`` with LLVM's exact rewrites for constant
  operands (``x**0.5`` -> ``sqrt``, ``2.0**z`` -> ``exp2``, ``x**2.0`` -> ``x*x``, ``x**-1.0`` -> ``1/x``).

Left different from numba: division or modulo by zero gives inf/nan where numba raises
ZeroDivisionError; integer overflow is undefined; a negative *variable* index is not wrapped and
no bounds are checked; a constant reaching ``**`` through a local is not seen as a constant.
"""

from __future__ import annotations

import ast
import builtins
import ctypes
import inspect
import math
import os
import shutil
import subprocess
import tempfile
import textwrap
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CPrintError",
    "CCompilerError",
    "CFunction",
    "CParam",
    "translate",
    "c_source",
    "c_prelude",
    "compile_shared",
    "bind",
    "MATH_FUNCTIONS",
]


class CPrintError(ValueError):
    """A construct outside the supported subset (message names function, line and construct)."""

    def __init__(self, message: str, function: str = "", lineno: int | None = None, construct: str = ""):
        super().__init__(message)
        self.function = function
        self.lineno = lineno
        self.construct = construct


class CCompilerError(RuntimeError):
    """No C compiler found, or compilation failed."""


# --------------------------------------------------------------------------- C vocabulary

_C_KEYWORDS = set(
    """
auto break case char const continue default do double else enum extern float for goto if inline int long
register restrict return short signed sizeof static struct switch typedef union unsigned void volatile while
_Bool _Complex _Imaginary _Alignas _Alignof _Atomic _Generic _Noreturn _Static_assert _Thread_local
bool true false NULL main errno asm typeof
""".split()
)

_MATH_H_NAMES = set(
    """
acos acosh asin asinh atan atan2 atanh cbrt ceil copysign cos cosh erf erfc exp exp2 expm1 fabs fdim floor fma
fmax fmin fmod frexp hypot ilogb ldexp lgamma llrint llround log log10 log1p log2 logb lrint lround modf nan
nearbyint nextafter nexttoward pow remainder remquo rint round scalbln scalbn sin sinh sqrt tan tanh tgamma trunc
j0 j1 jn y0 y1 yn gamma drem finite significand signgam matherr isnan isinf isfinite isnormal signbit fpclassify
isgreater isgreaterequal isless islessequal islessgreater isunordered NAN INFINITY HUGE_VAL HUGE_VALF HUGE_VALL
FP_NAN FP_INFINITE FP_ZERO FP_SUBNORMAL FP_NORMAL M_PI M_E double_t float_t abs labs llabs div
""".split()
)

_HELPERS: dict[str, str] = {
    "hr_min": "static inline double hr_min(double a, double b) { return b < a ? b : a; }",
    "hr_max": "static inline double hr_max(double a, double b) { return b > a ? b : a; }",
    "hr_imin": "static inline long long hr_imin(long long a, long long b) { return b < a ? b : a; }",
    "hr_imax": "static inline long long hr_imax(long long a, long long b) { return b > a ? b : a; }",
    "hr_sq": "static inline double hr_sq(double a) { return a * a; }",
    "hr_sqrt_pow": """static inline double hr_sqrt_pow(double a)
{
    /* pow(a, 0.5) as LLVM rewrites it (numba): fabs(sqrt(a)), +inf for -inf. */
    return a == -INFINITY ? INFINITY : fabs(sqrt(a));
}""",
    "hr_iabs": "static inline long long hr_iabs(long long a) { return a < 0 ? -a : a; }",
    "hr_fmod": """static inline double hr_fmod(double vx, double wx)
{
    /* Python's float %: the remainder takes the divisor's sign (CPython float_divmod). */
    double mod = fmod(vx, wx);
    if (mod != 0.0) {
        if ((wx < 0.0) != (mod < 0.0)) mod += wx;
    } else {
        mod = copysign(0.0, wx);
    }
    return mod;
}""",
    "hr_floordiv": """static inline double hr_floordiv(double vx, double wx)
{
    /* Python's float //, snapped as CPython float_divmod does (1.0 // 0.1 == 9.0). */
    double mod = fmod(vx, wx);
    double div = (vx - mod) / wx;
    double floordiv;
    if (mod != 0.0) {
        if ((wx < 0.0) != (mod < 0.0)) div -= 1.0;
    }
    if (div != 0.0) {
        floordiv = floor(div);
        if (div - floordiv > 0.5) floordiv += 1.0;
    } else {
        floordiv = copysign(0.0, vx / wx);
    }
    return floordiv;
}""",
    "hr_ifloordiv": """static inline long long hr_ifloordiv(long long a, long long b)
{
    long long q, r;
    if (b == 0) return 0;  /* numba raises ZeroDivisionError */
    q = a / b;
    r = a % b;
    return (r != 0 && ((r < 0) != (b < 0))) ? q - 1 : q;
}""",
    "hr_imod": """static inline long long hr_imod(long long a, long long b)
{
    long long r;
    if (b == 0) return 0;  /* numba raises ZeroDivisionError */
    r = a % b;
    return (r != 0 && ((r < 0) != (b < 0))) ? r + b : r;
}""",
    "hr_powi": """static inline double hr_powi(double a, long long b)
{
    /* numba's float ** int: square and multiply (not pow), 1/r for a negative exponent. */
    double r = 1.0;
    int invert = b < 0;
    unsigned long long e = invert ? 0ULL - (unsigned long long)b : (unsigned long long)b;
    if (e > 0x10000ULL) return pow(a, (double)b);
    while (e != 0) {
        if (e & 1ULL) r *= a;
        e >>= 1;
        a *= a;
    }
    return invert ? 1.0 / r : r;
}""",
    "hr_ipowi": """static inline long long hr_ipowi(long long a, long long b)
{
    /* numba's int ** int (integer result). */
    long long r = 1;
    unsigned long long e;
    if (b < 0) {
        if (a == 1) return 1;
        if (a == -1) return (b % 2 == 0) ? 1 : -1;
        return 0;  /* numba raises ZeroDivisionError for 0 ** negative */
    }
    e = (unsigned long long)b;
    while (e != 0) {
        if (e & 1ULL) r *= a;
        e >>= 1;
        a *= a;
    }
    return r;
}""",
}

_PRELUDE_INCLUDES = "#include <math.h>\n"


def _guarded(name: str) -> str:
    macro = "HR_CPRINT_" + name.upper()
    return f"#ifndef {macro}\n#define {macro}\n{_HELPERS[name]}\n#endif"


def c_prelude() -> str:
    """Includes and every helper (include-guarded), for sources printed with ``header=False``."""
    return _PRELUDE_INCLUDES + "\n" + "\n\n".join(_guarded(n) for n in _HELPERS) + "\n"


# math functions: python object -> (C template, result type); "{0}", "{1}" are the arguments.
def _math_table() -> dict[int, tuple[str, str, int]]:
    table: dict[int, tuple[str, str, int]] = {}

    def put(obj: Any, template: str, rtype: str, nargs: int) -> None:
        table[id(obj)] = (template, rtype, nargs)

    for n in (
        "sqrt exp log tanh sin cos tan atan asin acos sinh cosh asinh acosh atanh log10 log2 log1p "
        "expm1 fabs erf erfc lgamma"
    ).split():
        put(getattr(math, n), f"{n}({{0}})", "double", 1)
    put(math.gamma, "tgamma({0})", "double", 1)
    for n in ("atan2", "copysign", "hypot", "fmod"):
        put(getattr(math, n), f"{n}({{0}}, {{1}})", "double", 2)
    for n in ("floor", "ceil", "trunc"):
        put(getattr(math, n), f"((long long){n}({{0}}))", "int", 1)  # numba: int64 results
    for n in ("isnan", "isinf", "isfinite"):
        put(getattr(math, n), f"({n}({{0}}) != 0)", "bool", 1)
    numpy_names = {
        "sqrt": "sqrt",
        "exp": "exp",
        "log": "log",
        "tanh": "tanh",
        "sin": "sin",
        "cos": "cos",
        "tan": "tan",
        "arctan": "atan",
        "fabs": "fabs",
        "floor": "floor",
        "ceil": "ceil",
        "log10": "log10",
        "log1p": "log1p",
        "expm1": "expm1",
    }
    for n, c in numpy_names.items():
        put(getattr(np, n), f"{c}({{0}})", "double", 1)  # numpy floor/ceil stay float
    for n, c in {"arctan2": "atan2", "copysign": "copysign", "hypot": "hypot"}.items():
        put(getattr(np, n), f"{c}({{0}}, {{1}})", "double", 2)
    for n in ("isnan", "isinf", "isfinite"):
        put(getattr(np, n), f"({n}({{0}}) != 0)", "bool", 1)
    return table


_MATH = _math_table()
MATH_FUNCTIONS = tuple(sorted({f"math.{n}" for n in dir(math) if id(getattr(math, n)) in _MATH} | {"math.pow"}))

_CONSTRUCTS = {
    "ListComp": "list comprehension",
    "SetComp": "set comprehension",
    "DictComp": "dict comprehension",
    "GeneratorExp": "generator expression",
    "List": "list",
    "Dict": "dict",
    "Set": "set",
    "Tuple": "tuple",
    "Lambda": "lambda",
    "JoinedStr": "f-string",
    "FormattedValue": "f-string",
    "Starred": "starred expression",
    "NamedExpr": "assignment expression (:=)",
    "Await": "await",
    "Yield": "yield",
    "YieldFrom": "yield from",
    "Slice": "slice",
    "Raise": "raise",
    "Try": "try",
    "TryStar": "try",
    "With": "with",
    "AsyncWith": "async with",
    "Assert": "assert",
    "Import": "import",
    "ImportFrom": "import",
    "Global": "global statement",
    "Nonlocal": "nonlocal statement",
    "Delete": "del",
    "FunctionDef": "nested function",
    "AsyncFunctionDef": "nested function",
    "ClassDef": "class definition",
    "Match": "match",
    "AsyncFor": "async for",
    "Attribute": "attribute",
    "Subscript": "subscript",
    "Call": "call",
    "BitAnd": "operator &",
    "BitOr": "operator |",
    "BitXor": "operator ^",
    "LShift": "operator <<",
    "RShift": "operator >>",
    "MatMult": "operator @",
    "Invert": "operator ~",
    "Is": "operator is",
    "IsNot": "operator is not",
    "In": "operator in",
    "NotIn": "operator not in",
}

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*"}
_CMPOPS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}


def _unify(*types: str) -> str:
    return "double" if "double" in types else ("int" if "int" in types else "bool")


def _num_literal(value: Any) -> tuple[str, str] | None:
    """C literal and type of a Python number, or None."""
    if isinstance(value, (bool, np.bool_)):
        return ("1" if value else "0"), "bool"
    if isinstance(value, (int, np.integer)):
        v = int(value)
        if not -(2**63) < v < 2**63:
            return None
        text = str(abs(v)) + ("LL" if abs(v) >= 2**31 else "")
        return (f"(-{text})" if v < 0 else text), "int"
    if isinstance(value, (float, np.floating)):
        x = float(value)
        if math.isnan(x):
            return "NAN", "double"
        if math.isinf(x):
            return ("INFINITY" if x > 0 else "(-INFINITY)"), "double"
        text = repr(x)  # shortest round-trip repr: exact in C too
        if "." not in text and "e" not in text:
            text += ".0"
        return (f"({text})" if text.startswith("-") else text), "double"
    return None


def _module_tail(func: Callable) -> str:
    mod = (getattr(func, "__module__", None) or "mod").rsplit(".", 1)[-1].lstrip("_") or "mod"
    return _c_ident(mod)


def _c_ident(name: str) -> str:
    out = []
    for ch in name:
        out.append(ch if (ch.isascii() and (ch.isalnum() or ch == "_")) else f"_u{ord(ch):04x}")
    return "".join(out)


def _py_function(obj: Any) -> Callable | None:
    f = getattr(obj, "py_func", obj)
    return f if inspect.isfunction(f) else None


# --------------------------------------------------------------------------- translation records


@dataclass
class CParam:
    """One Python parameter: ``kind`` is "double" or "array"; arrays may carry a length."""

    name: str
    c_name: str
    kind: str = "double"
    len_name: str | None = None
    writable: bool = False

    def c_decl(self) -> str:
        if self.kind == "double":
            return f"double {self.c_name}"
        decl = f"{'' if self.writable else 'const '}double *{self.c_name}"
        return decl + (f", long long {self.len_name}" if self.len_name else "")


@dataclass
class CFunction:
    """A translated function: ``n_out`` is 0 for a ``double`` return, else the tuple length."""

    py_func: Callable
    c_name: str
    params: list[CParam]
    n_out: int
    body: list[str]
    out_name: str = "out"
    entry: bool = False
    helpers: set[str] = field(default_factory=set)

    @property
    def prototype(self) -> str:
        args = [p.c_decl() for p in self.params]
        if self.n_out:
            args.append(f"double *{self.out_name}")
        ret = "void" if self.n_out else "double"
        return f"{'' if self.entry else 'static inline '}{ret} {self.c_name}({', '.join(args) or 'void'})"

    def code(self) -> str:
        return self.prototype + "\n{\n" + "\n".join(self.body) + "\n}\n"


class _Unit:
    """One translation unit: functions by identity, in callee-first order."""

    def __init__(self) -> None:
        self.funcs: dict[int, CFunction] = {}
        self.order: list[CFunction] = []
        self.active: list[Callable] = []
        self.names: set[str] = set()

    def function(self, obj: Any, arrays: Iterable[str] = (), name: str | None = None, site: str = "") -> CFunction:
        f = _py_function(obj)
        if f is None:
            raise CPrintError(f"{site}cannot translate {obj!r}: not a Python function")
        arrays = frozenset(arrays)
        if f in self.active:
            raise CPrintError(
                f"{site}recursive call of {f.__qualname__} is not supported", f.__qualname__, construct="recursion"
            )
        done = self.funcs.get(id(f))
        if done is not None:
            have = {p.name for p in done.params if p.kind == "array"}
            if not arrays <= have:
                raise CPrintError(
                    f"{site}{f.__qualname__} is called with array arguments in different "
                    f"positions ({sorted(arrays)} vs {sorted(have)})",
                    f.__qualname__,
                )
            if name is not None and name != done.c_name:
                raise CPrintError(f"{f.__qualname__} is already printed as {done.c_name}")
            return done
        c_name = name or f"{_module_tail(f)}__{_c_ident(f.__name__)}"
        base, k = c_name, 1
        while c_name in self.names or c_name in _C_KEYWORDS or c_name in _MATH_H_NAMES or c_name in _HELPERS:
            k += 1
            c_name = f"{base}_{k}"
        self.names.add(c_name)
        self.active.append(f)
        try:
            cf = _FunctionPrinter(self, f, arrays, c_name).run()
        finally:
            self.active.pop()
        self.funcs[id(f)] = cf
        self.order.append(cf)
        return cf


class _FunctionPrinter:
    def __init__(self, unit: _Unit, func: Callable, arrays: frozenset[str], c_name: str) -> None:
        self.unit, self.func, self.c_name = unit, func, c_name
        self.qualname = f"{func.__module__}.{func.__qualname__}"
        try:
            lines, self.first_line = inspect.getsourcelines(func)
        except (OSError, TypeError) as exc:
            raise CPrintError(f"{self.qualname}: source not available ({exc})", self.qualname) from None
        src = textwrap.dedent("".join(lines))
        try:
            tree = ast.parse(src)
        except SyntaxError as exc:
            raise CPrintError(f"{self.qualname}: cannot parse its source ({exc.msg})", self.qualname) from None
        node = tree.body[0] if tree.body else None
        if not isinstance(node, ast.FunctionDef):
            raise CPrintError(
                f"{self.qualname}, line {self.first_line}: unsupported construct: "
                "only def functions can be translated (not lambdas)",
                self.qualname,
                self.first_line,
                "lambda",
            )
        self.node = node
        self.helpers: set[str] = set()
        self.requested_arrays = arrays
        closure = inspect.getclosurevars(func) if func.__closure__ else None
        self.nonlocals = dict(closure.nonlocals) if closure else {}
        self.globals = func.__globals__
        b = self.globals.get("__builtins__", builtins)
        self.builtins = b if isinstance(b, dict) else vars(b)

    # ---- errors
    def err(self, node: ast.AST | None, what: str, construct: str = "") -> CPrintError:
        line = self.first_line + getattr(node, "lineno", 1) - 1 if node is not None else self.first_line
        snippet = ""
        if node is not None and not isinstance(node, ast.stmt):
            try:
                snippet = ast.unparse(node)
            except Exception:  # pragma: no cover - unparse is total on parsed trees
                snippet = ""
            snippet = f" `{snippet[:60]}`" if snippet else ""
        return CPrintError(f"{self.qualname}, line {line}: {what}{snippet}", self.qualname, line, construct or what)

    def unsupported(self, node: ast.AST, construct: str | None = None) -> CPrintError:
        c = construct or _CONSTRUCTS.get(type(node).__name__, type(node).__name__)
        return self.err(node, f"unsupported construct: {c}", c)

    # ---- driver
    def run(self) -> CFunction:
        fn = self.node
        a = fn.args
        if a.vararg or a.kwarg or a.kwonlyargs:
            raise self.err(fn, "unsupported construct: *args, **kwargs or keyword-only parameters", "parameters")
        args = a.posonlyargs + a.args
        self.param_names = [x.arg for x in args]
        annotated = {x.arg for x in args if x.annotation is not None and _is_array_annotation(x.annotation)}
        unknown = self.requested_arrays - set(self.param_names)
        if unknown:
            raise self.err(fn, f"arrays= names {sorted(unknown)} that are not parameters", "arrays")
        self.arrays = set(self.requested_arrays | annotated)
        self.local_names = self._collect_locals(fn)
        self.array_len: set[str] = set()
        self.array_write: set[str] = set()
        self._scan(fn)
        self.tuple_locals = self._tuple_locals(fn)
        # names
        reserved = _C_KEYWORDS | _MATH_H_NAMES | set(_HELPERS) | self.unit.names
        self.used: set[str] = set()
        self.reserved = reserved
        self.cnames: dict[str, str] = {}
        for n in self.param_names + [n for n in self.local_names if n not in self.param_names]:
            self.cnames[n] = self.fresh(n)
        self.params = []
        for n in self.param_names:
            p = CParam(n, self.cnames[n], "array" if n in self.arrays else "double")
            if n in self.arrays:
                p.writable = n in self.array_write
                if n in self.array_len:
                    p.len_name = self.fresh(f"{n}_len")
            self.params.append(p)
        self.pmap = {p.name: p for p in self.params}
        for n in self.local_names:
            if n in self.arrays:
                raise self.err(
                    self._first_store(n),
                    f"unsupported construct: assignment to array parameter {n}",
                    "array assignment",
                )
        self.n_out = self._return_arity(fn)
        self.out_name = self.fresh("out") if self.n_out else "out"
        self.types = self._infer_types(fn)
        body_stmts = fn.body
        if (
            body_stmts
            and isinstance(body_stmts[0], ast.Expr)
            and isinstance(body_stmts[0].value, ast.Constant)
            and isinstance(body_stmts[0].value.value, str)
        ):
            body_stmts = body_stmts[1:]
        if not self._terminates(body_stmts):
            raise self.err(
                fn.body[-1] if fn.body else fn,
                f"unsupported construct: {fn.name} can reach its end without a return",
                "missing return",
            )
        lines: list[str] = []
        locals_ = [n for n in self.local_names if n not in self.param_names]
        for n in locals_:
            if n in self.tuple_locals:
                lines.append(f"    double {self.cnames[n]}[{self.tuple_locals[n]}];")
            elif self.types[n] == "double":
                lines.append(f"    double {self.cnames[n]} = 0.0;")
            else:
                lines.append(f"    long long {self.cnames[n]} = 0;")
        for s in body_stmts:
            lines += self.stmt(s, 1)
        return CFunction(self.func, self.c_name, self.params, self.n_out, lines, self.out_name, helpers=self.helpers)

    def fresh(self, base: str) -> str:
        name = _c_ident(base)
        cand = name
        while cand in self.used or cand in self.reserved:
            cand += "_"
        self.used.add(cand)
        return cand

    # ---- analysis
    def _collect_locals(self, fn: ast.FunctionDef) -> list[str]:
        """Every name the function assigns, in source order (Python: local throughout)."""
        names: list[str] = []
        for node in _walk(fn):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)) and node is not fn:
                raise self.unsupported(node)
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store) and node.id not in names:
                names.append(node.id)
        return names

    def _first_store(self, name: str) -> ast.AST:
        for node in ast.walk(self.node):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store) and node.id == name:
                return node
        return self.node

    def is_local(self, name: str) -> bool:
        return name in self.param_names or name in self.local_names

    def resolve(self, node: ast.AST) -> tuple[bool, Any]:
        """(found, object) for a global/closure/builtin Name or Attribute chain."""
        if isinstance(node, ast.Name):
            if self.is_local(node.id):
                return False, None
            for scope in (self.nonlocals, self.globals, self.builtins):
                if node.id in scope:
                    return True, scope[node.id]
            raise self.err(node, f"unknown name {node.id}", "unknown name")
        if isinstance(node, ast.Attribute):
            ok, base = self.resolve(node.value)
            if not ok:
                return False, None
            if not hasattr(base, node.attr):
                raise self.err(node, f"{ast.unparse(node.value)} has no attribute {node.attr}", "attribute")
            return True, getattr(base, node.attr)
        return False, None

    def array_name(self, node: ast.AST) -> str | None:
        if isinstance(node, ast.Name) and node.id in self.arrays:
            return node.id
        return None

    def len_name(self, array: str) -> str:
        """The C name of array parameter ``array``'s length (set wherever :meth:`_scan` saw it read)."""
        name = self.pmap[array].len_name
        assert name is not None, array
        return name

    def _call_target(self, node: ast.Call) -> Any:
        ok, obj = self.resolve(node.func)
        if not ok:
            raise self.err(node, "unsupported construct: call of a local value", "call")
        return obj

    def _scan(self, fn: ast.FunctionDef) -> None:
        """Translate callees (array-ness from the call site) and find array lengths and stores."""
        for node in _walk(fn):
            if isinstance(node, ast.Call):
                obj = self._call_target(node)
                pf = _py_function(obj)
                if pf is not None:
                    callee, bound = self.bind_args(node, pf)
                    arr = {pn for pn, arg in bound.items() if self.array_name(arg)}
                    site = f"{self.qualname}, line {self.first_line + node.lineno - 1}: "
                    cf = self.unit.function(pf, arr, site=site)
                    for p in cf.params:
                        an = self.array_name(bound[p.name])
                        if p.kind == "array" and an is not None:
                            if p.len_name:
                                self.array_len.add(an)
                            if p.writable:
                                self.array_write.add(an)
                elif obj is builtins.len and node.args and (an := self.array_name(node.args[0])):
                    self.array_len.add(an)
            elif (
                isinstance(node, ast.Attribute)
                and (an := self.array_name(node.value))
                and node.attr in ("shape", "size")
            ):
                self.array_len.add(an)
            elif isinstance(node, ast.Subscript) and (an := self.array_name(node.value)):
                idx = _const_int(node.slice)
                if idx is not None and idx < 0:
                    self.array_len.add(an)
                if isinstance(node.ctx, ast.Store):
                    self.array_write.add(an)
            elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Subscript):
                if an := self.array_name(node.target.value):
                    self.array_write.add(an)

    def bind_args(self, node: ast.Call, pf: Callable) -> tuple[Callable, dict[str, ast.AST]]:
        """Map a call's arguments onto the callee's positional parameters (constant defaults filled)."""
        sig = inspect.signature(pf)
        params = list(sig.parameters.values())
        if any(p.kind not in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) for p in params):
            raise self.err(
                node,
                f"unsupported construct: {pf.__qualname__} has *args/**kwargs/keyword-only parameters",
                "parameters",
            )
        if any(isinstance(a, ast.Starred) for a in node.args) or any(k.arg is None for k in node.keywords):
            raise self.unsupported(node, "starred arguments")
        if len(node.args) > len(params):
            raise self.err(node, f"{pf.__qualname__} takes {len(params)} arguments, {len(node.args)} given", "call")
        bound: dict[str, ast.AST] = {}
        for p, a in zip(params, node.args):
            bound[p.name] = a
        for k in node.keywords:
            if k.arg is None or k.arg not in sig.parameters or k.arg in bound:  # (None refused above)
                raise self.err(node, f"bad keyword argument {k.arg} for {pf.__qualname__}", "call")
            bound[k.arg] = k.value
        for p in params:
            if p.name not in bound:
                if p.default is inspect.Parameter.empty or _num_literal(p.default) is None:
                    raise self.err(node, f"missing argument {p.name} for {pf.__qualname__}", "call")
                bound[p.name] = ast.Constant(p.default)
        return pf, bound

    def _return_arity(self, fn: ast.FunctionDef) -> int:
        arity: int | None = None
        for node in ast.walk(fn):
            if not isinstance(node, ast.Return):
                continue
            if node.value is None:
                raise self.err(node, "unsupported construct: return without a value", "bare return")
            v = node.value
            if isinstance(v, ast.Tuple):
                n = len(v.elts)
                if any(isinstance(e, ast.Starred) for e in v.elts) or n == 0:
                    raise self.unsupported(v)
            elif isinstance(v, ast.Call) and (pf := _py_function(self._call_target(v))) is not None:
                n = self.unit.funcs[id(pf)].n_out
            else:
                n = 0
            if arity is not None and n != arity:
                raise self.err(node, "unsupported construct: returns of different lengths", "mixed returns")
            arity = n
        if arity is None:
            raise self.err(fn, f"unsupported construct: {fn.name} never returns a value", "missing return")
        return arity

    def _terminates(self, stmts: list[ast.stmt]) -> bool:
        if not stmts:
            return False
        last = stmts[-1]
        if isinstance(last, ast.Return):
            return True
        if isinstance(last, ast.If):
            return self._terminates(last.body) and self._terminates(last.orelse)
        if isinstance(last, ast.While) and isinstance(last.test, ast.Constant) and last.test.value is True:
            return not any(isinstance(n, ast.Break) for n in ast.walk(last))
        return False

    def _tuple_locals(self, fn: ast.FunctionDef) -> dict[str, int]:
        """Locals assigned the result of a tuple-returning call (``e = f(...)`` then ``e[0]``):
        a ``double e[n]`` array, read only by constant indices."""
        out: dict[str, int] = {}
        plain: set[str] = set()
        for node in ast.walk(fn):
            if isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                value = node.value
                n_out = 0
                if isinstance(value, ast.Call):
                    pf = _py_function(self._call_target(value))
                    if pf is not None:
                        n_out = self.unit.funcs[id(pf)].n_out
                for t in targets:
                    if isinstance(t, ast.Name):
                        if n_out:
                            if out.get(t.id, n_out) != n_out:
                                raise self.err(
                                    node,
                                    f"unsupported construct: {t.id} holds tuples of different lengths",
                                    "tuple local",
                                )
                            out[t.id] = n_out
                        else:
                            plain.add(t.id)
            elif isinstance(node, (ast.AugAssign, ast.For)) and isinstance(node.target, ast.Name):
                plain.add(node.target.id)
        both = (set(out) & plain) | (set(out) & set(self.param_names))
        if both:
            name = sorted(both)[0]
            raise self.err(
                self._first_store(name), f"unsupported construct: {name} holds a tuple and a number", "tuple local"
            )
        return out

    def _infer_types(self, fn: ast.FunctionDef) -> dict[str, str]:
        """Locals are integer unless some assignment gives them a float (numba unifies to float64)."""
        self.types = {n: "int" for n in self.local_names if n not in self.param_names}
        for n in self.param_names:
            self.types[n] = "double"
        while True:
            changed = False
            for node in ast.walk(fn):
                for name, ty in self._assigned_types(node):
                    if name in self.param_names:
                        continue
                    if ty == "double" and self.types[name] != "double":
                        self.types[name] = "double"
                        changed = True
            if not changed:
                return self.types

    def _assigned_types(self, node: ast.AST) -> list[tuple[str, str]]:
        out: list[tuple[str, str]] = []
        if isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            if node.value is None:
                return out
            for t in targets:
                if isinstance(t, ast.Name) and t.id in self.tuple_locals:
                    continue
                if isinstance(t, ast.Name):
                    out.append((t.id, self.expr(node.value)[1]))
                elif isinstance(t, ast.Tuple):
                    if isinstance(node.value, ast.Tuple) and len(node.value.elts) == len(t.elts):
                        for e, v in zip(t.elts, node.value.elts):
                            if isinstance(e, ast.Name):
                                out.append((e.id, self.expr(v)[1]))
                    else:
                        out += [(e.id, "double") for e in t.elts if isinstance(e, ast.Name)]
        elif isinstance(node, ast.AugAssign) and isinstance(node.target, ast.Name):
            value = ast.copy_location(ast.BinOp(_load(node.target), node.op, node.value), node)
            ty = self.binop(value, node)[1]
            out.append((node.target.id, ty))
        elif isinstance(node, ast.For) and isinstance(node.target, ast.Name):
            out.append((node.target.id, "int"))
        return out

    # ---- statements
    def stmt(self, s: ast.stmt, depth: int) -> list[str]:
        ind = "    " * depth
        if isinstance(s, (ast.Assign, ast.AnnAssign)):
            return [ind + line for line in self.assign(s)]
        if isinstance(s, ast.AugAssign):
            value = ast.BinOp(_load(s.target), s.op, s.value)
            ast.copy_location(value, s)
            code, _ = self.binop(value, s)
            return [ind + self.store(s.target, code) + ";"]
        if isinstance(s, ast.If):
            out = [f"{ind}if ({self.cond(s.test)}) {{"]
            for b in s.body:
                out += self.stmt(b, depth + 1)
            orelse = s.orelse
            while len(orelse) == 1 and isinstance(orelse[0], ast.If):
                out.append(f"{ind}}} else if ({self.cond(orelse[0].test)}) {{")
                for b in orelse[0].body:
                    out += self.stmt(b, depth + 1)
                orelse = orelse[0].orelse
            if orelse:
                out.append(f"{ind}}} else {{")
                for b in orelse:
                    out += self.stmt(b, depth + 1)
            out.append(ind + "}")
            return out
        if isinstance(s, ast.For):
            return self.for_range(s, depth)
        if isinstance(s, ast.While):
            if s.orelse:
                raise self.unsupported(s, "while ... else")
            out = [f"{ind}while ({self.cond(s.test)}) {{"]
            for b in s.body:
                out += self.stmt(b, depth + 1)
            return out + [ind + "}"]
        if isinstance(s, ast.Break):
            return [ind + "break;"]
        if isinstance(s, ast.Continue):
            return [ind + "continue;"]
        if isinstance(s, ast.Pass):
            return [ind + ";"]
        if isinstance(s, ast.Return):
            return [ind + line for line in self.ret(s)]
        if isinstance(s, ast.Expr):
            if isinstance(s.value, ast.Call):
                pf = _py_function(self._call_target(s.value))
                if pf is not None and self.unit.funcs[id(pf)].n_out:
                    raise self.err(s.value, "unsupported construct: discarded tuple result", "call statement")
                return [f"{ind}(void)({self.expr(s.value)[0]});"]
            if isinstance(s.value, ast.Constant) and isinstance(s.value.value, str):
                raise self.err(s, "unsupported construct: string constant", "string constant")
            raise self.unsupported(s, "expression statement")
        raise self.unsupported(s)

    def store(self, target: ast.AST, code: str) -> str:
        if isinstance(target, ast.Name):
            if target.id in self.arrays:
                raise self.err(target, "unsupported construct: assignment to an array parameter", "array assignment")
            return f"{self.cnames[target.id]} = {code}"
        if isinstance(target, ast.Subscript) and self.array_name(target.value):
            return f"{self.subscript(target)[0]} = {code}"
        raise self.unsupported(target, f"assignment target {type(target).__name__}")

    def assign(self, s: ast.Assign | ast.AnnAssign) -> list[str]:
        if isinstance(s, ast.AnnAssign):
            if s.value is None:
                return []
            targets: list[ast.expr] = [s.target]
        else:
            targets = s.targets
        value = s.value
        assert value is not None  # a bare annotation returned above
        out: list[str] = []
        first, rest = targets[0], targets[1:]
        if isinstance(first, ast.Tuple):
            out += self.unpack(first, value, s)
        elif isinstance(first, ast.Name) and first.id in self.tuple_locals:
            if rest:
                raise self.unsupported(rest[0], "chained tuple assignment")
            # a tuple local only ever holds the result of a tuple-returning call (_tuple_locals)
            assert isinstance(value, ast.Call)
            pf = _py_function(self._call_target(value))
            assert pf is not None
            return [f"{self.call_user(value, pf, extra=self.cnames[first.id])};"]
        else:
            out.append(self.store(first, self.expr(value)[0]) + ";")
        for t in rest:  # a = b = x: assign left to right from the first target
            if isinstance(t, ast.Tuple) or isinstance(first, ast.Tuple):
                raise self.unsupported(t, "chained tuple assignment")
            out.append(self.store(t, self.expr(_load(first))[0]) + ";")
        return out

    def unpack(self, target: ast.Tuple, value: ast.AST, s: ast.stmt) -> list[str]:
        names = target.elts
        if any(isinstance(e, ast.Starred) for e in names):
            raise self.unsupported(target, "starred assignment")
        if isinstance(value, ast.Tuple):
            if len(value.elts) != len(names):
                raise self.err(s, "unsupported construct: tuple assignment of different lengths", "tuple assignment")
            temps, out = [], ["{"]
            for v in value.elts:
                code, ty = self.expr(v)
                t = self.fresh("tmp")
                temps.append(t)
                out.append(f"    {'double' if ty == 'double' else 'long long'} {t} = {code};")
            for e, t in zip(names, temps):
                out.append("    " + self.store(e, t) + ";")
            return out + ["}"]
        if isinstance(value, ast.Call):
            pf = _py_function(self._call_target(value))
            if pf is not None:
                cf = self.unit.funcs[id(pf)]
                if cf.n_out != len(names):
                    raise self.err(
                        s,
                        f"unsupported construct: unpacking {len(names)} names from "
                        f"{pf.__qualname__}, which returns {cf.n_out or 'a scalar'}",
                        "tuple assignment",
                    )
                t = self.fresh("res")
                out = ["{", f"    double {t}[{cf.n_out}];", f"    {self.call_user(value, pf, extra=t)};"]
                for i, e in enumerate(names):
                    out.append("    " + self.store(e, f"{t}[{i}]") + ";")
                return out + ["}"]
        raise self.err(
            s,
            "unsupported construct: tuple assignment from something other than a tuple or a tuple-returning call",
            "tuple assignment",
        )

    def ret(self, s: ast.Return) -> list[str]:
        v = s.value
        assert v is not None  # a bare return is refused by _return_arity
        if self.n_out == 0:
            code, ty = self.expr(v)
            return [f"return {code};"]
        if isinstance(v, ast.Tuple):
            out = []
            temps = []
            for e in v.elts:
                code, ty = self.expr(e)
                temps.append(code)
            for i, code in enumerate(temps):
                out.append(f"{self.out_name}[{i}] = {code};")
            return out + ["return;"]
        # with n_out > 0, every return is a tuple or a tuple-returning call (_return_arity)
        assert isinstance(v, ast.Call)
        pf = _py_function(self._call_target(v))
        assert pf is not None
        return [f"{self.call_user(v, pf, extra=self.out_name)};", "return;"]

    def for_range(self, s: ast.For, depth: int) -> list[str]:
        ind = "    " * depth
        if s.orelse:
            raise self.unsupported(s, "for ... else")
        if not isinstance(s.target, ast.Name):
            raise self.unsupported(s.target, "for loop target other than a name")
        it = s.iter
        obj = None
        if isinstance(it, ast.Call):
            obj = self._call_target(it)
        if not (
            isinstance(it, ast.Call)
            and (obj is range or getattr(obj, "__name__", "") == "prange")
            and not it.keywords
            and 1 <= len(it.args) <= 3
        ):
            raise self.unsupported(it, "for loop over something other than range(...)")
        args = [self.int_expr(a) for a in it.args]
        start, stop, step = (["0"] + args + ["1"])[:3] if len(args) == 1 else (args + ["1"])[:3]
        k, stop_v = self.fresh("k"), self.fresh("stop")
        out = [ind + "{", f"{ind}    const long long {stop_v} = {stop};"]
        step_c = _const_int(it.args[2]) if len(args) == 3 else 1
        if step_c is not None:
            if step_c == 0:
                raise self.err(it, "range() step must not be zero", "range")
            cond = f"{k} {'<' if step_c > 0 else '>'} {stop_v}"
            incr = f"{k} += {step_c}" if step_c != 1 else f"++{k}"
        else:
            step_v = self.fresh("step")
            out.append(f"{ind}    const long long {step_v} = {step};")
            cond = f"({step_v} > 0 ? {k} < {stop_v} : {k} > {stop_v})"
            incr = f"{k} += {step_v}"
        out.append(f"{ind}    for (long long {k} = {start}; {cond}; {incr}) {{")
        out.append(f"{ind}        {self.store(s.target, k)};")
        for b in s.body:
            out += self.stmt(b, depth + 2)
        return out + [ind + "    }", ind + "}"]

    # ---- expressions: (code, type) with type in {"double", "int", "bool"}
    def int_expr(self, node: ast.AST) -> str:
        code, ty = self.expr(node)
        return code if ty != "double" else f"((long long)({code}))"

    def cond(self, node: ast.AST) -> str:
        if isinstance(node, ast.BoolOp):
            op = " && " if isinstance(node.op, ast.And) else " || "
            return "(" + op.join(self.cond(v) for v in node.values) + ")"
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.Not):
            return f"(!{self.cond(node.operand)})"
        return self.expr(node)[0]

    def expr(self, node: ast.AST) -> tuple[str, str]:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, str):
                raise self.err(node, "unsupported construct: string constant", "string constant")
            lit = _num_literal(node.value)
            if lit is None:
                raise self.unsupported(node, f"constant {node.value!r}")
            return lit
        if isinstance(node, ast.Name):
            if self.is_local(node.id):
                if node.id in self.arrays:
                    raise self.err(node, "unsupported construct: array used as a value", "array value")
                if node.id in self.tuple_locals:
                    raise self.err(
                        node, "unsupported construct: tuple used as a value (index it with a constant)", "tuple value"
                    )
                return self.cnames[node.id], self.types.get(node.id, "double")
            return self.global_value(node)
        if isinstance(node, ast.Attribute):
            if (an := self.array_name(node.value)) and node.attr == "size":
                return self.len_name(an), "int"
            return self.global_value(node)
        if isinstance(node, ast.Subscript):
            return self.subscript(node)
        if isinstance(node, ast.BinOp):
            return self.binop(node, node)
        if isinstance(node, ast.UnaryOp):
            code, ty = self.expr(node.operand)
            if isinstance(node.op, ast.USub):
                return f"(-{code})", ("int" if ty == "bool" else ty)
            if isinstance(node.op, ast.UAdd):
                return f"(+{code})", ("int" if ty == "bool" else ty)
            if isinstance(node.op, ast.Not):
                return f"(!{code})", "bool"
            raise self.unsupported(node, _CONSTRUCTS.get(type(node.op).__name__))
        if isinstance(node, ast.Compare):
            parts = []
            left = self.expr(node.left)[0]
            for op, right_node in zip(node.ops, node.comparators):
                if type(op) not in _CMPOPS:
                    raise self.unsupported(node, _CONSTRUCTS.get(type(op).__name__))
                right = self.expr(right_node)[0]
                parts.append(f"({left} {_CMPOPS[type(op)]} {right})")
                left = right
            return (parts[0] if len(parts) == 1 else "(" + " && ".join(parts) + ")"), "bool"
        if isinstance(node, ast.BoolOp):
            vals = [self.expr(v) for v in node.values]
            if all(t == "bool" for _, t in vals):
                sep = " && " if isinstance(node.op, ast.And) else " || "
                return "(" + sep.join(c for c, _ in vals) + ")", "bool"
            code = vals[0][0]  # Python value semantics: a and b -> b if a else a
            for c, _ in vals[1:]:
                code = f"({code} ? {c} : {code})" if isinstance(node.op, ast.And) else f"({code} ? {code} : {c})"
            return code, _unify(*(t for _, t in vals))
        if isinstance(node, ast.IfExp):
            a, ta = self.expr(node.body)
            b, tb = self.expr(node.orelse)
            return f"({self.cond(node.test)} ? {a} : {b})", _unify(ta, tb)
        if isinstance(node, ast.Call):
            return self.call(node)
        raise self.unsupported(node)

    def global_value(self, node: ast.AST) -> tuple[str, str]:
        ok, obj = self.resolve(node)
        if not ok:
            raise self.unsupported(node)
        lit = _num_literal(obj)
        if lit is None:
            raise self.err(
                node, f"unsupported construct: global of type {type(obj).__name__} used as a value", "global value"
            )
        return lit

    def subscript(self, node: ast.Subscript) -> tuple[str, str]:
        v = node.value
        if isinstance(v, ast.Name) and v.id in getattr(self, "tuple_locals", {}) and self.is_local(v.id):
            n = self.tuple_locals[v.id]
            c = _const_int(node.slice)
            if c is None or not -n <= c < n:
                raise self.err(
                    node,
                    "unsupported construct: tuple indexed by something other than a constant in range",
                    "subscript",
                )
            return f"{self.cnames[v.id]}[{c % n}]", "double"
        if isinstance(v, ast.Attribute) and (an := self.array_name(v.value)) and v.attr == "shape":
            if _const_int(node.slice) not in (0, -1):
                raise self.err(node, "unsupported construct: shape of a dimension other than the first", "shape")
            return self.len_name(an), "int"
        an = self.array_name(v)
        if an is not None:
            if isinstance(node.slice, (ast.Slice, ast.Tuple)):
                raise self.unsupported(node.slice, "slice or multi-dimensional index")
            c = _const_int(node.slice)
            p = self.pmap[an]
            if c is not None:
                idx = str(c) if c >= 0 else f"({p.len_name} - {-c})"
            else:
                idx = self.int_expr(node.slice)
            return f"{p.c_name}[{idx}]", "double"
        ok, obj = self.resolve(v)
        if ok and isinstance(obj, tuple):
            c = _const_int(node.slice)
            lit = _num_literal(obj[c]) if c is not None and -len(obj) <= c < len(obj) else None
            if lit is None:
                raise self.err(
                    node,
                    "unsupported construct: global tuple indexed by something other than a constant in range",
                    "subscript",
                )
            return lit
        raise self.unsupported(node, "subscript of something other than an array parameter")

    def binop(self, node: ast.BinOp, where: ast.AST) -> tuple[str, str]:
        op = type(node.op)
        if op is ast.Pow:
            return self.power(node.left, node.right)
        lc, lt = self.expr(node.left)
        rc, rt = self.expr(node.right)
        both_int = lt != "double" and rt != "double"
        if op in _BINOPS:
            return f"({lc} {_BINOPS[op]} {rc})", ("int" if both_int else "double")
        if op is ast.Div:
            if both_int:
                return f"((double)({lc}) / (double)({rc}))", "double"
            return f"({lc} / {rc})", "double"
        if op is ast.FloorDiv:
            h = "hr_ifloordiv" if both_int else "hr_floordiv"
            self.helpers.add(h)
            return f"{h}({lc}, {rc})", ("int" if both_int else "double")
        if op is ast.Mod:
            h = "hr_imod" if both_int else "hr_fmod"
            self.helpers.add(h)
            return f"{h}({lc}, {rc})", ("int" if both_int else "double")
        raise self.unsupported(where, _CONSTRUCTS.get(op.__name__, op.__name__))

    def const_float(self, node: ast.AST) -> float | None:
        """The value of a numeric constant (literal, signed literal or frozen global), else None."""
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = self.const_float(node.operand)
            return None if v is None else (-v if isinstance(node.op, ast.USub) else v)
        value: Any
        if isinstance(node, ast.Constant):
            value = node.value
        elif isinstance(node, (ast.Name, ast.Attribute)):
            try:
                ok, value = self.resolve(node)
            except CPrintError:
                return None
            if not ok:
                return None
        else:
            return None
        ok_type = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
        return float(value) if ok_type else None

    def power(self, left: ast.AST, right: ast.AST, result_int: bool = True) -> tuple[str, str]:
        """``**`` as numba compiles it: integer exponents by square-and-multiply, float ones through
        llvm.pow, which LLVM rewrites for constant operands (x**0.5 -> sqrt, 2**z -> exp2, ...)."""
        lc, lt = self.expr(left)
        rc, rt = self.expr(right)
        if rt != "double" and lt != "double" and result_int:
            return self.helper("hr_ipowi", lc, rc), "int"
        if lt != "double":
            lc = f"((double)({lc}))"
        if rt != "double":
            if _const_int(right) == 2 and isinstance(left, (ast.Name, ast.Constant)):
                return f"({lc} * {lc})", "double"  # what square-and-multiply gives for x**2
            return self.helper("hr_powi", lc, rc), "double"
        e, c = self.const_float(right), self.const_float(left)
        if e is not None:
            if e == 0.0:
                return "1.0", "double"
            if e == 1.0:
                return lc, "double"
            if e == 2.0:
                simple = isinstance(left, (ast.Name, ast.Constant))
                return (f"({lc} * {lc})" if simple else self.helper("hr_sq", lc)), "double"
            if e == -1.0:
                return f"(1.0 / {lc})", "double"
            if e == 0.5:
                return self.helper("hr_sqrt_pow", lc), "double"
        if c is not None:
            if c == 1.0:
                return "1.0", "double"
            m, k = math.frexp(c)
            if m == 0.5 and k - 1 != 0 and abs(k - 1) <= 62:  # c = 2**n: exp2(n z)
                n = k - 1
                return (f"exp2({rc})" if n == 1 else f"exp2(({rc} * {float(n)!r}))"), "double"
        return f"pow({lc}, {rc})", "double"

    def call(self, node: ast.Call) -> tuple[str, str]:
        obj = self._call_target(node)
        pf = _py_function(obj)
        if pf is not None:
            if self.unit.funcs[id(pf)].n_out:
                raise self.err(node, "unsupported construct: tuple-returning call used as a value", "tuple value")
            return self.call_user(node, pf), "double"
        if node.keywords:
            raise self.unsupported(node, "keyword arguments to a builtin")
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise self.unsupported(node, "starred arguments")
        if obj is builtins.len:
            if len(node.args) == 1 and (an := self.array_name(node.args[0])):
                return self.len_name(an), "int"
            raise self.err(node, "unsupported construct: len() of something other than an array parameter", "len")
        args = [self.expr(a) for a in node.args]
        n = len(args)
        fname = getattr(obj, "__name__", repr(obj))
        if obj is builtins.min or obj is builtins.max:
            if n < 2:
                raise self.err(node, f"unsupported construct: {fname}() needs two or more scalar arguments", fname)
            ty = _unify(*(t for _, t in args))
            h = ("hr_i" if ty != "double" else "hr_") + fname
            self.helpers.add(h)
            code = args[0][0]
            for c, _ in args[1:]:
                code = f"{h}({code}, {c})"
            return code, ("int" if ty != "double" else "double")
        if obj in (builtins.abs, np.abs) and n == 1:
            if args[0][1] == "double":
                return f"fabs({args[0][0]})", "double"
            return self.helper("hr_iabs", args[0][0]), "int"
        if obj is builtins.float and n == 1:
            return f"((double)({args[0][0]}))", "double"
        if obj is builtins.int and n == 1:
            return (f"((long long)({args[0][0]}))", "int")
        if obj is builtins.bool and n == 1:
            return f"({args[0][0]} != 0)", "bool"
        if obj is builtins.round and n == 1:
            return (f"((long long)nearbyint({args[0][0]}))" if args[0][1] == "double" else args[0][0]), "int"
        if obj is math.pow and n == 2 and not node.keywords:
            return self.power(node.args[0], node.args[1], result_int=False)
        if obj is math.log and n == 2:
            return f"(log({args[0][0]}) / log({args[1][0]}))", "double"
        entry = _MATH.get(id(obj))
        if entry is not None:
            template, rtype, nargs = entry
            if n != nargs:
                raise self.err(node, f"{fname}() takes {nargs} argument(s), {n} given", fname)
            return template.format(*(c for c, _ in args)), rtype
        raise self.err(
            node,
            f"unsupported construct: call of {getattr(obj, '__module__', '') or ''}"
            f"{'.' if getattr(obj, '__module__', None) else ''}{fname}",
            "call",
        )

    def helper(self, name: str, *args: str) -> str:
        self.helpers.add(name)
        return f"{name}({', '.join(args)})"

    def call_user(self, node: ast.Call, pf: Callable, extra: str | None = None) -> str:
        _, bound = self.bind_args(node, pf)
        cf = self.unit.funcs[id(pf)]
        parts = []
        for p in cf.params:
            arg = bound[p.name]
            if p.kind == "array":
                an = self.array_name(arg)
                if an is None:
                    raise self.err(
                        arg, f"unsupported construct: {pf.__qualname__} expects an array for {p.name}", "array argument"
                    )
                mine = self.pmap[an]
                if p.writable and not mine.writable:
                    raise self.err(arg, "writable array passed from a read-only one", "array argument")
                parts.append(mine.c_name)
                if p.len_name:
                    parts.append(self.len_name(an))
            else:
                if self.array_name(arg):
                    raise self.err(arg, f"unsupported construct: array passed for scalar {p.name}", "array argument")
                parts.append(self.expr(arg)[0])
        if extra:
            parts.append(extra)
        return f"{cf.c_name}({', '.join(parts)})"


def _walk(node: ast.AST) -> Iterable[ast.AST]:
    """Pre-order, source-order walk (callees get printed in reading order)."""
    yield node
    for child in ast.iter_child_nodes(node):
        yield from _walk(child)


def _is_array_annotation(node: ast.AST) -> bool:
    text = ast.unparse(node).replace(" ", "").strip("'\"")
    return text.split("[", 1)[0].rsplit(".", 1)[-1] in ("ndarray", "NDArray")


def _const_int(node: ast.AST) -> int | None:
    if isinstance(node, ast.Constant) and type(node.value) is int:
        return node.value
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _const_int(node.operand)
        if v is not None:
            return -v if isinstance(node.op, ast.USub) else v
    return None


def _load(target: ast.expr) -> ast.expr:
    """The Load-context twin of an assignment target."""
    if isinstance(target, ast.Name):
        return ast.copy_location(ast.Name(target.id, ast.Load()), target)
    if isinstance(target, ast.Subscript):
        return ast.copy_location(ast.Subscript(target.value, target.slice, ast.Load()), target)
    return target


# --------------------------------------------------------------------------- public API


def translate(entry: Any, *, name: str | None = None, arrays: Iterable[str] = ()) -> list[CFunction]:
    """Translate ``entry`` (or a list of entries) and its callees: CFunctions, callees first."""
    entries = list(entry) if isinstance(entry, (list, tuple)) else [entry]
    if name is not None and (len(entries) != 1 or not (name.isascii() and name.isidentifier())):
        raise ValueError("name= needs a single entry and a C identifier")
    arrays = set(arrays)
    seen: set[str] = set()
    unit = _Unit()
    for e in entries:
        f = _py_function(e)
        params = set(inspect.signature(f).parameters) if f is not None else set()
        seen |= arrays & params
        unit.function(e, arrays & params, name=name).entry = True
    if arrays - seen:
        raise CPrintError(f"arrays= names {sorted(arrays - seen)} that are no entry's parameters")
    return unit.order


def c_source(entry: Any, *, name: str | None = None, header: bool = True, arrays: Iterable[str] = ()) -> str:
    """C99 source of ``entry`` (function, dispatcher or list of them) and everything it calls.

    Entries have external linkage (named ``name`` or ``<module_tail>__<func>``); callees are
    ``static inline``.  ``header=False`` leaves out the includes and helpers (see ``c_prelude``).
    """
    funcs = translate(entry, name=name, arrays=arrays)
    entries = [f for f in funcs if f.entry]
    parts = []
    if header:
        names = [f"{f.py_func.__module__}.{f.py_func.__qualname__}" for f in entries]
        what = ", ".join(names[:3]) + (f" and {len(names) - 3} more" if len(names) > 3 else "")
        parts.append(
            f"/* C99 translation of {what} (hydrorig.circuit.cprint).\n"
            "   Compile without -ffast-math and with -ffp-contract=off to keep IEEE semantics. */\n" + _PRELUDE_INCLUDES
        )
        used = set().union(*(f.helpers for f in funcs))
        parts += [_guarded(h) + "\n" for h in _HELPERS if h in used]
    parts += [f.code() for f in funcs]
    return "\n".join(parts)


def _find_compiler() -> str:
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand and shutil.which(cand):
            return shutil.which(cand)  # type: ignore[return-value]
    raise CCompilerError(
        "no C compiler found (looked for $CC, cc, gcc, clang on PATH); install one, e.g. `apt-get install gcc`"
    )


def compile_shared(source: str, path: str | os.PathLike | None = None) -> ctypes.CDLL:
    """Compile ``source`` into a shared library and load it with ctypes.

    ``path`` is the library file (or a directory for it); by default a temporary directory that
    is removed when the library object is collected.  Flags: ``-O2 -shared -fPIC -std=c99
    -ffp-contract=off -lm`` (no fast-math: NaN tests and evaluation order are kept).
    """
    cc = _find_compiler()
    tmp = None
    if path is None:
        tmp = tempfile.mkdtemp(prefix="hr_cprint_")
        lib = Path(tmp) / "kernel.so"
    else:
        lib = Path(path)
        if lib.is_dir():
            lib = lib / "kernel.so"
        lib.parent.mkdir(parents=True, exist_ok=True)
    src = lib.with_suffix(".c")
    src.write_text(source)
    cmd = [cc, "-O2", "-shared", "-fPIC", "-std=c99", "-ffp-contract=off", "-o", str(lib), str(src), "-lm"]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise CCompilerError(f"{' '.join(cmd)} failed:\n{proc.stderr.strip()}")
    handle = ctypes.CDLL(str(lib))
    if tmp is not None:
        weakref.finalize(handle, shutil.rmtree, tmp, True)
    return handle


def bind(lib: ctypes.CDLL, cfunc: CFunction) -> Callable[..., Any]:
    """A Python callable for an entry of ``lib`` with the Python function's arguments.

    Arrays are passed as float64 numpy arrays (lengths filled in; one the kernel writes must be
    C-contiguous float64, written in place); a tuple-returning kernel returns a tuple of floats.
    """
    fn = getattr(lib, cfunc.c_name)
    argtypes: list[Any] = []
    for p in cfunc.params:
        if p.kind == "array":
            argtypes.append(ctypes.POINTER(ctypes.c_double))
            if p.len_name:
                argtypes.append(ctypes.c_longlong)
        else:
            argtypes.append(ctypes.c_double)
    if cfunc.n_out:
        argtypes.append(ctypes.POINTER(ctypes.c_double))
    fn.argtypes = argtypes
    fn.restype = None if cfunc.n_out else ctypes.c_double
    n_out = cfunc.n_out

    def call(*args: Any) -> Any:
        if len(args) != len(cfunc.params):
            raise TypeError(f"{cfunc.c_name} takes {len(cfunc.params)} arguments, {len(args)} given")
        cargs: list[Any] = []
        keep = []
        for p, a in zip(cfunc.params, args):
            if p.kind == "array":
                arr = np.ascontiguousarray(a, dtype=np.float64)
                if p.writable and arr is not a:
                    raise TypeError(f"{p.name} is written to: pass a C-contiguous float64 numpy array")
                keep.append(arr)
                cargs.append(arr.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
                if p.len_name:
                    cargs.append(arr.shape[0])
            else:
                cargs.append(float(a))
        if n_out:
            out = (ctypes.c_double * n_out)()
            fn(*cargs, out)
            return tuple(out)
        return fn(*cargs)

    call.cfunc = cfunc  # type: ignore[attr-defined]
    return call
