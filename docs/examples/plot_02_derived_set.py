"""
A derived parameter set and the rise time
=========================================

A parameter set is derived from another by naming the values it changes, each with its unit
(:meth:`hydrorig.ParameterSet.derive`).  Here the amplifier's supply-voltage limit of
``thesis-calibrated`` (about 34 V, fitted) is varied: with the DC motor's back-EMF it limits
how fast the swashplate, and so the motor speed, can rise.
"""

import matplotlib.pyplot as plt

import hydrorig as hr
from hydrorig.analysis import step_metrics

base = hr.load_params("thesis-calibrated")
print("base:", base.display("amplifier.voltage_limit"))

fig, ax = plt.subplots(figsize=(7, 4))
for limit in ("25 V", "34 V", "60 V"):
    p = base.derive({"amplifier.voltage_limit": limit}, name=f"voltage limit {limit}")
    r = hr.simulate("standard-step", params=p, overrides={"bypass.enabled": False})
    m = step_metrics(r.t, r["motor_speed_rad_s"], t_step=2.0)
    print(f"voltage limit {limit:>5s}: rise time {1e3 * m.rise_time:5.1f} ms, overshoot {m.percent_overshoot:5.1f} %")
    ax.plot(r.t, r["motor_speed_rad_s"], label=f"{limit}: rise {1e3 * m.rise_time:.0f} ms")

ax.set_xlim(1.95, 2.3)
ax.set_xlabel("t [s]")
ax.set_ylabel("motor speed [rad/s]")
ax.legend(title="amplifier.voltage_limit")
fig.tight_layout()

# %%
# What the derived set changes against its base, with the source of each value:
for key, before, after, source in p.differences(base):
    print(f"{key}: {before} -> {after}  ({source})")
