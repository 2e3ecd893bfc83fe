"""
Motor friction from a CSV log and from a TDMS log
=================================================

The hydraulic motor's friction test (Section D.2, Figure D.3): the needle valve in front of
the motor is opened slowly and closed again while the inlet pressure and the speed are logged;
the break-away pressure gives the static friction T_sm, the pressure-speed line the Coulomb
friction T_fm and the damping B_m.  Here the virtual rig makes the log (with the sensors'
noise of Appendix A) and :func:`hydrorig.identify.identify_motor_friction` reads it back,
once as hydrorig's CSV and once as a LabVIEW TDMS file in the rig's units (bar, rpm).
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from nptdms import ChannelObject, TdmsWriter

import hydrorig.identify as idf

folder = Path(tempfile.mkdtemp())
(log,) = idf.motor_friction_test("thesis", cycles=2, out_dir=folder)  # writes motor-friction.csv
print(f"{Path(log.path).name}: {log.n} samples of", ", ".join(log.signals))

# %%
# From the CSV file (its columns are named as the fields: t, pressure, speed):
fit = idf.identify_motor_friction([folder / "motor-friction.csv"], figure=folder / "d3.png")
for name in ("static_friction", "coulomb", "viscous"):
    print(f"{name:16s} {fit[name].text()}")

# %%
# The figure it drew (``figure=``), Figure D.3's pressure-speed plane with the fitted line:
fig, ax = plt.subplots(figsize=(8, 5))
ax.imshow(plt.imread(folder / "d3.png"))
ax.set_axis_off()
fig.tight_layout()

# %%
# The same data as a TDMS file, pressure in bar and speed in rpm, channels in a group
# ``Rig``; the mapping names each channel and its unit, the reader converts to SI:
tdms = folder / "motor-friction.tdms"
dt = float(log["t"][1] - log["t"][0])
with TdmsWriter(str(tdms)) as w:
    w.write_segment(
        [
            ChannelObject(
                "Rig",
                "P_in",
                log["pressure"] / 1e5,
                properties={"wf_increment": dt, "wf_start_offset": 0.0, "unit_string": "bar"},
            ),
            ChannelObject(
                "Rig",
                "Tach",
                log["speed"] * 60 / (2 * np.pi),
                properties={"wf_increment": dt, "wf_start_offset": 0.0, "unit_string": "rpm"},
            ),
        ]
    )
fit2 = idf.identify_motor_friction(str(tdms), mapping=["pressure=Rig/P_in", "speed=Rig/Tach"])
for name in ("static_friction", "coulomb", "viscous"):
    print(f"{name:16s} {fit2[name].text()}")

# %%
# The thesis's values (Section D.2, Appendix C) are 3.28 N m, 2.14 N m and 0.044 N m s/rad.
# The fragment of a parameter file that the identification writes (``hydrorig identify
# motor-friction LOG --out motor.toml``), from its values on (its header names the data and the date):
text = fit2.to_toml()
print(text[text.index("[hydraulic_motor]") :])
