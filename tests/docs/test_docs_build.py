"""The documentation site builds with no warning, and every example of its gallery runs.

The documented command, ``python -m hydrorig.docs``, builds the site from ``docs/`` with every
warning an error (Sphinx ``-W``) and runs every ``docs/examples/plot_*.py`` (sphinx-gallery);
here it builds into a temporary folder.  Skipped, with the reason, where the doc tools (the
``test`` extras) are not installed.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
TOOLS = ("sphinx", "myst_parser", "pydata_sphinx_theme", "sphinx_gallery", "pandas")
MISSING = [m for m in TOOLS if importlib.util.find_spec(m) is None]

pytestmark = pytest.mark.skipif(
    bool(MISSING), reason=f'doc tools not installed ({", ".join(MISSING)}): pip install -e ".[test]"'
)


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "MPLBACKEND": "Agg", "PYTHONWARNINGS": "ignore::DeprecationWarning"}
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-m", "hydrorig.docs", "--out", str(out), "--quiet", "--rerun-examples"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    took = time.perf_counter() - t0
    assert proc.returncode == 0, (
        f"docs build failed (rc {proc.returncode}):\n{proc.stdout[-4000:]}\n{proc.stderr[-8000:]}"
    )
    print(f"docs built in {took:.0f} s")
    return out


def test_the_site_builds_with_no_warning(site):
    for page in (
        "index",
        "getting-started",
        "parameters",
        "scenarios",
        "components",
        "controllers",
        "api",
        "modelling",
        "conventions",
        "glossary",
        "circuits",
        "identify",
        "tuning",
        "sweeps",
        "experiments",
        "report",
        "analyze",
        "exports",
        "dashboard",
        "keys",
        "citing",
        "contributing",
        "changelog",
    ):
        assert (site / f"{page}.html").exists(), page


def test_every_example_ran_and_drew(site):
    examples = sorted((DOCS / "examples").glob("plot_*.py"))
    assert len(examples) >= 7
    for ex in examples:
        html = (site / "auto_examples" / f"{ex.stem}.html").read_text(encoding="utf-8")
        assert "sphx-glr-script-out" in html or "sphx-glr-single-img" in html, ex.name
        assert "Traceback" not in html, ex.name
        assert "Warning: " not in html, f"{ex.name} printed a warning"
    images = list((site / "_images").glob("sphx_glr_plot_*.png"))
    assert len(images) >= 6


def test_generated_pages_follow_the_code(site):
    import hydrorig.docs as d

    for m in d.component_modules():
        html = (site / "components" / f"{m}.html").read_text(encoding="utf-8")
        assert f"hydrorig.components.{m}" in html
    pump = (site / "components" / "pump.html").read_text(encoding="utf-8")
    assert "pump.piston_area" in pump and "Eq B.13" in pump and "delivered_flow" in pump
    for m in d.controller_modules():
        assert (site / "controllers" / f"{m}.html").exists(), m
    for pkg in d.api_packages():
        assert (site / "api" / f"{pkg}.html").exists(), pkg
    api = (site / "api" / "hydrorig.html").read_text(encoding="utf-8")
    assert 'id="hydrorig.simulate"' in api and 'id="hydrorig.ParameterSet"' in api
    keys = (site / "reference" / "parameter-keys.html").read_text(encoding="utf-8")
    assert "fluid.bulk_modulus" in keys and "Appendix C (beta_e)" in keys


def test_the_docstring_reader_keeps_markup_and_escapes_accidents():
    from hydrorig.docs import rst_safe

    text = rst_safe(
        "Gas law:\n    p = p_0 (V_0/V)^n\nfor |x| > 0 and **kwargs.\n- a\n- b\nEnd, see ``a|b`` and :func:`f`."
    )
    assert "Gas law::\n\n    p = p_0" in text
    assert "\\|x\\|" in text and "\\*\\*kwargs" in text
    assert "\n\n- a\n- b\n\nEnd" in text
    assert "``a|b``" in text and ":func:`f`" in text
    numpy = "Summary.\n\nParameters\n----------\nx : float\n    The angle [rad].\n"
    assert rst_safe(numpy) == numpy
