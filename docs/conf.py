"""Sphinx configuration of ballast's documentation site (``make docs``).

Built offline with warnings as errors: furo, MyST Markdown pages, a sphinx-gallery of
tutorials executed at build (one that raises fails the build), autodoc with numpydoc, and
the scenario and command references generated from the program (``_ext/ballast_docs.py``).
Nothing is loaded from a CDN: MathJax comes from the ``sphinx-mathjax-offline`` package and
is copied into the site.
"""

from __future__ import annotations

import importlib.util
import logging
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("MPLBACKEND", "Agg")
logging.getLogger("toppra").setLevel(logging.WARNING)  # its INFO lines, once per search

import ballast  # noqa: E402

project = "ballast"
author = "the ballast developers"
copyright = "the ballast developers"  # noqa: A001
release = version = ballast.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
    "ballast_docs",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = [
    "_build", "_ext", "tutorials", "reference/_generated", "auto_tutorials/*.ipynb",
    "auto_tutorials/*.py", "auto_tutorials/*.zip", "**/*.md5", "figures",
]
templates_path: list[str] = []
language = "en"
nitpicky = False

# MyST: Markdown pages with anchors on headings, ::: fences and definition lists
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3

# autodoc + numpydoc: the docstrings' own sections, no member tables of their own
autodoc_member_order = "bysource"
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# MathJax, offline: the SVG renderer needs no web fonts (a font from file:// is a
# cross-origin request Chromium refuses, with a console error)
_mathjax = importlib.util.find_spec("sphinx-mathjax-offline")
if _mathjax is None or _mathjax.origin is None:
    raise RuntimeError("make docs needs the 'docs' extra (sphinx-mathjax-offline is missing)")
mathjax_path = "mathjax/tex-svg.js"

# the tutorials: executed at build; one that raises fails the build
sphinx_gallery_conf = {
    "examples_dirs": ["tutorials"],
    "gallery_dirs": ["auto_tutorials"],
    "filename_pattern": r"/tutorial_",
    "ignore_pattern": r"__init__\.py",
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": True,
    "only_warn_on_example_error": False,
    "download_all_examples": False,
    "remove_config_comments": True,
    "show_memory": False,
    "write_computation_times": False,  # its pages load DataTables from a CDN
    "show_signature": False,
    "capture_repr": ("_repr_html_", "__repr__"),
    "image_scrapers": ("matplotlib", "ballast_docs"),  # ballast_docs: plots' own Figures
    "matplotlib_animations": False,
    "backreferences_dir": None,
    "plot_gallery": "True",
    "reset_modules": ("matplotlib",),
    "run_stale_examples": True,  # every build runs every tutorial: one that breaks fails it
}

# the site: furo, its own search; every asset local
html_theme = "furo"
html_title = f"ballast {release}"
html_static_path = [str(Path(_mathjax.origin).parent / "static")]
html_show_sourcelink = False
html_copy_source = False
html_show_search_summary = False  # a summary is a fetch() of the page: refused from file://
html_last_updated_fmt = None
html_theme_options = {
    "navigation_with_keys": True,
    "top_of_page_buttons": [],
}
