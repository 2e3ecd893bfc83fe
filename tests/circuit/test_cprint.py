"""C printer: component kernels printed as C, compiled, and compared with numba on random inputs."""

from __future__ import annotations

import ctypes
import importlib
import inspect
import math
import pkgutil
import shutil
import zlib

import numpy as np
import pytest
from numba import njit

from hydrorig import components
from hydrorig.circuit import cprint
from hydrorig.circuit.cprint import CCompilerError, CPrintError, bind, c_source, compile_shared, translate
from hydrorig.components import dc_motor, hydraulic_motor, node, pump, relief_valve, ripple, servo_valve, swashplate

HAVE_CC = bool(shutil.which("cc") or shutil.which("gcc"))
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler (cc/gcc) on PATH")
N = 400


def _mixed(rng, n, scale, zeros=0.1, negative=0.3):
    """Magnitudes over three decades around ``scale``, some negative, some exactly zero."""
    x = scale * 10.0 ** rng.uniform(-2.0, 1.0, n)
    x[rng.random(n) < negative] *= -1.0
    x[rng.random(n) < zeros] = 0.0
    return x


def _pos(rng, n, lo, hi):
    return rng.uniform(lo, hi, n)


def _bits(x: float) -> int:
    return int(np.float64(x).view(np.int64))


def _same(c: float, ref: float, rel: float = 1e-12) -> bool:
    if math.isnan(ref) or math.isnan(c):
        return math.isnan(ref) and math.isnan(c)
    return c == ref or abs(c - ref) <= rel * abs(ref)


def _compare(cfn, ref, rows, exact=True):
    """C against the reference on every row: within 1e-12 relative, bit-identical if ``exact``."""
    bad, inexact = [], 0
    for row in rows:
        got, want = cfn(*row), ref(*row)
        got_t = got if isinstance(got, tuple) else (got,)
        want_t = tuple(want) if isinstance(want, tuple) else (want,)
        assert len(got_t) == len(want_t)
        for g, w in zip(got_t, want_t):
            w = float(w)
            if not _same(g, w):
                bad.append((row, g, w))
            elif not (math.isnan(w) or _bits(g) == _bits(w)):
                inexact += 1
    assert not bad, f"{len(bad)} of {len(rows)} rows differ, e.g. {bad[:3]}"
    if exact:
        assert inexact == 0, f"{inexact} results agree only to 1e-12, not bit for bit"


