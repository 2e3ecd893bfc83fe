"""
The standard test, with and without the bypass
==============================================

The thesis's standard test (Section 5.1.3, Figure 5.2): the motor speed command steps from
40 to 100 rad/s at 2 s against a 5.18 MPa backpressure.  The bypass servo valve opens only on
an overshoot of the speed, so the run with the bypass overshoots less.  Both runs use the
default parameter set, ``thesis-calibrated``.
"""

import matplotlib.pyplot as plt

import hydrorig as hr
from hydrorig.analysis import step_metrics

with_bypass = hr.simulate("standard-step")
without = hr.simulate("standard-step", overrides={"bypass.enabled": False})

# %%
# The Section 2.5 metrics of the step (times from the step at 2 s):
for label, r in (("with bypass", with_bypass), ("without bypass", without)):
    m = step_metrics(r.t, r["motor_speed_rad_s"], t_step=2.0)
    print(
        f"{label:15s} rise {1e3 * m.rise_time:6.1f} ms   overshoot {m.percent_overshoot:5.1f} %   "
        f"settling {1e3 * m.settling_time:6.1f} ms"
    )

# %%
# The motor speed and the bypass valve's flow around the step:
fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
for label, r in (("without bypass", without), ("with bypass", with_bypass)):
    ax1.plot(r.t, r["motor_speed_rad_s"], label=label)
    ax2.plot(r.t, 6e4 * r["bypass_flow_m3_s"], label=label)
ax1.set_ylabel("motor speed [rad/s]")
ax2.set_ylabel("bypass flow [l/min]")
ax2.set_xlabel("t [s]")
ax1.set_xlim(1.9, 2.6)
ax1.legend()
fig.tight_layout()
