"""Sphinx configuration of the ctilc documentation (``make docs`` builds it with warnings as errors)."""

from __future__ import annotations

import os
import sys
import types
from pathlib import Path

# The BLAS thread settings of the CLI, before numpy loads (autodoc imports every module).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import ilc_analysis  # noqa: E402

# ``python -m ctilc_runtime.cli`` runs the CLI on import: autosummary's walk over the packages must not.
sys.modules.setdefault("ctilc_runtime.cli.__main__", types.ModuleType("ctilc_runtime.cli.__main__"))

project = "ctilc"
author = "the ctilc authors"
copyright = "2026, the ctilc authors"  # noqa: A001 - Sphinx's name
release = ilc_analysis.__version__
version = ".".join(release.split(".")[:2])

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinxarg.ext",
    "ctilc_docs",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "build", "conftest.py", "README.md"]
templates_path: list[str] = []

# MyST: $...$ maths, ::: fences, definition lists, heading anchors for [text](page.md#anchor) links.
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist", "fieldlist", "attrs_inline"]
myst_heading_anchors = 3

# API reference: docs/reference/api/ has one page per module (generated at every build, git-ignored);
# autosummary draws the tables of names.
autosummary_generate = False     # the module pages are written by ctilc_docs (see there)
autosummary_imported_members = False
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"            # the numpydoc Parameters sections carry the types
autodoc_mock_imports: list[str] = []
numpydoc_show_class_members = False   # autosummary of class members would document them twice
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "furo"
html_title = f"ctilc {release}"
html_static_path: list[str] = []
html_show_sourcelink = False
