"""Shared fixtures of the report tests: one full reproduction for both shipped sets (figures on,
no time series), and headless Chromium."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def chromium_path() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def run_chromium(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    """Headless Chromium with the flags of a sealed test run and a fresh profile."""
    exe = chromium_path()
    if exe is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    profile = tempfile.mkdtemp(prefix="hydrorig-chromium-")
    try:
        return subprocess.run(
            [exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args], capture_output=True, text=True, timeout=timeout
        )
    finally:
        shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="session")
def chromium():
    """``chromium(*args, timeout=...)``: run headless Chromium (skips the test where it is absent)."""
    return run_chromium


@pytest.fixture(scope="session")
def both_sets(tmp_path_factory):
    """``hydrorig reproduce`` for every shipped set (the report an engineer reads)."""
    from hydrorig.report.reproduce import reproduce

    out = tmp_path_factory.mktemp("report-both")
    return reproduce(out, None, data="none", jobs=2)


@pytest.fixture(scope="session")
def report_html(both_sets) -> Path:
    return Path(both_sets.report)
