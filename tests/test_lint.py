"""ruff (lint and format) and mypy, as configured in pyproject.toml, on the whole tree.

Expected to fail while the tree is not yet clean: each test prints what remains, per file,
and passes (XPASS) once it is clean; then delete the xfail mark.  The files kept clean
already (the documentation builder, its examples, the docs tests) are checked strictly below.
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
CLEAN = [
    "src/hydrorig/docs.py",
    "docs/conf.py",
    "docs/examples",
    "docs/img/standard_test_figure.py",
    "tests/docs",
    "tests/test_lint.py",
]


def _ruff() -> list[str]:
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


def _per_file(lines: list[str], pattern: str) -> str:
    count = collections.Counter(m.group(1) for m in (re.match(pattern, s) for s in lines) if m)
    return "\n".join(f"{n:5d}  {f}" for f, n in count.most_common()) + f"\n{sum(count.values())} in {len(count)} files"


@pytest.mark.xfail(strict=False, reason="tree not yet clean")
def test_ruff_lint():
    p = _run(_ruff() + ["check", "--output-format", "concise", "src", "tests", "docs", "benchmarks"])
    assert p.returncode == 0, _per_file(p.stdout.splitlines(), r"^([^:]+):\d+:\d+: ")


@pytest.mark.xfail(strict=False, reason="tree not yet clean")
def test_ruff_format():
    p = _run(_ruff() + ["format", "--check", "src", "tests", "docs", "benchmarks"])
    assert p.returncode == 0, _per_file(p.stdout.splitlines(), r"^Would reformat: (.+)$")


@pytest.mark.xfail(strict=False, reason="tree not yet clean")
def test_mypy():
    p = _run(_mypy())
    assert p.returncode == 0, _per_file(p.stdout.splitlines(), r"^([^:]+):\d+: error")


def test_the_clean_files_stay_clean():
    p = _run(_ruff() + ["check", *CLEAN])
    assert p.returncode == 0, p.stdout
    p = _run(_ruff() + ["format", "--check", *CLEAN])
    assert p.returncode == 0, p.stdout
    p = _run(_mypy() + ["src/hydrorig/docs.py"])
    assert p.returncode == 0, p.stdout