# Each case: function, column generator, branch predicates (every one must be hit by the inputs).
def _cases():
    te_p = np.array([0.0, 3.45e6, 6.9e6, 10.3e6, 13.8e6])
    te_log = np.log(np.array([2.0e-3, 2.6e-3, 3.1e-3, 3.3e-3, 3.6e-3]))

    def coil(rng, n):
        return [rng.uniform(-10, 10, n), _pos(rng, n, 1e-3, 5e-3), _pos(rng, n, 5e-3, 2e-2)]

    def pilot(rng, n):
        return [rng.uniform(-1e6, 8e6, n), _pos(rng, n, 1e6, 2e6), 1.0 / _pos(rng, n, 1e6, 3e6)]

    def spool(rng, n):
        return [
            _mixed(rng, n, 1e-4),
            _mixed(rng, n, 1e-2),
            _mixed(rng, n, 1e-2),
            _pos(rng, n, 1e-3, 1e-2),
            _pos(rng, n, 100, 1000),
            _pos(rng, n, 0.1, 1.5),
        ]

    def drop(rng, n):
        dp_lam = _pos(rng, n, 1e3, 1e5)
        dp = np.where(rng.random(n) < 0.5, rng.uniform(-1e5, 2e5, n), _mixed(rng, n, 1e5))
        dp[::17] = dp_lam[::17]  # exactly at the switch
        dp[::23] = 0.0
        return [dp, dp_lam]

    def bypass(rng, n):
        dp_lam = _pos(rng, n, 1e3, 1e5)
        p = np.where(rng.random(n) < 0.3, rng.uniform(-2e4, 1e5, n), _mixed(rng, n, 1e6))
        return [_mixed(rng, n, 1e-4), p, 1.0 / np.sqrt(_pos(rng, n, 5e6, 8e6)), dp_lam]

    def torque(rng, n):
        return [
            _mixed(rng, n, 1.0),
            _mixed(rng, n, 1e6),
            rng.uniform(-0.4, 0.4, n),
            _pos(rng, n, 0.05, 0.2),
            _mixed(rng, n, 0.1),
            _mixed(rng, n, 1.0),
            _mixed(rng, n, 1e-7),
            _mixed(rng, n, 1e-7),
        ]

    def relief(rng, n):
        setting = _pos(rng, n, 1e6, 1e7)
        p = rng.uniform(-1e6, 1.5e7, n)
        p[::19] = setting[::19]
        return [p, setting, _pos(rng, n, 1e-11, 1e-9)]

    def outlet(rng, n):
        return [_mixed(rng, n, 1e-4), _pos(rng, n, 1e5, 1e6), _pos(rng, n, 1e9, 1e11)]

    def conductance(rng, n):
        return [_pos(rng, n, 1e6, 1e7), _pos(rng, n, 0.01, 0.1), _pos(rng, n, 1e-4, 1e-3), _pos(rng, n, 1e5, 5e5)]

    def table(rng, n):
        p = rng.uniform(-2e6, 16e6, n)
        p[: len(te_p)] = te_p  # exactly on the grid, both ends included
        return [p, [te_p] * n, [te_log] * n]

    def eq31(rng, n):
        return [rng.uniform(-2e6, 20e6, n)]

    def current_mode(rng, n):
        return [
            rng.uniform(-10, 10, n),
            _mixed(rng, n, 1.0),
            _pos(rng, n, 100, 1000),
            _pos(rng, n, 0.5, 3),
            _pos(rng, n, 2, 6),
        ]

    def voltage_mode(rng, n):
        return [
            _mixed(rng, n, 10),
            _mixed(rng, n, 1),
            _mixed(rng, n, 10),
            _pos(rng, n, 0.5, 5),
            _pos(rng, n, 1e-3, 1e-2),
            _pos(rng, n, 0.01, 0.1),
        ]

    def supply(rng, n):
        return [
            _mixed(rng, n, 3e3),
            _mixed(rng, n, 1),
            _mixed(rng, n, 10),
            _pos(rng, n, 0.5, 5),
            _pos(rng, n, 1e-3, 1e-2),
            _pos(rng, n, 0.01, 0.1),
            _pos(rng, n, 12, 48),
        ]

    def b6(rng, n):
        return [
            _pos(rng, n, 0.5, 5),
            _pos(rng, n, 1e-3, 1e-2),
            _pos(rng, n, 0.01, 0.1),
            _pos(rng, n, 0.01, 0.1),
            _pos(rng, n, 1e-5, 1e-4),
            _pos(rng, n, 1e-5, 1e-4),
        ]

    def two(a, b):
        return lambda rng, n: [_mixed(rng, n, a), _mixed(rng, n, b)]

    def motor_torque(rng, n):
        return [
            _mixed(rng, n, 1e7),
            _mixed(rng, n, 1e6),
            _mixed(rng, n, 100),
            _pos(rng, n, 1e-6, 1e-5),
            _pos(rng, n, 1e-4, 1e-2),
        ]

    def swash(rng, n):
        return [rng.uniform(-0.45, 0.45, n), _pos(rng, n, 10, 100)]

    def pump_geo(rng, n):
        return [rng.uniform(-0.4, 0.4, n), _pos(rng, n, 5, 11), _pos(rng, n, 1e-5, 1e-4), _pos(rng, n, 0.01, 0.03)]

    def pump_speed(rng, n):
        return [_pos(rng, n, 100, 200), _pos(rng, n, 5, 11), _pos(rng, n, 1e-5, 1e-4), _pos(rng, n, 0.01, 0.03)]

    def rotate(rng, n):
        a, b = rng.uniform(-math.pi, math.pi, n), rng.uniform(-0.1, 0.1, n)
        return [np.cos(a), np.sin(a), np.cos(b), np.sin(b)]

    def amplitude(rng, n):
        return [_mixed(rng, n, 0.01), _mixed(rng, n, 0.01), _mixed(rng, n, 1e7)]

    return [
        (servo_valve.coil_current, coil, lambda u, ka, ir: [ka * u > ir, ka * u < -ir, abs(ka * u) < ir]),
        (
            servo_valve.pilot_factor,
            pilot,
            lambda p, pm, s: [(p - pm) * s < 0, (p - pm) * s > 1, abs((p - pm) * s - 0.5) < 0.5],
        ),
        (servo_valve.spool_accel, spool, None),
        (servo_valve.sqrt_drop, drop, lambda dp, lam: [dp > lam, dp == lam, (dp < lam) & (dp > 0), dp < 0, dp == 0]),
        (
            servo_valve.bypass_flow,
            bypass,
            lambda q, p, r, lam: [q <= 0, (q > 0) & (p <= 0), (q > 0) & (p > 0) & (p < lam), (q > 0) & (p >= lam)],
        ),
        (swashplate.pressure_torque, lambda rng, n: torque(rng, n)[1:3] + torque(rng, n)[6:8], None),
        (swashplate.rotation_torque, lambda rng, n: torque(rng, n)[2:3] + torque(rng, n)[4:6], None),
        (swashplate.applied_torque, torque, lambda i, p, th, *_: [p < 0, p == 0, p > 0]),
        (relief_valve.flow, relief, lambda p, s, k: [p > s, p == s, p < s, p < 0]),
        (relief_valve.outlet_pressure, outlet, lambda q, s, r: [q > 0, q == 0, q < 0]),
        (relief_valve.conductance, conductance, lambda s, o, q, d: [o * s > d, o * s < d]),
        (dc_motor.te_table, table, lambda p, *_: [p < 0, p == 0, p == 13.8e6, p > 13.8e6, (p > 0) & (p < 13.8e6)]),
        (dc_motor.te_eq31, eq31, lambda p: [p < 0, p > 13.8e6, (p > 0) & (p < 13.8e6)]),
        (
            dc_motor.current_rate_current_mode,
            current_mode,
            lambda u, i, t, g, m: [g * u > m, g * u < -m, abs(g * u) < m],
        ),
        (dc_motor.current_rate_voltage_mode, voltage_mode, None),
        (dc_motor.clip_by_supply, supply, None),
        (dc_motor.transfer_function_b6, b6, None),
        (hydraulic_motor.displacement_flow, two(100.0, 1e-5), None),
        (hydraulic_motor.leakage, two(1e7, 1e-12), None),
        (hydraulic_motor.torque_without_friction, motor_torque, None),
        (pump.ideal_flow, swash, None),
        (pump.leakage, two(1e7, 1e-12), None),
        (pump.displacement, pump_geo, None),
        (pump.flow_coefficient, pump_speed, None),
        (node.pressure_rate, two(1e-4, 1e13), None),
        (ripple.amplitude, amplitude, lambda x0, x1, p: [p < 0, p == 0, p > 0]),
        (ripple.rotate, rotate, None),
        (ripple.small_rotation, lambda rng, n: [rng.uniform(-0.2, 0.2, n)], None),
    ]


