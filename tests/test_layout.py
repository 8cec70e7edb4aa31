"""The layout: every import between ballast's modules, lazy ones included, goes down the
import table of docs/architecture.md (a module imports its own folder and lower layers
only), the package root holds at most ten modules, and the tests mirror the folders."""

from __future__ import annotations

import ast
import re
from pathlib import Path

import ballast

SRC = Path(ballast.__file__).parent
TABLE = Path(__file__).parents[1] / "docs" / "architecture.md"
TESTS = Path(__file__).parent


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports() -> dict[str, set[str]]:
    """Every module → the ballast modules it imports anywhere (top level or in a function)."""
    modules = {_module_name(p): p for p in SRC.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                for alias in node.names:
                    full = f"{target}.{alias.name}"
                    deps.add(full if full in modules else target)
            elif isinstance(node, ast.Import):
                deps.update(a.name for a in node.names)
        graph[name] = {d for d in deps if d in modules and d != name}
    return graph


def _layers() -> dict[str, int]:
    """``{unit: layer}`` from the import table: a unit is a folder (``model``) or a root
    module (``cli``); ``ballast`` is the package's own ``__init__``."""
    layers = {}
    for line in TABLE.read_text().splitlines():
        row = re.match(r"^\|\s*(\d+)\s*\|(.*)\|\s*$", line)
        if row:
            for unit in re.findall(r"`([^`]+)`", row.group(2)):
                layers[unit.rstrip("/")] = int(row.group(1))
    return layers


def _unit(module: str) -> str:
    parts = module.split(".")
    return "ballast" if len(parts) == 1 else parts[1]


def _violations(graph: dict[str, set[str]], layers: dict[str, int]) -> list[str]:
    bad = []
    for name, deps in sorted(graph.items()):
        here = _unit(name)
        for dep in sorted(deps):
            there = _unit(dep)
            if there == here:
                continue
            if not layers[there] < layers[here]:
                bad.append(f"{name} (layer {layers[here]}) imports {dep} (layer {layers[there]})")
    return bad


def test_every_module_has_a_layer_in_the_table():
    layers = _layers()
    units = {_unit(m) for m in _imports()}
    assert units <= set(layers), sorted(units - set(layers))
    assert layers["exceptions"] == 0 and layers["ballast"] == max(layers.values())


def test_every_import_goes_down_the_table():
    assert _violations(_imports(), _layers()) == []


def test_the_table_check_catches_an_upward_or_sideways_import():
    graph = _imports()
    layers = _layers()
    upward = {**graph, "ballast.model.tree": graph["ballast.model.tree"] | {"ballast.planner.core"}}
    sideways = {**graph, "ballast.sim.verify": graph["ballast.sim.verify"] | {"ballast.report.page"}}
    assert _violations(upward, layers) == [
        "ballast.model.tree (layer 3) imports ballast.planner.core (layer 8)"]
    assert _violations(sideways, layers) == [
        "ballast.sim.verify (layer 13) imports ballast.report.page (layer 13)"]


def test_the_scenario_layer_imports_only_the_exceptions():
    for name, deps in _imports().items():
        if _unit(name) == "scenario":
            assert {d for d in deps if _unit(d) != "scenario"} <= {"ballast.exceptions"}, name


def test_the_package_root_holds_at_most_ten_modules():
    root = sorted(p.name for p in SRC.glob("*.py"))
    assert len(root) <= 10, root


def test_the_tests_mirror_the_folders():
    """Every test file in a folder of tests/ tests a folder of the package of that name
    (or, in tests/docs, the documentation site)."""
    folders = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    folders.add("docs")
    for test in TESTS.rglob("test_*.py"):
        rel = test.relative_to(TESTS)
        if len(rel.parts) > 1:
            assert rel.parts[0] in folders, rel


def _strings(path: Path) -> list[tuple[int, str]]:
    """Every string constant of a module (docstrings, messages, help texts, labels)."""
    return [(node.lineno, node.value) for node in ast.walk(ast.parse(path.read_text()))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)]


def test_user_facing_text_names_docs_pages_not_the_teams_spec():
    """Users have the docs, not the team's SPEC: no docstring, message, help text or label,
    and no comment of a built-in scenario, sends them to "SPEC §N"."""
    found = [f"{path.relative_to(SRC)}:{line}" for path in SRC.rglob("*.py")
             for line, text in _strings(path) if re.search(r"SPEC\s*§", text)]
    found += [f"{path.relative_to(SRC)}:{i}" for path in SRC.rglob("*.toml")
              for i, text in enumerate(path.read_text().splitlines(), 1) if "SPEC" in text]
    # what make prints as it runs the demo (the pages: tests/docs/test_pages.py)
    found += [f"Makefile:{i}" for i, text in
              enumerate((TESTS.parent / "Makefile").read_text().splitlines(), 1)
              if re.search(r"SPEC\s*§", text)]
    assert not found, found
