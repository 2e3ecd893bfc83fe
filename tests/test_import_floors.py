"""The package's floors (hydrorig.floors): each subpackage imports alone, no module imports one
on a higher floor (at its top or inside a function), and no modules import each other."""

import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import hydrorig
from hydrorig import floors as F

SRC = Path(hydrorig.__file__).resolve().parents[1]
SUBPACKAGES = sorted(m.name for m in pkgutil.iter_modules(hydrorig.__path__))


@pytest.mark.parametrize("name", SUBPACKAGES)
def test_each_subpackage_imports_alone(name):
    r = subprocess.run([sys.executable, "-c", f"import hydrorig.{name}"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]


def test_every_subpackage_has_a_floor():
    missing = [n for n in SUBPACKAGES if F.floor_of(f"hydrorig.{n}") is None]
    assert not missing, f"add these to hydrorig.floors.FLOORS: {missing}"


def test_no_module_imports_a_higher_floor():
    assert F.check_tree(SRC) == []


def test_no_import_cycles():
    assert F.cycles(F.module_graph(SRC)) == []


# ------------------------------------------------------------------ the checker itself
def test_checker_catches_an_upward_import_at_the_top():
    src = "from ..report import html\n"
    (v,) = F.check_source(src, "hydrorig.engine.result")
    assert "hydrorig.engine.result:1 imports hydrorig.report" in v and "'engine'" in v and "'report'" in v


def test_checker_catches_an_upward_import_inside_a_function():
    src = "import math\n\n\ndef f():\n    from ...plotting import published\n    from ...claims import evaluate\n"
    (v,) = F.check_source(src, "hydrorig.experiments.procedures.step")
    assert "hydrorig.claims" in v and "inside a function" in v and ":6 " in v


def test_checker_catches_absolute_and_typing_imports():
    src = "from typing import TYPE_CHECKING\nimport hydrorig.cli.main\nif TYPE_CHECKING:\n    from hydrorig.report import html\n"
    v = F.check_source(src, "hydrorig.params.loader")
    assert len(v) == 2 and "at the top" in v[0] and "for typing" in v[1]


def test_checker_allows_own_and_lower_floors():
    src = (
        "from __future__ import annotations\nimport numpy as np\nfrom . import spec\nfrom ..engine import simulate\n"
        "from ... import tuning\nimport hydrorig\n\n\ndef g():\n    from ...units import to_si\n"
    )
    assert F.check_source(src, "hydrorig.experiments.procedures.step") == []


def test_checker_names_a_subpackage_without_a_floor():
    (v,) = F.check_source("import math\n", "hydrorig.newthing.mod")
    assert "no floor" in v


def test_cycles_found():
    g = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert F.cycles(g) == [["a", "b", "c"]]
    assert F.cycles({"a": {"b"}, "b": set()}) == []


def test_a_planted_violation_in_a_tree_is_caught(tmp_path):
    pkg = tmp_path / "hydrorig"
    (pkg / "engine").mkdir(parents=True)
    (pkg / "report").mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "report" / "__init__.py").write_text("from ..engine import core\n")
    (pkg / "engine" / "__init__.py").write_text("")
    (pkg / "engine" / "core.py").write_text("def f():\n    from ..report import x\n")
    (v,) = F.check_tree(tmp_path)
    assert v.startswith("hydrorig.engine.core:2 imports hydrorig.report inside a function")
    (pkg / "engine" / "core.py").write_text("from ..report import x\n")
    assert F.cycles(F.module_graph(tmp_path)) == [["hydrorig.engine.core", "hydrorig.report"]]
