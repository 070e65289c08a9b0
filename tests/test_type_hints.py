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


def test_the_public_api_is_typed_and_shows_an_example():
    """Every name railseg exports (docs/api.md): full hints, a docstring with an example, and
    the same for the public methods and properties of its classes."""
    import inspect

    import railseg

    errors = {"RailsegError", "InputError", "OutputError", "Stopped", "Settings"}
    bad, checked = [], []
    for name in sorted(railseg._EXPORTS):
        obj = getattr(railseg, name)
        if name in errors:  # exception types and the settings model: documented, not called
            assert inspect.getdoc(obj), name
            continue
        members = [(name, obj)]
        if inspect.isclass(obj):
            members += [
                (f"{name}.{m}", v)
                for m, v in vars(obj).items()
                if not m.startswith("_") and (inspect.isfunction(v) or isinstance(v, property))
            ]
        for label, member in members:
            checked.append(label)
            fn = member.fget if isinstance(member, property) else member
            if "Example" not in (inspect.getdoc(fn) or ""):
                bad.append(f"{label}: no example")
            target = fn.__init__ if inspect.isclass(fn) else fn
            if inspect.isclass(fn) and target is object.__init__:
                continue
            sig, empty = inspect.signature(target), inspect.Parameter.empty
            params = {k: v for k, v in sig.parameters.items() if k not in ("self", "cls")}
            missing = [k for k, v in params.items() if v.annotation is empty]
            if missing or (not inspect.isclass(fn) and sig.return_annotation is empty):
                bad.append(f"{label}: hints missing for {missing or 'return'}")
    assert not bad, bad
    assert {"segment", "Segmentation.write", "Localizer.step", "detect_poles"} <= set(checked)
