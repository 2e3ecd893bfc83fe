"""
Reading a sweep's results with pandas and pyarrow
=================================================

A sweep folder holds ``results.parquet`` (one row per run: its index and id, every axis value
in SI and as written, the metrics, the status), the finished batches in ``runs/`` and, with
``keep_series``, each run's time series in ``series/<run_id>.parquet``.  Any Parquet reader
opens them; the unit of each varied key is in its field's metadata, the sweep, the base
scenario and the parameter set in the schema's.
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd
import pyarrow.parquet as pq

from hydrorig.sweep import read_results, run_sweep

out = Path(tempfile.mkdtemp())
run_sweep(
    {
        "sweep": {
            "name": "two-loads",
            "scenario": "standard-step",
            "keep_series": True,
            "series_columns": ["motor_speed_rad_s", "pump_pressure_Pa"],
        },
        "base": {"scenario.duration": "1 s", "command.times": ["0 s", "0.4 s"]},
        "axes": {"load.backpressure": ["2 MPa", "8 MPa"]},
        "metrics": {"percent_overshoot": "percent_overshoot", "steady_speed": "steady_speed"},
    },
    out,
    workers=0,
)
print(sorted(p.name for p in out.iterdir()))

# %%
# With pandas:
df = pd.read_parquet(out / "results.parquet")
print(df[["run_id", "load.backpressure", "percent_overshoot", "steady_speed", "status"]])

# %%
# With pyarrow (``hydrorig.sweep.read_results`` is the same table), and the column metadata:
table = read_results(out)
field = table.schema.field("load.backpressure")
print(field, field.metadata)
meta = pq.read_schema(out / "results.parquet").metadata or {}
print({k.decode(): v.decode()[:80] for k, v in meta.items()})

# %%
# A kept time series of each run:
fig, ax = plt.subplots(figsize=(7, 4))
for run_id, p in zip(df["run_id"], df["load.backpressure"]):
    s = pd.read_parquet(out / "series" / f"{run_id}.parquet")
    ax.plot(s["t_s"], s["motor_speed_rad_s"], label=f"{p / 1e6:g} MPa")
ax.set_xlabel("t [s]")
ax.set_ylabel("motor speed [rad/s]")
ax.legend(title="backpressure")
fig.tight_layout()
