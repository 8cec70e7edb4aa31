"""Sphinx extension of ballast's site: the generated reference pages and the docstrings'
references.

- At ``builder-inited`` it writes ``reference/_generated/scenario.md`` and ``cli.md``
  (:mod:`reference_pages`), which ``reference/scenario.md`` and ``reference/cli.md``
  include; a file is rewritten only when its text changes.
- At ``autodoc-process-docstring`` a ``SPEC §N`` still in a docstring (the internal
  specification's section, which users do not have) becomes a link to the page that holds
  it, so that the API reference sends users to pages they have; and an absolute value
  written ``|a − b|`` (reStructuredText would read a substitution) is escaped. Each
  docstring so changed is logged (``-v`` shows it): the lasting fix is in the docstring.
- :func:`_get_sg_image_scraper` is the tutorials' image scraper for sphinx-gallery:
  ballast's plots return :class:`matplotlib.figure.Figure` objects that pyplot does not
  manage, which sphinx-gallery's own matplotlib scraper does not see; this one saves every
  such figure a tutorial's block left in its globals, once.
"""

from __future__ import annotations

import re
from pathlib import Path

import reference_pages
from sphinx.util import logging

logger = logging.getLogger(__name__)
_ABSOLUTE = re.compile(r"(?<![\\\w|`])\|([^|\s`][^|`]*?[^|\s`]|[^|\s`])\|(?![\w|_`])")

GENERATED = ("scenario", "cli")


def _write_if_changed(path: Path, text: str) -> None:
    if not path.exists() or path.read_text(encoding="utf-8") != text:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")


def generate(app) -> None:
    out = Path(app.srcdir) / "reference" / "_generated"
    head = "<!-- generated at build by docs/_ext/reference_pages.py: do not edit -->\n\n"
    _write_if_changed(out / "scenario.md", head + reference_pages.scenario_reference())
    _write_if_changed(out / "cli.md", head + reference_pages.cli_reference())


def _docstring(app, what, name, obj, options, lines) -> None:
    changed = []
    math_indent = None  # inside a ``.. math::`` block: its directive's indentation
    for i, line in enumerate(lines):
        indent = len(line) - len(line.lstrip())
        if math_indent is not None and line.strip() and indent <= math_indent:
            math_indent = None
        if line.lstrip().startswith(".. math::"):
            math_indent = indent
        if math_indent is not None:
            continue
        new = reference_pages.spec_to_rst(line) if "SPEC §" in line else line
        if "|" in new and not new.lstrip().startswith(("|", "+")):
            new = _ABSOLUTE.sub(lambda m: f"\\|{m.group(1)}\\|", new)
        if new != line:
            changed.append(line.strip())
            lines[i] = new
    if changed:
        logger.verbose("docstring of %s rewritten for Sphinx: %s", name, "; ".join(changed))


def _scrape_figures(block, block_vars, gallery_conf, **kwargs):
    """Save the matplotlib figures a tutorial's block left in its globals (see the module's
    docstring) and return their reST."""
    from matplotlib.figure import Figure
    from sphinx_gallery.scrapers import figure_rst

    seen = _SEEN.setdefault(block_vars["src_file"], [])
    paths = []
    for value in list(block_vars["example_globals"].values()):
        if isinstance(value, Figure) and not any(value is f for f in seen):
            seen.append(value)
            path = next(block_vars["image_path_iterator"])
            value.savefig(path, dpi=100)
            paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])


_SEEN: dict[str, list] = {}  # a tutorial's file → the figures already saved


def _get_sg_image_scraper():
    """sphinx-gallery's entry point for ``image_scrapers = ("ballast_docs",)``."""
    return _scrape_figures


def setup(app):
    app.connect("builder-inited", generate)
    app.connect("autodoc-process-docstring", _docstring)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
