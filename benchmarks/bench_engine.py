"""Engine benchmark for the standard test (issue 2).

Prints, all measured in this one process:
  1. median wall time of one 4 s standard-step run on the default model (exact friction);
  2. the same engine on the model with friction regularised as tanh(omega / 0.01 rad/s);
  3. the plain approach on that regularised model: scipy solve_ivp (RK45) restarted at every
     1 ms control sample, with the same compiled controllers (hydrorig.engine.reference);
  4. the ratios.  Targets (SPEC): (1) <= 5 ms, plain/engine >= 200.
Run:  python benchmarks/bench_engine.py [--repeats N] [--plain-repeats M]
"""

from __future__ import annotations

import argparse
import statistics
import time

import hydrorig as hr
from hydrorig.engine.reference import simulate_reference


def _median_time(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def standard(bypass: bool = True, friction: str = "exact"):
    return hr.load_scenario("standard-step", {"bypass.enabled": bypass, "solver.friction": friction})


def scipy_baseline_run(bypass: bool = True):
    """The plain approach: solve_ivp RK45 restarted at every 1 ms sample, tanh friction."""
    return simulate_reference(standard(bypass, "tanh"), method="RK45", rtol=1e-6)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--plain-repeats", type=int, default=1)
    a = ap.parse_args()
    sc_def, sc_tanh = standard(True), standard(True, "tanh")
    hr.simulate(sc_def), hr.simulate(sc_tanh)   # warm-up: compile / load the numba cache
    t_def = _median_time(lambda: hr.simulate(sc_def), a.repeats)
    t_nob = _median_time(lambda: hr.simulate(standard(False)), a.repeats)
    t_tanh = _median_time(lambda: hr.simulate(sc_tanh), max(3, a.repeats // 4))
    n_sub_tanh = hr.simulate(sc_tanh).substeps
    t_plain = _median_time(scipy_baseline_run, a.plain_repeats)
    print("hydrorig engine benchmark: standard test (40 -> 100 rad/s at 2 s, 5.18 MPa, 4 s simulated)")
    print(f"  engine, default model (exact friction, 10 kHz RK4), bypass on : {t_def * 1e3:8.2f} ms  (median of {a.repeats})")
    print(f"  engine, default model, bypass off                          : {t_nob * 1e3:8.2f} ms")
    print(f"  engine, tanh-regularised friction ({n_sub_tanh} substeps/ms, stiff)  : {t_tanh * 1e3:8.2f} ms")
    print(f"  plain scipy solve_ivp RK45 restarted every 1 ms, tanh model : {t_plain * 1e3:8.0f} ms  (median of {a.plain_repeats})")
    print(f"  ratio plain / engine on the same tanh model                 : {t_plain / t_tanh:8.1f}")
    print(f"  ratio plain / engine default model (the SPEC yardstick)     : {t_plain / t_def:8.0f}   (target >= 200)")
    print(f"  target one run <= 5 ms                                      : {'met' if t_def <= 5e-3 else 'NOT met'}")


if __name__ == "__main__":
    main()
