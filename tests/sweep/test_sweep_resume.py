"""Nothing lost: a sweep killed with SIGKILL mid-run and rerun into the same folder ends with
exactly the table of an uninterrupted sweep (no run duplicated, none missing)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from sweep_helpers import rows

from hydrorig.sweep import execute_sweep, load_sweep

# 40 runs of 12 s simulated time (about 20 ms each), one run per batch: the sweep takes long
# enough to be killed after its first part files and well before its end.
SPEC = """
[sweep]
name = "kill-me"
scenario = "standard-step"
batch = 1
[base]
"scenario.duration" = "12 s"
"command.times" = ["0 s", "0.5 s"]
[axes]
"load.backpressure" = { start = "0.5 MPa", step = "0.5 MPa", num = 20 }
"bypass.enabled" = [true, false]
[metrics]
rise_time = "rise_time"
percent_overshoot = "percent_overshoot"
peak_pressure = { recipe = "max", column = "pump_pressure_Pa" }
eta = { recipe = "relative_efficiency", window = "whole", method = "ratio_of_means" }
"""


def _parts(out: Path) -> list[Path]:
    d = out / "runs"
    return sorted(d.glob("part-*.parquet")) if d.is_dir() else []


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_sigkill_then_resume_gives_the_uninterrupted_table(tmp_path):
    spec = tmp_path / "kill-me.toml"
    spec.write_text(SPEC)
    n = load_sweep(spec).n_runs
    killed = tmp_path / "killed"
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hydrorig.cli.main",
            "sweep",
            str(spec),
            "--out",
            str(killed),
            "--workers",
            "2",
            "--quiet",
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        t_end = time.monotonic() + 120
        while not _parts(killed) and proc.poll() is None and time.monotonic() < t_end:
            time.sleep(0.002)
        assert proc.poll() is None, "the sweep ended before it could be killed: " + proc.stderr.read().decode()[-2000:]
        os.killpg(proc.pid, signal.SIGKILL)  # the whole session: main process, fork server, workers
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    before = _parts(killed)
    print(f"killed after {len(before)} of {n} runs")
    assert 1 <= len(before) < n
    assert not (killed / "results.parquet").exists()
    done_before = {r for p in before for r in pq.read_table(p).column("run_id").to_pylist()}

    resumed = execute_sweep(spec, killed, workers=2)
    assert resumed.stats.reused == len(done_before)
    assert resumed.stats.new == n - len(done_before)
    clean = execute_sweep(spec, tmp_path / "clean", workers=2)
    assert clean.stats.new == n

    got, want = rows(resumed.table), rows(clean.table)
    assert got == want
    ids = [r["run_id"] for r in got]
    assert len(ids) == len(set(ids)) == n
    assert [r["run_index"] for r in got] == list(range(n))
    assert rows(pq.read_table(killed / "results.parquet")) == want
    # every run is in exactly one part file: the finished ones were not redone
    in_parts = [r for p in _parts(killed) for r in pq.read_table(p).column("run_id").to_pylist()]
    assert sorted(in_parts) == sorted(ids)
    # no temporary files left behind
    assert not [p for p in (killed / "runs").iterdir() if p.name.startswith(".")]


def test_rerun_of_a_finished_sweep_does_nothing(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.replace('"12 s"', '"0.6 s"').replace("num = 20", "num = 3"))
    first = execute_sweep(spec, tmp_path / "o", workers=0)
    parts = _parts(tmp_path / "o")
    again = execute_sweep(spec, tmp_path / "o", workers=0)
    assert again.stats.new == 0 and again.stats.reused == first.stats.total
    assert rows(again.table) == rows(first.table)
    assert _parts(tmp_path / "o") == parts


def test_extending_an_axis_reuses_the_finished_runs(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.replace('"12 s"', '"0.6 s"').replace("num = 20", "num = 3"))
    execute_sweep(spec, tmp_path / "o", workers=0)
    spec.write_text(SPEC.replace('"12 s"', '"0.6 s"').replace("num = 20", "num = 4"))
    more = execute_sweep(spec, tmp_path / "o", workers=0)
    assert more.stats.reused == 6 and more.stats.new == 2
    assert rows(more.table) == rows(execute_sweep(spec, tmp_path / "fresh", workers=0).table)


def test_a_second_sweep_into_a_locked_folder_is_refused(tmp_path):
    from hydrorig.sweep import SweepError
    from hydrorig.sweep.store import Store

    spec = tmp_path / "s.toml"
    spec.write_text(SPEC.replace('"12 s"', '"0.6 s"').replace("num = 20", "num = 1"))
    with Store(tmp_path / "o"):
        with pytest.raises(SweepError, match="another sweep is writing"):
            execute_sweep(spec, tmp_path / "o", workers=0)
