"""The layout: no import cycles between ballast's modules, lazy imports included, and the
model layer does not import the scenario parser."""

from __future__ import annotations

import ast
from pathlib import Path

import ballast

SRC = Path(ballast.__file__).parent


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


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(graph[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state and (found := visit(m)):
                return found
        state[n] = 2
        stack.pop()
        return None

    for n in sorted(graph):
        if n not in state and (found := visit(n)):
            return found
    return None


def _without_package_inits(graph):
    # a package's __init__ re-exports its modules: an edge into a package means its modules
    return {n: {d for d in deps if not (n.startswith(d + ".") or d == "ballast")}
            for n, deps in graph.items() if n != "ballast"}


def test_no_import_cycles_between_modules():
    cycle = _cycle(_without_package_inits(_imports()))
    assert cycle is None, " -> ".join(cycle)


def test_the_model_layer_imports_neither_the_parser_nor_what_uses_it():
    graph = _imports()
    for name, deps in graph.items():
        if name.startswith("ballast.model"):
            bad = {d for d in deps if d.startswith(("ballast.scenario", "ballast.planner",
                                                    "ballast.compensation", "ballast.sim",
                                                    "ballast.validation"))}
            assert not bad, (name, bad)
