"""Sphinx configuration of the API reference (``make docs``; warnings are errors)."""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))  # the checkout's drake_snake
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")

import drake_snake  # noqa: E402

project = "drake_snake"
author = "drake_snake authors"
release = version = drake_snake.__version__
copyright = "drake_snake authors, BSD-3-Clause"

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "pydrake_system",
    "cli_help",
]
# the Markdown pages (ARCHITECTURE.md, bench/) are read on GitHub, not built here
source_suffix = {".rst": "restructuredtext"}
exclude_patterns = ["_build", "bench", "images"]
root_doc = "index"

autodoc_default_options = {
    "members": True,
    "show-inheritance": True,
    "member-order": "bysource",
}
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autoclass_content = "both"
autodoc_preserve_defaults = True
# a type hint that names a class Sphinx cannot resolve stays text: only reST errors and
# broken directives fail the build, not unresolved cross-references (nitpicky off)
nitpicky = False
napoleon_google_docstring = True
napoleon_numpy_docstring = False

html_theme = "alabaster"
html_title = f"drake_snake {release}"
html_static_path: list[str] = []
