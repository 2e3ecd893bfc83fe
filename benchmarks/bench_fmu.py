"""FMU benchmark: the exported FMU beside the native engine, in one process.

Prints, for the standard step (4 s, thesis-calibrated, the 1 kHz controllers inside the FMU):
  1. native: median wall time of ``hydrorig.simulate`` on a loaded scenario;
  2. FMU alone: median time inside ``fmi2DoStep`` for the 4 s, called at a 1 ms communication
     step (the calls timed one by one under fmpy), and as one 4 s ``fmi2DoStep`` (no per-call cost);
  3. fmpy: median wall time of ``fmpy.simulate_fmu`` at a 1 ms communication step with the speed
     command as an input signal and the result columns recorded, and fmpy's own part of it
     (that time less the time inside ``fmi2DoStep``);
  4. the ratios per simulated second (target: the FMU within 3x of native).
Run:  python benchmarks/bench_fmu.py [--repeats N] [--params SET]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import hydrorig as hr
from hydrorig.fmu.export import export_fmu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--params", default="thesis-calibrated")
    args = ap.parse_args()

    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave

    sc = hr.load_scenario("standard-step", params=args.params)
    hr.simulate(sc)  # compile
    native = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        r = hr.simulate(sc)
        native.append(time.perf_counter() - t0)
    t_native = statistics.median(native)
    duration = float(sc.duration)

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        path = export_fmu(sc, Path(tmp) / "standard.fmu", controllers="thesis")
        t_export = time.perf_counter() - t0
        unz = extract(str(path), str(Path(tmp) / "unz"))
        md = read_model_description(unz)
        sig = np.array(list(zip(r.t, r["speed_cmd_rad_s"])), dtype=[("time", float), ("command.speed", float)])
        outputs = list(r.names)

        def instance(name: str):
            f = FMU2Slave(
                guid=md.guid, unzipDirectory=unz, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name
            )
            f.instantiate()
            return f

        # fmpy at 1 ms, the time inside fmi2DoStep measured call by call
        total, inside = [], []
        for i in range(args.repeats):
            f = instance(f"fmpy{i}")
            spent = [0.0]
            raw = f.doStep

            def timed(*a, _raw=raw, _spent=spent, **k):
                s = time.perf_counter()
                out = _raw(*a, **k)
                _spent[0] += time.perf_counter() - s
                return out

            f.doStep = timed
            t0 = time.perf_counter()
            res = simulate_fmu(
                unz,
                model_description=md,
                stop_time=duration,
                step_size=1e-3,
                output_interval=1e-3,
                input=sig,
                output=outputs,
                fmu_instance=f,
                terminate=True,
            )
            total.append(time.perf_counter() - t0)
            inside.append(spent[0])
            f.freeInstance()
        err = max(
            float(np.max(np.abs(r[s] - res[s])) / np.ptp(r[s]))
            for s in ("motor_speed_rad_s", "swash_deg", "pump_pressure_Pa")
        )

        # one 4 s step: the FMU's computation alone
        whole = []
        vr = {v.name: v.valueReference for v in md.modelVariables}
        for i in range(args.repeats):
            f = instance(f"whole{i}")
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.setReal([vr["command.speed"]], [100.0])
            f.exitInitializationMode()
            t0 = time.perf_counter()
            f.doStep(0.0, duration)
            whole.append(time.perf_counter() - t0)
            f.terminate()
            f.freeInstance()

    t_total, t_inside, t_whole = (statistics.median(x) for x in (total, inside, whole))
    print(f"standard step, {duration:g} s simulated, set {args.params}, {args.repeats} repeats (medians)")
    print(f"  export (trace, print C, compile):            {t_export * 1e3:8.1f} ms")
    print(
        f"  native engine (hydrorig.simulate):           {t_native * 1e3:8.2f} ms  "
        f"({t_native / duration * 1e3:.2f} ms per simulated s)"
    )
    print(
        f"  FMU inside fmi2DoStep, 1 ms steps:           {t_inside * 1e3:8.2f} ms  "
        f"({t_inside / duration * 1e3:.2f} ms per simulated s, {t_inside / t_native:.2f}x native)"
    )
    print(
        f"  FMU, one {duration:g} s fmi2DoStep:                 {t_whole * 1e3:8.2f} ms  "
        f"({t_whole / t_native:.2f}x native)"
    )
    print(f"  fmpy.simulate_fmu at 1 ms (total):           {t_total * 1e3:8.2f} ms  ({t_total / t_native:.1f}x native)")
    print(f"  of which fmpy's own (input, recording, calls): {(t_total - t_inside) * 1e3:6.2f} ms")
    print(f"  largest difference FMU vs native (speed, angle, pressure): {err:.3g} of full scale")
    print(
        f"  target: FMU within 3x of native per simulated second: "
        f"{'met' if t_inside <= 3.0 * t_native else 'NOT met'} ({t_inside / t_native:.2f}x)"
    )


if __name__ == "__main__":
    main()
