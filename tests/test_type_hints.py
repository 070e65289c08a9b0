"""Every public function and method of railseg has complete type hints."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "railseg"


def _missing(fn: ast.FunctionDef | ast.AsyncFunctionDef, method: bool) -> list[str]:
    a = fn.args
    params = [*a.posonlyargs, *a.args, *a.kwonlyargs]
    if method and params and params[0].arg in ("self", "cls"):
        params = params[1:]
    if a.vararg:
        params.append(a.vararg)
    if a.kwarg:
        params.append(a.kwarg)
    out = [p.arg for p in params if p.annotation is None]
    if fn.returns is None and fn.name != "__init__":
        out.append("return")
    return out


def _public_functions():
    for path in sorted(ROOT.rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in tree.body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                yield path, node, False
            elif isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                for sub in node.body:
                    if isinstance(sub, ast.FunctionDef | ast.AsyncFunctionDef):
                        yield path, sub, True


def test_public_functions_are_fully_annotated():
    bad = []
    for path, fn, method in _public_functions():
        if fn.name.startswith("_") and fn.name != "__init__":
            continue
        if missing := _missing(fn, method):
            bad.append(f"{path.relative_to(ROOT.parent)}:{fn.lineno} {fn.name}: {missing}")
    assert not bad, "\n".join(bad)


def test_the_check_sees_functions():
    assert sum(1 for _ in _public_functions()) > 50
