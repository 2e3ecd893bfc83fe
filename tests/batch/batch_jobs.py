"""Jobs of the batch tests (module-level functions, importable by the worker processes)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path


def square_plus(shared, x):
    """x^2 + shared, with the worker's pid."""
    return x * x + shared, os.getpid()


def die_once(marker_dir: str, x: int, die_on: int, times: int = 1):
    """Kill this worker process (SIGKILL) the first ``times`` times it runs ``die_on``; then x^2."""
    if x == die_on:
        d = Path(marker_dir)
        n = len(list(d.glob(f"died-{x}-*")))
        if n < times:
            (d / f"died-{x}-{n}").touch()
            os.kill(os.getpid(), signal.SIGKILL)
    return x * x


def slow_mark(marker_dir: str, x: int, seconds: float = 0.2):
    """Leave a marker that item x started, then sleep."""
    (Path(marker_dir) / f"started-{x}").touch()
    time.sleep(seconds)
    return x
