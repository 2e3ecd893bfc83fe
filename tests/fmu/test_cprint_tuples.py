"""The C printer's tuple locals (``e = f(...)`` of a tuple-returning ``f``, then ``e[0]``), as the
circuit's generated ``after`` uses them for the stored energies the events remove."""

from __future__ import annotations

import numpy as np
import pytest

from hydrorig.circuit import cprint
from hydrorig.components._jit import jit


@jit
def _pair(x: float, y: float) -> tuple[float, float]:
    return 0.5 * x * x, x * y - 1.0


@jit
def uses_tuple_locals(x: float, y: float) -> float:
    before = _pair(x, y)
    after = _pair(y, x)
    after = _pair(after[0], before[-1])
    return (before[0] - after[0]) + (before[1] - after[1])


def test_a_tuple_local_prints_as_an_array_and_equals_numba():
    try:
        cprint._find_compiler()
    except cprint.CCompilerError as exc:
        pytest.skip(str(exc))
    src = cprint.c_source(uses_tuple_locals, name="f")
    assert "double before[2];" in src
    f = cprint.bind(cprint.compile_shared(src), cprint.translate(uses_tuple_locals, name="f")[-1])
    rng = np.random.default_rng(2)
    for x, y in rng.uniform(-3, 3, (50, 2)):
        assert f(x, y) == uses_tuple_locals(x, y)


def _bad_index(x: float) -> float:
    e = _pair(x, x)
    return e[2]


def _mixed(x: float) -> float:
    e = _pair(x, x)
    e = 1.0
    return e


@pytest.mark.parametrize("fn, what", [(_bad_index, "constant in range"), (_mixed, "a tuple and a number")])
def test_a_tuple_local_used_otherwise_is_refused(fn, what):
    with pytest.raises(cprint.CPrintError, match=what):
        cprint.c_source(fn)
