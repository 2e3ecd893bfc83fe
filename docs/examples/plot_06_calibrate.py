"""
Calibrating two parameters to a known target
============================================

:func:`hydrorig.calibration.calibrate` fits free parameters (each with bounds and a
justification) to measured metrics: a global stage (differential evolution) then a local one.
Here the "measurement" is made by the virtual rig itself with known values of the amplifier
gain and the swashplate's viscous friction, from pump step responses at two relief
pressures, so that the fit can be judged: it should find the values back.  Kept short (a few
dozen evaluations); a real calibration (``hydrorig calibrate --targets ...``) runs longer.
"""

import hydrorig as hr
from hydrorig.calibration import MetricTarget, TargetSpec, calibrate, metric_of, parse_free

TRUE = {"amplifier.gain": 2.5, "swashplate.viscous": 0.30}  # A/V, N m s/rad
truth = hr.load_params("thesis").derive(TRUE)

targets = []
for relief in ("1 MPa", "6.9 MPa"):
    keys = {"command.values": ["2 deg", "10 deg"], "bench.relief_setting": relief}
    r = hr.simulate(hr.load_scenario("pump-step", keys, params=truth))
    for metric in ("rise_time", "percent_overshoot"):
        proto = MetricTarget(f"{metric} at {relief}", "pump-step", keys, metric, "swash_deg", 0.0, 0.02)
        targets.append(MetricTarget(proto.name, "pump-step", keys, metric, "swash_deg", metric_of(r, proto), 0.02))
        print(f"target {proto.name:28s} {targets[-1].value:.4g}")

# %%
# Fit both, starting from the literal set, in this process:
free = [
    parse_free("amplifier.gain[1.5 A/V:4 A/V]", why="not published"),
    parse_free("swashplate.viscous[0.1 N*m*s/rad:0.6 N*m*s/rad]", why="Figure B.6 scatter"),
]
res = calibrate(TargetSpec(metrics=targets, maxiter=4, popsize=5, seed=3), free, workers=1)
for key, value in res.values().items():
    print(f"{key:20s} fitted {value:.4g}   true {TRUE[key]:.4g}")
print(f"misfit {res.before.misfit:.3g} -> {res.after.misfit:.3g} in {res.evaluations} evaluations")
