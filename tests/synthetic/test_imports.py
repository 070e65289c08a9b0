"""The modules of ``synthetic`` import each other without circles, and railseg only through
its public I/O, class map and errors."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[2] / "synthetic"  # the package, not this test folder
ALLOWED_RAILSEG = {"railseg.io.las", "railseg.classes", "railseg.errors"}


def _imports(path: Path) -> set[str]:
    """Every module named by an import in ``path`` (top level or inside functions)."""
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module)
            if node.module == "synthetic":  # from synthetic import ohl, track
                out |= {f"synthetic.{a.name}" for a in node.names}
    return out


def _graph() -> dict[str, set[str]]:
    mods = {f"synthetic.{p.stem}": p for p in PKG.glob("*.py") if p.stem != "__init__"}
    return {m: {d for d in _imports(p) if d in mods} for m, p in mods.items()}


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done

    def visit(m: str, path: list[str]) -> list[str] | None:
        state[m] = 1
        for d in sorted(graph[m]):
            if state.get(d) == 1:
                return [*path[path.index(d) :], d] if d in path else [m, d]
            if d not in state and (c := visit(d, [*path, d])):
                return c
        state[m] = 2
        return None

    for m in sorted(graph):
        if m not in state and (c := visit(m, [m])):
            return c
    return None


def test_no_import_cycles():
    assert _cycle(_graph()) is None, " -> ".join(_cycle(_graph()) or [])


def test_cycle_finder_finds_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_only_public_railseg_imports():
    for p in PKG.glob("*.py"):
        used = {m for m in _imports(p) if m == "railseg" or m.startswith("railseg.")}
        assert used <= ALLOWED_RAILSEG, (p.name, used - ALLOWED_RAILSEG)
