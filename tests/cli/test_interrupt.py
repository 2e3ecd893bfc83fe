"""Ctrl-C (SIGINT to the process group, as a terminal sends it) on ``hydrorig reproduce``:
it stops within 2 s, cancels the queued experiments, says how to rerun, and leaves no report,
no partial output and no temporary file behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(os.name != "posix", reason="process groups and SIGINT are POSIX")

#: a subset long enough to be interrupted in the middle (tens of runs), short enough for a test
SUBSET = ["--params", "thesis", "--experiment", "constant-load-campaign", "--experiment", "pump-step", "--data", "none"]


def _interrupt(out: Path, jobs: int, after: float = 1.0) -> tuple[float, float, int, str, list[str]]:
    """Start reproduce, wait until it writes, SIGINT its group; returns (seconds to the message,
    seconds to the exit, exit status, stderr, files that appeared during the run)."""
    cmd = [
        sys.executable,
        "-c",
        "from hydrorig.cli.main import app; app()",
        "reproduce",
        *SUBSET,
        "--out",
        str(out),
        "-j",
        str(jobs),
    ]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    lines: list[str] = []
    said: dict[str, float] = {}

    def read():
        for line in p.stderr:
            lines.append(line)
            if "interrupted" in line and "t" not in said:
                said["t"] = time.monotonic()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    seen: set[str] = set()
    t0 = time.monotonic()
    try:
        while not (out / "thesis").exists():  # the experiments have begun writing
            assert p.poll() is None, "".join(lines)
            assert time.monotonic() - t0 < 180, "reproduce did not start"
            time.sleep(0.02)
        time.sleep(after)
        seen = {str(q.relative_to(out)) for q in out.rglob("*")}
        assert p.poll() is None, "the subset finished before it could be interrupted"
        t_sig = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)
        p.wait(timeout=30)
        t_exit = time.monotonic()
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait()
    reader.join(5)
    return said.get("t", float("inf")) - t_sig, t_exit - t_sig, p.returncode, "".join(lines), sorted(seen)


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_stops_reproduce_within_2_s(tmp_path, jobs):
    out = tmp_path / "report"
    to_message, to_exit, rc, err, seen = _interrupt(out, jobs)
    assert seen, "nothing was running when interrupted"
    assert rc == 130, err
    assert to_message < 2.0, f"message {to_message:.2f} s after Ctrl-C"
    assert to_exit < 2.0 + 1.0, f"exit {to_exit:.2f} s after Ctrl-C (the message came after {to_message:.2f} s)"
    assert "interrupted:" in err and "cancelled" in err and "rerun the same command" in err and str(out) in err
    assert "Traceback" not in err
    assert not out.exists(), sorted(str(q) for q in out.rglob("*"))


def test_ctrl_c_keeps_what_was_there_before(tmp_path):
    """Into an existing folder: the earlier files stay, nothing new (no report, no temporary file)."""
    out = tmp_path / "report"
    out.mkdir()
    (out / "notes.txt").write_text("mine\n")
    _, to_exit, rc, err, _ = _interrupt(out, 2)
    assert rc == 130 and "Traceback" not in err, err
    assert sorted(p.name for p in out.rglob("*")) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "mine\n"
