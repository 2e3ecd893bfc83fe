"""
A sweep: backpressure x bypass gain, as a heat map
==================================================

:func:`hydrorig.sweep.run_sweep` runs a grid of variants of a scenario and writes one row of
metrics per run to ``OUT/results.parquet`` (resumable: a rerun into the same folder skips the
finished runs).  A small grid here, 3 backpressures x 3 proportional gains of the bypass PID,
on a shortened standard step (1 s, step at 0.4 s), run in this process (``workers=0``); on a
machine with more cores leave ``workers`` out, or pass ``scheduler=`` a Dask cluster (see the
sweeps page).
"""

import tempfile

import matplotlib.pyplot as plt
import numpy as np

from hydrorig.sweep import run_sweep

spec = {
    "sweep": {"name": "backpressure-bypass-gain", "scenario": "standard-step"},
    "base": {"scenario.duration": "1 s", "command.times": ["0 s", "0.4 s"]},
    "axes": {
        "load.backpressure": ["2 MPa", "5.18 MPa", "8 MPa"],
        "bypass_controller.kp": ["0.0065 V/(rad/s)", "0.013 V/(rad/s)", "0.026 V/(rad/s)"],
    },
    "metrics": {"percent_overshoot": "percent_overshoot", "rise_time": "rise_time"},
}
out = tempfile.mkdtemp()
table = run_sweep(spec, out, workers=0)
print(table.num_rows, "runs;", "columns:", ", ".join(table.column_names))

# %%
# The table as a grid (rows: backpressure, columns: gain):
df = table.to_pandas()
grid = df.pivot_table(index="load.backpressure", columns="bypass_controller.kp", values="percent_overshoot")
print(grid.round(1))

fig, ax = plt.subplots(figsize=(6, 4))
im = ax.imshow(grid.to_numpy(), origin="lower", cmap="viridis", aspect="auto")
ax.set_xticks(range(grid.shape[1]), [f"{k:g}" for k in grid.columns])
ax.set_yticks(range(grid.shape[0]), [f"{p / 1e6:g}" for p in grid.index])
ax.set_xlabel("bypass K_p [V/(rad/s)]")
ax.set_ylabel("backpressure [MPa]")
for (i, j), v in np.ndenumerate(grid.to_numpy()):
    ax.text(j, i, f"{v:.0f} %", ha="center", va="center", color="w")
fig.colorbar(im, label="percent overshoot")
fig.tight_layout()
