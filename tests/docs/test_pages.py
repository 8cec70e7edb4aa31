"""The README is a front page, and the pages it and the program send users to exist.

- README.md: at most 200 lines, its Quick start the two commands, every link and image it
  has a file of the repository;
- the program's references to the documentation (``docs: guide/estop`` in a help text,
  ``:doc:`/guide/estop``` in a docstring) name pages that exist;
- no user-facing text sends users to the internal specification ("SPEC §N");
- the run-produced numbers' markers are where ``docs/readme_numbers.py`` fills them.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
README = ROOT / "README.md"
sys.path.insert(0, str(DOCS))

import readme_numbers  # noqa: E402

# the page paths the program's messages and other pages link to
PAGES = [f"guide/{p}" for p in (
    "paper", "verify", "urdf", "task", "forces", "level3", "fastest", "estop", "online", "node",
    "terrain", "collisions", "limits", "sweeps", "report", "bags", "drives", "init", "schema")] + [
    "index", "reference/scenario", "reference/cli", "reference/api", "reference/exit-status",
    "explanation/how-it-works", "explanation/paper-robot", "explanation/benchmarks"]
TUTORIALS = ["tutorial_01_urdf", "tutorial_02_fastest", "tutorial_03_estop", "tutorial_04_tray",
             "tutorial_05_online"]


def _user_pages() -> list[Path]:
    return [README, *sorted(p for p in DOCS.rglob("*.md")
                            if not {"_build", "auto_tutorials", "_generated"}
                            & set(p.relative_to(DOCS).parts))]


def test_the_readme_is_a_front_page_of_at_most_200_lines():
    assert len(README.read_text().splitlines()) <= 200


def test_the_quick_start_is_make_demo_and_make_test():
    text = README.read_text()
    block = re.search(r"## Quick start\s+```sh\n(.*?)```", text, re.S)
    assert block, "a Quick start section with a sh block"
    commands = [line.split("#")[0].strip() for line in block.group(1).splitlines()
                if line.strip()]
    assert commands == ["make demo", "make test"]


def test_every_link_and_image_of_the_readme_is_a_file_of_the_repository():
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README.read_text())
    local = [t for t in targets if "://" not in t]
    assert len(local) > 20
    missing = [t for t in local if not (ROOT / t).exists()]
    assert missing == []


def test_the_readme_links_every_capability_page():
    text = README.read_text()
    for page in PAGES:
        if page.startswith("guide/"):
            assert f"](docs/{page}.md)" in text, page


def test_the_documented_pages_exist():
    for page in PAGES:
        assert (DOCS / f"{page}.md").exists(), page
    for tutorial in TUTORIALS:
        assert (DOCS / "tutorials" / f"{tutorial}.py").exists(), tutorial


def test_the_program_s_references_to_the_docs_name_pages_that_exist():
    """``docs: guide/x`` (help texts, errors) and ``:doc:`/guide/x``` (docstrings) in
    src/ballast name a page of docs/."""
    refs = set()
    for path in (ROOT / "src" / "ballast").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        refs |= {(path.name, m) for m in re.findall(
            r"docs: ((?:guide|reference|explanation)/[\w-]+)", text)}
        refs |= {(path.name, m.lstrip("/")) for m in re.findall(r":doc:`([^`<]+)`", text)}
    assert len(refs) > 10
    missing = sorted((name, ref) for name, ref in refs if not (DOCS / f"{ref}.md").exists())
    assert missing == []


def test_no_page_sends_users_to_the_internal_specification():
    said = [(p.name, line.strip()) for p in _user_pages() + sorted((DOCS / "tutorials").glob("*.py"))
            for line in p.read_text().splitlines() if "SPEC §" in line]
    assert said == []


def test_the_numbers_moved_into_the_pages_are_filled_there():
    """readme_numbers fills the README and every page of docs/ but the generated ones; the
    pages hold the run-produced numbers, each marker's format a valid one."""
    pages = readme_numbers.pages()
    assert README in pages and DOCS / "guide" / "estop.md" in pages
    assert not any("_build" in p.parts or "auto_tutorials" in p.parts for p in pages)
    markers = [(p, m) for p in pages for m in readme_numbers.MARKER.finditer(p.read_text())]
    assert len(markers) > 250
    for _, m in markers:
        scale, _, spec = m.group(3).rpartition("*")
        if spec != "s":
            format(1.0 if not spec.endswith("d") else 1, spec)  # raises on a bad spec
            float(scale or 1.0)
    assert {p.parent.name for p, _ in markers} >= {"guide", "explanation"}


def test_a_marker_whose_run_is_missing_is_left_and_named():
    text = "x <!--v no-such-run min_degree .3f-->0.500<!--/v--> y"
    new, changes, missing = readme_numbers.fill(text)
    assert new == text and changes == []
    assert len(missing) == 1 and "no-such-run" in missing[0]
