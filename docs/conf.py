"""Sphinx configuration of the granwaves documentation.

Build (warnings are errors; the tutorial is executed, never cached):

    .venv/bin/sphinx-build -W --keep-going -b html docs docs/_build/html

Sphinx rather than MkDocs: the API reference comes from the docstrings (autodoc), the
tutorial is a MyST notebook that myst-nb executes at every build, and the pages are
MyST markdown like the README. The theme is pydata-sphinx-theme, the one of NumPy,
SciPy, pandas and matplotlib.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # granwaves from this checkout

from granwaves import __version__  # noqa: E402
from granwaves.docsgen import cli_reference, scenario_reference  # noqa: E402

project = "granwaves"
author = "the granwaves developers"
release = version = __version__

extensions = ["myst_nb", "sphinx.ext.autodoc", "sphinx.ext.mathjax"]
source_suffix = {".md": "myst-nb", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "_generated",
    "README.md",
    "report/runs",
    "report/fdtube",
    "report/errors.log",
    "calibration/*.md",  # the calibrations' own summary.md files (docs/calibration.md cites them)
    "**/.ipynb_checkpoints",
]

myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 4

# the tutorial runs a real (short) simulation at every build, so the docs cannot rot
nb_execution_mode = "force"
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False}

html_theme = "pydata_sphinx_theme"
html_title = f"granwaves {version}"
html_theme_options = {
    "navigation_with_keys": False,
    "show_toc_level": 2,
}
html_static_path: list[str] = []


def _write_generated(app) -> None:
    """docs/_generated/*.md from the schema table and the argument parsers."""
    out = HERE / "_generated"
    out.mkdir(exist_ok=True)
    for name, text in (
        ("scenario_keys.md", scenario_reference()),
        ("cli_commands.md", cli_reference()),
    ):
        path = out / name
        if not path.exists() or path.read_text() != text:  # unchanged: no rebuild
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", _write_generated)
    return {"parallel_read_safe": True}
