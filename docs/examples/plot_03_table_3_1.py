"""
Table 3.1 by simulation and by linearisation
============================================

The critical gain K_cr of the swashplate's P loop against the pump pressure, the way the
thesis measured it (Table 3.1): raise the gain until the angle oscillates.  ``hydrorig.tuning``
finds it two ways on the literal set ``thesis``: by bisection on simulated runs of the pump
against its relief valve, and from the eigenvalues of the linearised 1 kHz sampled loop.
"""

import matplotlib.pyplot as plt

import hydrorig as hr
from hydrorig.tuning import critical_gain_simulated, pump_critical_gain, table_3_1_at

pset = hr.load_params("thesis")
pressures = [0.0, 3.45, 6.9, 13.8]  # MPa
rows = []
for p in pressures:
    lin = pump_critical_gain(pset, p * 1e6)
    sim = critical_gain_simulated(pset, p * 1e6, guess=lin.kcr)
    kcr_thesis, f_thesis = table_3_1_at(p)
    rows.append((p, sim.kcr_deg, lin.kcr_deg, kcr_thesis, sim.freq_hz, lin.freq_hz, f_thesis))

print("P [MPa]  Kcr sim  Kcr lin  Kcr thesis [V/deg]   f sim  f lin  f thesis [Hz]")
for p, ks, kl, kt, fs, fl, ft in rows:
    print(f"{p:7.2f}  {ks:7.3f}  {kl:7.3f}  {kt:7.3f}              {fs:5.1f}  {fl:5.1f}  {ft:5.1f}")

# %%
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(pressures, [r[1] for r in rows], "o-", label="simulation")
ax.plot(pressures, [r[2] for r in rows], "s--", label="linearisation (1 kHz, ZOH)")
ax.plot(pressures, [r[3] for r in rows], "k^", label="Table 3.1 (measured)")
ax.set_xlabel("pump pressure [MPa]")
ax.set_ylabel("critical gain [V/deg]")
ax.legend()
fig.tight_layout()
