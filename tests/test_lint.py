"""ruff (lint and format) and mypy, as configured in pyproject.toml, on the whole tree.

The tree is clean: any finding fails, and the message lists what remains, per file.  The checks
need the ``test`` extras (``pip install -e ".[test]"``, which bring ruff and mypy); without ruff
or mypy the tests that need it are skipped.
"""

from __future__ import annotations

import collections
import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TREE = ["src", "tests", "docs", "benchmarks"]


def _ruff() -> list[str]:
    if importlib.util.find_spec("ruff") is not None:
        return [sys.executable, "-m", "ruff"]
    exe = shutil.which("ruff")
    if exe is None:
        pytest.skip('ruff is not installed (pip install -e ".[test]")')
    return [exe]


def _mypy() -> list[str]:
    if importlib.util.find_spec("mypy") is None:
        pytest.skip('mypy is not installed (pip install -e ".[test]")')
    return [sys.executable, "-m", "mypy"]


def _run(cmd: list[str]) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=900)


def _per_file(p: subprocess.CompletedProcess, pattern: str) -> str:
    lines = p.stdout.splitlines()
    count = collections.Counter(m.group(1) for m in (re.match(pattern, s) for s in lines) if m)
    per_file = "\n".join(f"{n:5d}  {f}" for f, n in count.most_common())
    return f"{per_file}\n{sum(count.values())} in {len(count)} files\n\n{p.stdout[-4000:]}{p.stderr[-2000:]}"


def test_ruff_lint():
    p = _run(_ruff() + ["check", "--output-format", "concise", *TREE])
    assert p.returncode == 0, _per_file(p, r"^([^:]+):\d+:\d+: ")


def test_ruff_format():
    p = _run(_ruff() + ["format", "--check", *TREE])
    assert p.returncode == 0, _per_file(p, r"^(?:Would reformat: |\s*--> )([^:]+?)(?::\d+:\d+)?$")


def test_mypy():
    p = _run(_mypy())
    assert p.returncode == 0, _per_file(p, r"^([^:]+):\d+: error")
