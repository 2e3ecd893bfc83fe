"""Engine benchmark for the standard test.

Prints, all measured in this one process:
  1. median wall time of one 4 s standard-step run on the default model (exact friction);
  2. the same engine on the model with friction regularised as tanh(omega / 0.01 rad/s);
  3. the plain approach on that regularised model: scipy solve_ivp (RK45) restarted at every
     1 ms control sample, with the same compiled controllers (hydrorig.engine.reference);
  4. the ratios.  Targets: (1) <= 5 ms, plain/engine >= 200.
Run:  python benchmarks/bench_engine.py [--repeats N] [--plain-repeats M]
"""

from __future__ import annotations

import argparse
import statistics
import time

import hydrorig as hr
from hydrorig.engine.reference import simulate_reference


def median_time(fn, repeats: int) -> float:
    """Median wall time [s] of ``repeats`` calls of ``fn``."""
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def standard(bypass: bool = True, friction: str = "exact"):
    return hr.load_scenario("standard-step", {"bypass.enabled": bypass, "solver.friction": friction})


def short(duration: float, friction: str = "tanh", bypass: bool = True):
    """The standard step compressed in time: the step at duration/2 (same dynamics per second)."""
    return standard(bypass, friction).set({"scenario.duration": f"{duration} s",
                                           "command.times": ["0 s", f"{duration / 2} s"]})


def scipy_baseline_run(bypass: bool = True, duration: float = 4.0):
    """The plain approach: solve_ivp RK45 restarted at every 1 ms sample, tanh friction."""
    sc = standard(bypass, "tanh") if duration == 4.0 else short(duration, "tanh", bypass)
    return simulate_reference(sc, method="RK45", rtol=1e-6)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=21)
    ap.add_argument("--plain-repeats", type=int, default=1)
    ap.add_argument("--plain-duration", type=float, default=0.5,
                    help="simulated seconds for the plain scipy run (it takes ~25 s per simulated second); "
                         "its time is scaled linearly to 4 s and the engine is timed on the same short run")
    a = ap.parse_args()
    sc_def, sc_tanh = standard(True), standard(True, "tanh")
    hr.simulate(sc_def), hr.simulate(sc_tanh)   # warm-up: compile / load the numba cache
    t_def = median_time(lambda: hr.simulate(sc_def), a.repeats)
    sc_nob = standard(False)
    sc_rip = sc_def.set({"ripple.enabled": True})
    hr.simulate(sc_rip)
    t_nob = median_time(lambda: hr.simulate(sc_nob), a.repeats)
    t_rip = median_time(lambda: hr.simulate(sc_rip), a.repeats)
    t_tanh = median_time(lambda: hr.simulate(sc_tanh), max(3, a.repeats // 4))
    n_sub_tanh = hr.simulate(sc_tanh).substeps
    d = a.plain_duration
    sc_short = short(d) if d != 4.0 else sc_tanh
    t_tanh_short = median_time(lambda: hr.simulate(sc_short), max(3, a.repeats // 4))
    t_plain_short = median_time(lambda: scipy_baseline_run(True, d), a.plain_repeats)
    t_plain = t_plain_short * 4.0 / d
    print("hydrorig engine benchmark: standard test (40 -> 100 rad/s at 2 s, 5.18 MPa, 4 s simulated)")
    print(f"  engine, default model (exact friction, 10 kHz RK4), bypass on : {t_def * 1e3:8.2f} ms  (median of {a.repeats})")
    print(f"  engine, default model, bypass off                          : {t_nob * 1e3:8.2f} ms")
    print(f"  engine, default model, bypass on, ripple sources on         : {t_rip * 1e3:8.2f} ms")
    print(f"  engine, tanh-regularised friction ({n_sub_tanh} substeps/ms, stiff)  : {t_tanh * 1e3:8.2f} ms")
    print(f"  plain scipy solve_ivp RK45 restarted every 1 ms, tanh model : {t_plain * 1e3:8.0f} ms  "
          f"(per 4 s, from a {d:g} s run scaled linearly; median of {a.plain_repeats})")
    print(f"  ratio plain / engine on the same tanh model ({d:g} s run)     : {t_plain_short / t_tanh_short:8.1f}")
    print(f"  ratio plain / engine default model (the yardstick)          : {t_plain / t_def:8.0f}   (target >= 200)")
    print(f"  target one run <= 5 ms (ripple on)                          : {'met' if max(t_def, t_rip) <= 5e-3 else 'NOT met'}")


if __name__ == "__main__":
    main()