CASES = _cases()
IDS = [f"{f.__module__.rsplit('.', 1)[-1]}.{getattr(f, '__name__', f)}" for f, _, _ in CASES]


@pytest.fixture(scope="module")
def kernels():
    """All case functions in one translation unit, compiled once: {python function: C callable}."""
    if not HAVE_CC:
        pytest.skip("no C compiler (cc/gcc) on PATH")
    entries = [f for f, _, _ in CASES]
    lib = compile_shared(c_source(entries))
    funcs = [f for f in translate(entries) if f.entry]
    by_py = {id(f.py_func): bind(lib, f) for f in funcs}
    return {id(e): by_py[id(getattr(e, "py_func", e))] for e in entries}, lib


@needs_cc
@pytest.mark.parametrize(("func", "gen", "branches"), CASES, ids=IDS)
def test_component_kernel_matches_numba(kernels, func, gen, branches):
    rng = np.random.default_rng(zlib.crc32(func.__name__.encode()))
    cols = gen(rng, N)
    if branches is not None:
        scalar_cols = [np.asarray(c) for c in cols if np.ndim(c[0]) == 0]
        hit = branches(*scalar_cols)
        for k, mask in enumerate(hit):
            assert np.any(mask), f"branch predicate {k} of {func.__name__} never hit by the inputs"
    rows = list(zip(*cols))
    cfn = kernels[0][id(func)]
    _compare(cfn, func, rows)  # numba (or plain Python) result
    if hasattr(func, "py_func"):
        _compare(cfn, func.py_func, rows)  # and the interpreted function


