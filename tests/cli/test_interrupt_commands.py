"""Ctrl-C (SIGINT to the process group, as a terminal sends it) on ``calibrate``, ``experiment
run`` and ``tune``: each stops within 2 s of the signal with one message that says how to go on,
exits 130, and leaves no output file, no partial folder and no temporary file behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest

import hydrorig as hr

pytestmark = pytest.mark.skipif(os.name != "posix", reason="process groups and SIGINT are POSIX")

#: a calibration with many generations (far longer than the test waits), two free parameters
TARGETS = """[calibration]
base = "thesis"
maxiter = 500
popsize = 30
local = false

[[target]]
name = "pump step rise at 6.9 MPa"
scenario = "pump-step"
set = { "command.values" = ["2 deg", "10 deg"], "bench.relief_setting" = "6.9 MPa", "scenario.duration" = "6 s" }
metric = "rise_time"
column = "swash_deg"
value = "12 ms"
tolerance = 0.05
"""


@pytest.fixture(scope="module", autouse=True)
def warm_cache():
    """Compile once in this process (the on-disk cache is shared), so that the commands below are
    interrupted while they run their work, not while numba compiles."""
    hr.simulate("pump-step", overrides={"scenario.duration": "0.8 s"})
    hr.simulate("standard-step", overrides={"scenario.duration": "0.3 s", "command.times": ["0 s", "0.1 s"]})
    # the loops the interrupted commands run (a Ctrl-C that lands in LLVM's part of a compile
    # waits for it): the campaign's quick version and the critical-gain search once through
    with tempfile.TemporaryDirectory() as d:
        for args in (
            ["experiment", "run", "constant-load-campaign", "--params", "thesis", "--quick", "--data", "none"],
            ["tune", "critical-gain", "--out", "kcr.csv"],
        ):
            subprocess.run(
                [sys.executable, "-c", "from hydrorig.cli.main import app; app()", *args, "--out", str(Path(d) / "w")]
                if args[0] == "experiment"
                else [sys.executable, "-c", "from hydrorig.cli.main import app; app()", *args],
                cwd=d,
                check=True,
                capture_output=True,
            )


@pytest.fixture(scope="module")
def started() -> float:
    """Seconds a command takes to start here (Python and hydrorig's imports), measured now: the
    signal is sent this long, plus a margin, after a command starts, so that it lands in the work."""
    t0 = time.monotonic()
    subprocess.run([sys.executable, "-c", "import hydrorig.cli.main"], check=True)
    return time.monotonic() - t0


def _tree(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def _interrupt(args: list[str], work: Path, after: float) -> tuple[float, float, int, str]:
    """Run ``hydrorig ARGS`` in ``work``; SIGINT its group ``after`` seconds after it started to
    work (its first output line or, failing that, the start); returns (seconds from the signal to
    the message, to the exit, exit status, stderr)."""
    cmd = [sys.executable, "-c", "from hydrorig.cli.main import app; app()", *args]
    p = subprocess.Popen(
        cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    lines: list[str] = []
    said: dict[str, float] = {}

    def read(stream):
        for line in stream:
            lines.append(line)
            if "interrupted" in line and "t" not in said:
                said["t"] = time.monotonic()

    readers = [threading.Thread(target=read, args=(s,), daemon=True) for s in (p.stdout, p.stderr)]
    for r in readers:
        r.start()
    try:
        time.sleep(after)
        assert p.poll() is None, "the command ended before it could be interrupted:\n" + "".join(lines)
        t_sig = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        p.wait(timeout=30)
        t_exit = time.monotonic()
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    for r in readers:
        r.join(5)
    return said.get("t", float("inf")) - t_sig, t_exit - t_sig, p.returncode, "".join(lines)


def _check(to_message: float, to_exit: float, rc: int, text: str) -> None:
    assert rc == 130, text
    assert "Traceback" not in text, text
    assert to_message < 2.0, f"message {to_message:.2f} s after Ctrl-C:\n{text}"
    assert to_exit < 3.0, f"exit {to_exit:.2f} s after Ctrl-C:\n{text}"
    assert text.count("interrupted") == 1, text


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_calibrate(tmp_path, started, jobs):
    (tmp_path / "targets.toml").write_text(TARGETS)
    before = _tree(tmp_path)
    args = ["calibrate", "--targets", "targets.toml", "--free", "swashplate.viscous[0.1:0.6]"]
    args += ["--free", "fluid.bulk_modulus[0.5 GPa:1.45 GPa]", "--out", "cal.toml", "--report", "cal.json"]
    args += ["-j", str(jobs)]
    res = _interrupt(args, tmp_path, after=started + 2.0 + jobs)
    _check(*res)
    assert _tree(tmp_path) == before, "something was left behind"


def test_ctrl_c_stops_experiment_run(tmp_path, started):
    before = _tree(tmp_path)
    args = ["experiment", "run", "constant-load-campaign", "--params", "thesis", "--out", "exp", "--data", "csv"]
    res = _interrupt(args, tmp_path, after=started + 2.0)
    _check(*res)
    assert _tree(tmp_path) == before, "something was left behind"


def test_ctrl_c_stops_tune(tmp_path, started):
    before = _tree(tmp_path)
    res = _interrupt(["tune", "critical-gain", "--out", "kcr.csv"], tmp_path, after=started + 1.0)
    _check(*res)
    assert _tree(tmp_path) == before, "something was left behind"
