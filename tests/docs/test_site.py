"""The documentation site, built here and opened from file:// in Debian's headless Chromium.

The site is built from a copy of ``docs/`` into a temporary folder, warnings as errors,
with the tutorials not executed (``-D plot_gallery=0``: ``make docs`` executes them), so
that the test does not touch the source tree's generated folders. Every request that is not
file:// is blocked and recorded: the site must make none (no CDN, no web font), log no
console error, and its search must find "e-stop".
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from offline_browser import ARGS, CHROMIUM, offline, require_chromium

ROOT = Path(__file__).resolve().parents[2]
PAGES = ["index.html", "guide/estop.html", "reference/scenario.html", "reference/api.html",
         "explanation/how-it-works.html", "auto_tutorials/index.html"]


def _needs(module: str, what: str):
    try:
        return __import__(module)
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail(f"{what} is missing under CI: make test installs the 'docs' extra")
        pytest.skip(f"needs {what}")


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    _needs("sphinx", "the 'docs' extra (sphinx)")
    root = tmp_path_factory.mktemp("site")
    source = root / "docs"
    shutil.copytree(ROOT / "docs", source, ignore=shutil.ignore_patterns(
        "_build", "auto_tutorials", "_generated", "__pycache__"))
    out = root / "html"
    run = subprocess.run([sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b",
                          "html", "-D", "plot_gallery=0", str(source), str(out)],
                         capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-6000:]
    return out


@pytest.fixture(scope="module")
def browser():
    require_chromium()
    _needs("playwright", "the 'browser-test' extra (playwright)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        try:
            yield browser
        finally:
            browser.close()


def _open(browser, url: str):
    """A page at ``url`` with every non-file:// request blocked and recorded: (page,
    requests, console errors)."""
    page = browser.new_page(viewport={"width": 1280, "height": 900})
    requests, errors = offline(page)
    page.goto(url, wait_until="load")
    return page, requests, errors


@pytest.mark.parametrize("name", PAGES)
def test_a_page_loads_from_file_with_no_request_and_no_console_error(site, browser, name):
    page, requests, errors = _open(browser, (site / name).as_uri())
    try:
        page.wait_for_timeout(300)  # scripts that run after load (furo's, MathJax's)
        assert page.title()
        assert requests == []
        assert errors == []
    finally:
        page.close()


def test_the_equations_are_typeset_offline(site, browser):
    """MathJax comes with the site: the ZMP's equations are drawn as SVG, with no web font."""
    page, requests, errors = _open(browser, (site / "explanation" / "how-it-works.html").as_uri())
    try:
        page.wait_for_function(
            "() => document.querySelectorAll('mjx-container svg').length >= 4", timeout=20_000)
        assert requests == [] and errors == []
    finally:
        page.close()


def test_the_search_finds_the_e_stop_pages(site, browser):
    page, requests, errors = _open(browser, (site / "search.html").as_uri() + "?q=e-stop")
    try:
        # Sphinx shows one result per 5 ms timer and then writes its summary: wait for the
        # summary, not the first result, or the list is read half-filled.
        page.wait_for_function(
            "() => (document.querySelector('.search-summary')?.innerText || '')"
            ".startsWith('Search finished')", timeout=20_000)
        results = page.locator("#search-results li").all_inner_texts()
        assert any("e-stop" in r.lower() for r in results), results
        titles = page.locator("#search-results li a").all_inner_texts()
        assert any("emergency stops" in t.lower() for t in titles), titles
        assert requests == []
        assert errors == []
    finally:
        page.close()
