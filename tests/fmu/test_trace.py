"""The tracer that turns hydrorig's Python derivations into printable functions: branches both
ways, min/max with Python's order, math and compiled functions, error paths, and the printed C."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydrorig.circuit import cprint
from hydrorig.circuit.codegen import load_module
from hydrorig.components._jit import jit
from hydrorig.fmu import trace as T


class Bad(ValueError):
    pass


@jit
def _scaled(a: float, b: float) -> float:
    return a * math.exp(-b)


def _helper(v):
    return max(v["a"], 1e-3) + min(v["b"], v["c"], 2.0)


def derive(v, opts):
    """A derivation with everything the tracer has to follow."""
    if v["a"] > 10.0:
        raise Bad("a is too large for the valve")
    k = math.sqrt(abs(v["b"])) / v["a"]
    if v["c"] <= 0.0:
        k = -k
    n = int(math.ceil(v["c"] * 3.0))
    return {"k": k + _helper(v), "s": _scaled(v["a"], v["b"]), "n": max(2, n), "const": opts}


def _source(paths, errors):
    src, imp = T.python_source(
        "f",
        ["kv", "out"],
        paths,
        lambda r: [(f"out[{i}]", r[n]) for i, n in enumerate(("k", "s", "n", "const"))],
        errors,
    )
    head = "import math\n" + "".join(f"import {m} as {a}\n" for m, a in imp.items()) + "\n\n"
    return load_module(head + src, "trace_test").f


def _trace():
    T.fresh_session()
    v = {n: T.leaf("kv", i, x) for i, (n, x) in enumerate((("a", 2.0), ("b", 0.5), ("c", 0.25)))}
    return T.explore(lambda: T.traced(derive)(v, 7.0))


def test_every_path_is_explored_and_the_generated_function_agrees():
    paths = _trace()
    assert len(paths) >= 3  # a > 10 (error); c <= 0 or not; the helper's min/max as branches
    assert sum(p.error is not None for p in paths) == 1
    errors: list[str] = []
    f = _source(paths, errors)
    assert errors == ["a is too large for the valve"]
    rng = np.random.default_rng(3)
    for _ in range(200):
        kv = np.array([rng.uniform(-1, 12), rng.uniform(-3, 3), rng.uniform(-2, 2)])
        out = np.zeros(4)
        status = f(kv, out)
        try:
            ref = derive(dict(zip("abc", kv)), 7.0)
        except Bad:
            assert status == 1.0
            continue
        assert status == 0.0
        assert list(out) == [ref["k"], ref["s"], ref["n"], 7.0]


def test_min_and_max_keep_pythons_order_with_nan():
    T.fresh_session()
    a, b = T.leaf("kv", 0, 1.0), T.leaf("kv", 1, 2.0)
    paths = T.explore(lambda: (T._SYM_BUILTINS["max"](a, b), T._SYM_BUILTINS["min"](a, b)))
    src, _ = T.python_source("g", ["kv", "out"], paths, lambda r: [("out[0]", r[0]), ("out[1]", r[1])], [])
    g = load_module("import math\n\n\n" + src, "trace_minmax").g
    for x, y in ((math.nan, 1.0), (1.0, math.nan), (3.0, -1.0)):
        out = np.zeros(2)
        g(np.array([x, y]), out)
        for got, want in zip(out, (max(x, y), min(x, y))):
            assert got == want or (math.isnan(got) and math.isnan(want))


def test_a_value_that_escapes_as_a_number_is_refused():
    T.fresh_session()
    x = T.leaf("kv", 0, 1.0)
    with pytest.raises(T.TraceError):
        T.explore(lambda: float(x) + 1.0)  # float() outside patched code


def test_the_printed_c_agrees_with_the_traced_python():
    try:
        cprint._find_compiler()
    except cprint.CCompilerError as exc:
        pytest.skip(str(exc))
    errors: list[str] = []
    f = _source(_trace(), errors)
    lib = cprint.compile_shared(cprint.c_source(f, name="f", arrays=("kv", "out")))
    fc = cprint.bind(lib, cprint.translate(f, name="f", arrays=("kv", "out"))[-1])
    rng = np.random.default_rng(5)
    for _ in range(100):
        kv = np.array([rng.uniform(-1, 12), rng.uniform(-3, 3), rng.uniform(-2, 2)])
        a, b = np.zeros(4), np.zeros(4)
        assert f(kv, a) == fc(kv, b)
        assert np.array_equal(a, b)