@needs_cc
def test_array_kernel_through_raw_ctypes(kernels):
    """te_table: arrays as const double*, a length parameter after te_p because it reads shape[0]."""
    _, lib = kernels
    fn = lib.dc_motor__te_table
    fn.argtypes = [ctypes.c_double, ctypes.POINTER(ctypes.c_double), ctypes.c_longlong, ctypes.POINTER(ctypes.c_double)]
    fn.restype = ctypes.c_double
    te_p = np.array([0.0, 1e6, 5e6])
    te_log = np.log(np.array([1e-3, 2e-3, 8e-3]))
    ptr = ctypes.POINTER(ctypes.c_double)
    for p in (-1.0, 0.0, 0.5e6, 1e6, 3e6, 5e6, 9e6):
        got = fn(p, te_p.ctypes.data_as(ptr), 3, te_log.ctypes.data_as(ptr))
        assert got == dc_motor.te_table(p, te_p, te_log)
    (cf,) = [f for f in translate(dc_motor.te_table)]
    assert cf.prototype == (
        "double dc_motor__te_table(double p, const double *te_p, long long te_p_len, const double *te_log)"
    )


def _component_dispatchers():
    out = []
    for m in pkgutil.iter_modules(components.__path__):
        mod = importlib.import_module(f"{components.__name__}.{m.name}")
        for _name, obj in sorted(vars(mod).items()):
            pf = getattr(obj, "py_func", None)
            if pf is not None and pf.__module__ == mod.__name__:
                out.append(obj)
    return out


@needs_cc
def test_every_compiled_component_function_prints_and_matches():
    """Every numba function in components/ is in the printable subset; scalar ones agree on random inputs."""
    funcs = _component_dispatchers()
    assert len(funcs) >= 15
    lib = compile_shared(c_source(funcs))
    cfuncs = {id(f.py_func): f for f in translate(funcs)}
    rng = np.random.default_rng(7)
    checked = 0
    for f in funcs:
        cf = cfuncs[id(f.py_func)]
        if any(p.kind == "array" for p in cf.params):
            continue
        cols = [_mixed(rng, 200, 10.0 ** rng.integers(-6, 7)) for _ in cf.params]
        rows = []
        for row in zip(*cols):
            try:
                f(*row)
            except ZeroDivisionError:  # numba raises where C gives inf/nan
                continue
            rows.append(row)
        _compare(bind(lib, cf), f, rows, exact=False)
        checked += 1
    assert checked >= 15


# ---------------------------------------------------------------- synthetic kernel


@njit
def _split(x, y):
    return x + y, x - y, x * y


@njit
def _forward(x, y):
    return _split(x, y)


@njit
def _scale(v, p):
    return v * p[1]


