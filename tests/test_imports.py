"""The package's imports: no circle, module-level or inside a function (issue 34)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "grasplib"


def _modules() -> dict[str, Path]:
    out = {}
    for f in PACKAGE.rglob("*.py"):
        parts = f.relative_to(PACKAGE.parent).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = f
    return out


def _targets(mods: dict[str, Path], name: str, node: ast.AST) -> list[str]:
    """The package's modules an import statement of module ``name`` loads."""
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name in mods]
    pkg = name if mods[name].name == "__init__.py" else name.rsplit(".", 1)[0]
    base = pkg
    for _ in range(max(node.level - 1, 0)):
        base = base.rsplit(".", 1)[0]
    mod = (base + ("." + node.module if node.module else "")) if node.level else node.module
    found = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in node.names]
    return [m for m in found if m in mods and m != name]


def _graph() -> dict[str, set[str]]:
    mods = _modules()
    graph = {m: set() for m in mods}
    for name, f in mods.items():
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.Import | ast.ImportFrom):
                graph[name].update(_targets(mods, name, node))
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}
    path: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        path.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                return path[path.index(v):] + [v]
            if v not in state and (found := visit(v)):
                return found
        state[u] = 2
        path.pop()
        return None

    for m in sorted(graph):
        if m not in state and (found := visit(m)):
            return found
    return None


def test_no_import_circle():
    assert _cycle(_graph()) is None, " -> ".join(_cycle(_graph()))


def test_the_check_finds_a_circle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None


def test_the_engine_does_not_import_the_shapes():
    graph = _graph()
    assert not any("grasplib.shapes" in graph[m] for m in graph if m.startswith("grasplib.engine"))
