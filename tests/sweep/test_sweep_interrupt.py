"""Ctrl-C: a sweep interrupted with SIGINT (as a terminal sends it to the whole foreground
group) stops promptly, runs none of its queued batches, keeps what finished, and resumes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hydrorig.sweep import execute_sweep, load_sweep

# 80 runs of 12 s simulated time (about 20 ms each), one run per batch
SWEEP_TOML = """
[sweep]
name = "interrupt-me"
scenario = "standard-step"
batch = 1
[base]
"scenario.duration" = "12 s"
"command.times" = ["0 s", "0.5 s"]
[axes]
"load.backpressure" = { start = "0.1 MPa", step = "0.1 MPa", num = 40 }
"bypass.enabled" = [true, false]
[metrics]
rise_time = "rise_time"
peak_pressure = { recipe = "max", column = "pump_pressure_Pa" }
"""


def _parts(out: Path) -> list[Path]:
    d = out / "runs"
    return sorted(d.glob("part-*.parquet")) if d.is_dir() else []


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_stops_the_sweep_promptly_and_it_resumes(tmp_path):
    spec = tmp_path / "interrupt-me.toml"
    spec.write_text(SWEEP_TOML)
    n = load_sweep(spec).n_runs
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "hydrorig.cli.main", "sweep", str(spec), "--out", str(out), "--workers", "2", "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        t_end = time.monotonic() + 120
        while not _parts(out) and proc.poll() is None and time.monotonic() < t_end:
            time.sleep(0.002)
        assert proc.poll() is None, (
            "the sweep ended before it could be interrupted: " + proc.stderr.read().decode()[-2000:]
        )
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)  # the whole group, as Ctrl-C in a terminal
        _, err = proc.communicate(timeout=30)
        dt = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert "interrupted" in err.decode()
    assert dt < 10, f"took {dt:.1f} s to stop"
    done = len(_parts(out))
    print(f"interrupted after {done} of {n} runs in {dt:.2f} s")
    assert 1 <= done < n
    assert not (out / "results.parquet").exists()
    time.sleep(1.0)
    assert len(_parts(out)) == done  # nothing ran on after the interrupt
    resumed = execute_sweep(spec, out, workers=0)
    assert resumed.stats.reused == done and resumed.stats.new == n - done