@njit
def synthetic(x, y, z, p, vw):
    s, d, m = _forward(x, y)
    a, b = y, x  # right side first: a swap, not a copy
    a, b = b, a
    acc = 0.0
    for i in range(3):
        acc += p[i] * (i + 1)
    for i in range(5, 0, -2):
        if i == 3:
            continue
        acc -= 0.25 * i
    k = 0
    while k < 7:
        k += 1
        if k > 4 and acc > 1e300:
            break
        acc *= 1.0 + 1e-3 * k
    if x > y:
        r = min(s, d, m)
    elif x == y:
        r = max(a, b)
    else:
        r = -max(m, d)
    t = r if z > 0.0 else (r * 2.0 if z < -1.0 else -r)
    nan_ok = 1.0 if vw == vw else -1.0
    inside = 0.0 < z < 1.0
    q = (x % 0.7) + (y // 0.3) + k // 2 + k % 3 + k / 4 + (-7) // 2 + (-7) % 3
    q += x**3 + y**-2 + 2.0**z + abs(-k) + math.floor(z) + p[-1] + len(p)
    q += a - 2.0 * b  # (x, y) after the double swap
    q /= 3.0
    e = (x and y) or z
    return (
        t + acc,
        nan_ok,
        inside + 0.0,
        q,
        min(vw, z),
        max(z, vw),
        min(z, vw),
        e,
        _scale(z, p),
        math.hypot(x, y) + math.atan2(y, x) + math.copysign(1.0, -z),
    )


@needs_cc
def test_synthetic_kernel_matches_numba_and_python():
    lib = compile_shared(c_source(synthetic, arrays={"p"}))
    (entry,) = [f for f in translate(synthetic, arrays={"p"}) if f.entry]
    assert entry.n_out == 10
    fn = bind(lib, entry)
    rng = np.random.default_rng(3)
    rows = []
    for k in range(N):
        x, y, z = rng.uniform(-3, 3, 3)
        if k % 5 == 0:
            y = x  # the elif branch
        if k % 7 == 0:
            x = 0.0  # `x and y` takes x
        vw = math.nan if k % 4 == 0 else rng.uniform(-3, 3)
        rows.append((x, y, z, rng.uniform(-2, 2, 4), vw))
    _compare(fn, synthetic, rows)  # bit for bit with numba
    res = [fn(*r) for r in rows]
    assert {v[1] for v in res} == {1.0, -1.0}  # the NaN test took both ways
    assert any(math.isnan(v[4]) for v in res) and not any(math.isnan(v[5]) or math.isnan(v[6]) for v in res)
    # Python itself differs from numba only in x ** 3 (pow, not square-and-multiply), so compare loosely
    for r, v in zip(rows, res):
        want = synthetic.py_func(*r)
        assert all(_same(a, float(b), 1e-12) for a, b in zip(v, want))


@njit
def _power(x, n):
    return x**5 + x**-3 + x**n + 1.5**x


@njit
def _pow5(x):
    return x**5


@njit
def _const_powers(x, z):
    return (
        x**0.5,
        2.0**z,
        4.0**z,
        0.5**z,
        2**z,
        x**2.0,
        x**-1.0,
        x**1.5,
        math.pow(x, 3),
        math.pow(x, 0.5),
        10.0**z,
        x**0.0,
        1.0**z,
    )


@needs_cc
def test_integer_powers_follow_numba_not_pow():
    """numba raises floats to integer powers by square-and-multiply; Python calls pow()."""
    lib = compile_shared(c_source([_power, _pow5]))
    fn, fn5 = (bind(lib, f) for f in translate([_power, _pow5]))
    xs = np.random.default_rng(5).uniform(0.5, 2.0, 2000)
    assert all(_bits(fn(x, 4.0)) == _bits(_power(x, 4.0)) for x in xs)
    assert all(_bits(fn5(x)) == _bits(_pow5(x)) for x in xs)
    assert any(fn5(x) != _pow5.py_func(x) for x in xs)  # Python's pow() differs somewhere


@needs_cc
def test_constant_powers_follow_llvm_rewrites():
    """numba's llvm.pow with a constant operand becomes sqrt, exp2, x*x, 1/x: the C does the same."""
    fn = bind(compile_shared(c_source(_const_powers)), translate(_const_powers)[-1])
    rng = np.random.default_rng(11)
    # 5000 rows: plain pow() would differ from the rewrites on about 0.1 % of them
    rows = list(zip(rng.uniform(0.0, 50.0, 5000), rng.uniform(-30.0, 30.0, 5000)))
    rows += [(-math.inf, 1.0), (-0.0, -0.0), (math.inf, math.inf), (-4.0, math.nan), (0.0, -math.inf)]
    _compare(fn, _const_powers, rows)


def _keywords(double, int, log):
    long = double + int
    static = math.log(long) if long > 0 else -1.0
    return static + log


@needs_cc
def test_c_keywords_and_math_names_are_renamed():
    src = c_source(_keywords)
    assert "double double_, double int_, double log_)" in src and "double long_ = 0.0;" in src
    fn = bind(compile_shared(src), translate(_keywords)[-1])
    for args in ((1.0, 2.0, 0.5), (-3.0, 1.0, 2.0)):
        assert fn(*args) == _keywords(*args)


def test_callees_printed_once_before_callers_and_static():
    src = c_source(swashplate.applied_torque)
    defs = {
        name: src.index(f"double swashplate__{name}(")
        for name in ("pressure_torque", "rotation_torque", "applied_torque")
    }
    assert defs["pressure_torque"] < defs["applied_torque"] and defs["rotation_torque"] < defs["applied_torque"]
    assert src.count("double swashplate__pressure_torque(") == 1
    assert "static inline double swashplate__pressure_torque(" in src
    assert "\ndouble swashplate__applied_torque(" in src  # the entry is exported
    assert "static" not in c_source(servo_valve.sqrt_drop, name="sqd", header=False).split("sqd")[0]


def test_shared_callee_printed_once_for_two_entries():
    src = c_source([servo_valve.bypass_flow, servo_valve.sqrt_drop])
    assert src.count("servo_valve__sqrt_drop(double") == 1
    assert "static inline double servo_valve__sqrt_drop" not in src  # it is an entry as well


def test_python_floor_semantics_in_the_helpers():
    src = c_source(synthetic, arrays={"p"})
    for helper in ("hr_fmod", "hr_floordiv", "hr_ifloordiv", "hr_imod", "hr_powi", "hr_min", "hr_max"):
        assert f"{helper}(" in src
    assert "fmin(" not in src and "fmax(" not in src


@needs_cc
def test_mod_and_floordiv_edge_cases_match_python():
    def f(a, b):
        return a % b, a // b

    fn = bind(compile_shared(c_source(f)), translate(f)[-1])
    for a, b in [
        (1.0, 0.1),
        (-1.0, 0.3),
        (5.0, -2.0),
        (-0.0, 3.0),
        (0.0, -3.0),
        (7.5, 2.5),
        (-7.5, 2.5),
        (1e300, 1e-300),
        (3.0, math.inf),
        (-3.0, math.inf),
    ]:
        got, want = fn(a, b), f(a, b)
        assert [_bits(g) for g in got] == [_bits(w) for w in want], (a, b, got, want)


# ---------------------------------------------------------------- errors


def _listcomp(x):
    ys = [x for _ in range(3)]
    return ys[0]


def _stringy(x):
    label = "abc"  # noqa: F841  the unsupported string constant the translator must reject
    return x


def _calls_bad(x):
    return x + _listcomp(x)


def _line_of(func, text):
    lines, start = inspect.getsourcelines(func)
    return start + next(i for i, line in enumerate(lines) if text in line)


@pytest.mark.parametrize(
    ("func", "text", "construct"),
    [
        (_listcomp, "ys = [", "list comprehension"),
        (_stringy, 'label = "abc"', "string constant"),
    ],
)
def test_unsupported_construct_names_function_and_line(func, text, construct):
    with pytest.raises(CPrintError) as info:
        c_source(func)
    msg = str(info.value)
    line = _line_of(func, text)
    assert func.__qualname__ in msg and f"line {line}" in msg and construct in msg
    assert info.value.lineno == line


def test_error_in_a_callee_names_the_callee():
    with pytest.raises(CPrintError, match=r"_listcomp, line \d+: unsupported construct: list comprehension"):
        c_source(_calls_bad)


def test_other_unsupported_constructs():
    def no_return(x):
        if x > 0:
            return x

    def attribute_of_local(x):
        return x.real

    def tuple_value(x):
        return (x, x)[0]

    for f in (no_return, attribute_of_local, tuple_value):
        with pytest.raises(CPrintError, match=f.__name__):
            c_source(f)


def test_missing_compiler_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setattr(cprint.shutil, "which", lambda name: None)
    with pytest.raises(CCompilerError, match="no C compiler"):
        compile_shared("double f(double x) { return x; }")


# ---------------------------------------------------------------- more of the subset

_COEFFS = (0.5, -1.25, 3)
_GAIN = 2.5


@njit
def _weighted(x, w=_GAIN, bias=1.0):
    return w * x + bias


@njit
def _store(out, i, v):
    out[i] = v
    return v


@njit
def _misc(x, n, step, src, out):
    total: float = 0.0
    lo = hi = x * _COEFFS[0]
    for j in range(int(n), -3, -int(step)):
        total += src[j % len(src)] * j
    _store(out, 0, total)
    out[1] = _weighted(x, bias=_COEFFS[2]) + _weighted(bias=0.0, x=hi)
    out[-1] += round(x) + int(x) + math.floor(-x) + math.ceil(x)
    k = 0
    while True:
        k += 1
        if k >= 3 and not (x > 100.0 or lo < -100.0):
            return total + k + _COEFFS[-2] + out[0] + out[-1]
        lo -= 0.5


@needs_cc
def test_keywords_defaults_globals_writable_arrays_and_steps():
    funcs = translate(_misc, arrays={"src", "out"})
    params = {p.name: p for p in funcs[-1].params}
    assert params["out"].writable and not params["src"].writable and params["src"].len_name
    fn = bind(compile_shared(c_source(_misc, arrays={"src", "out"})), funcs[-1])
    rng = np.random.default_rng(2)
    for _ in range(200):
        x, n, step = rng.uniform(-5, 5), float(rng.integers(0, 9)), float(rng.integers(1, 4))
        src = rng.uniform(-1, 1, 5)
        out_c, out_nb = np.zeros(3), np.zeros(3)
        assert _bits(fn(x, n, step, src, out_c)) == _bits(_misc(x, n, step, src, out_nb))
        assert [_bits(v) for v in out_c] == [_bits(v) for v in out_nb]
