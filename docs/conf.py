"""Sphinx configuration of hydrorig's documentation site (build: ``python -m hydrorig.docs``)."""

from __future__ import annotations

import os
import re
from importlib.metadata import version as _version
from pathlib import Path

HERE = Path(__file__).resolve().parent
os.environ.setdefault("MPLBACKEND", "Agg")

import hydrorig.docs  # noqa: E402  (after the backend is chosen)

project = "hydrorig"
author = "hydrorig contributors"
copyright = "hydrorig contributors; the thesis: its author"
release = _version("hydrorig")
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "examples/README.rst",
    "sg_execution_times.rst",
    "Thumbs.db",
    ".DS_Store",
    "**/*.ipynb",
    "**/*.py.md5",
    "auto_examples/*.py",
    "auto_examples/*.zip",
]
templates_path: list[str] = []

# MyST: the notes are plain Markdown; headings get anchors (conventions.md links to #units)
myst_heading_anchors = 3
myst_enable_extensions = ["colon_fence", "deflist", "dollarmath"]
suppress_warnings = ["myst.header"]  # the notes start at ## under their # title (no ###-before-## jumps)

# autodoc / napoleon: NumPy-style sections where a docstring has them, plain prose elsewhere
autodoc_member_order = "bysource"
autodoc_typehints = "signature"
autodoc_default_options = {"exclude-members": "__init__, __new__"}
autodoc_mock_imports = ["panel", "bokeh"]
napoleon_google_docstring = False
napoleon_numpy_docstring = True
napoleon_use_rtype = False

# sphinx-gallery: docs/examples/*.py run at build time (short runs; set the order by file name)
sphinx_gallery_conf = {
    "examples_dirs": "examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/plot_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "show_memory": False,
    "reset_modules": ("matplotlib",),
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "capture_repr": ("_repr_html_", "__repr__"),
    "min_reported_time": 1,
    "write_computation_times": False,
}

html_theme = "pydata_sphinx_theme"
html_title = f"hydrorig {release}"
html_static_path: list[str] = []
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
    "header_links_before_dropdown": 6,
    "secondary_sidebar_items": ["page-toc"],
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
html_sidebars = {"index": [], "getting-started": []}
html_show_sourcelink = True


def _generate(app: object) -> None:
    hydrorig.docs.generate(HERE)


def _rst_safe(app: object, what: str, name: str, obj: object, options: object, lines: list[str]) -> None:
    """Docstrings are prose reST: read them as meant (hydrorig.docs.rst_safe), before napoleon."""
    lines[:] = hydrorig.docs.rst_safe("\n".join(lines)).split("\n")


_ANCHOR = re.compile(r'^<a id="([A-Za-z][\w-]*)"></a>[ \t]*$', re.M)


def _anchors(app: object, docname: str, source: list[str]) -> None:
    """The notes mark sections with ``<a id="name"></a>`` (for code hosts); MyST reads the same
    place as a target ``(name)=``, so that ``[text](#name)`` resolves in the site too."""
    source[0] = _ANCHOR.sub(lambda m: f"({m.group(1)})=", source[0])


def setup(app):  # noqa: ANN001, ANN201
    app.connect("builder-inited", _generate)
    app.connect("source-read", _anchors)
    app.connect("autodoc-process-docstring", _rst_safe, priority=400)
    return {"parallel_read_safe": True}
