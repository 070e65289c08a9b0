"""Every config field is read somewhere: a setting nobody reads is a setting that lies.

For each section of :class:`railseg.config.Settings` (found by walking its nested sections),
every leaf field name must appear as an attribute access (``.name``) in a railseg module that
refers to that section, by class name (``MastConfig``) or by the attribute it is nested under
(``.mast``). Reads inside the section classes themselves do not count.
"""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

from pydantic import BaseModel

import railseg
from railseg.config import Settings
from railseg.section import Section

ROOT = Path(railseg.__file__).parent


def _outside_sections(tree: ast.Module) -> list[ast.AST]:
    """Every node of a module except the bodies of config section classes (pydantic models),
    so that a section reading its own fields (a property, a validator) does not count."""
    bases = {"Section", "BaseModel"}
    keep, todo = [], [tree]
    while todo:
        node = todo.pop()
        if isinstance(node, ast.ClassDef) and any(
            getattr(b, "id", None) in bases for b in node.bases
        ):
            continue
        keep.append(node)
        todo.extend(ast.iter_child_nodes(node))
    return keep


@cache
def _modules() -> dict[str, tuple[set[str], set[str]]]:
    """Per module: (attribute names accessed, plain names used), outside section classes."""
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        nodes = _outside_sections(ast.parse(path.read_text(), str(path)))
        attrs = {n.attr for n in nodes if isinstance(n, ast.Attribute)}
        names = {n.id for n in nodes if isinstance(n, ast.Name)}
        names |= {a.name.split(".")[-1] for n in nodes if isinstance(n, ast.ImportFrom)
                  for a in n.names}  # fmt: skip
        out[str(path.relative_to(ROOT))] = (attrs, names)
    return out


def _sections(model: type[BaseModel], via: str) -> list[tuple[type[BaseModel], str]]:
    """(section class, attribute it is nested under) for ``model`` and every nested section."""
    found = [(model, via)]
    for name, field in model.model_fields.items():
        ann = field.annotation
        if isinstance(ann, type) and issubclass(ann, Section):
            found += _sections(ann, name)
    return found


def unread_fields(model: type[BaseModel] = Settings) -> list[str]:
    """``Section.field`` for every leaf field that no module referring to its section reads."""
    missing = []
    for section, via in _sections(model, "settings"):
        readers = [a for a, names in _modules().values() if section.__name__ in names or via in a]
        read = set().union(*readers) if readers else set()
        for name, field in section.model_fields.items():
            ann = field.annotation
            if isinstance(ann, type) and issubclass(ann, Section):
                continue
            if name not in read:
                missing.append(f"{section.__name__}.{name}")
    return missing


def test_every_config_field_is_read():
    assert unread_fields() == []


def test_an_unread_field_is_caught():
    class Probe(Section):
        gauge: float = 1.435  # read (rails.gauge)
        never_read_anywhere_xyz: int = 0

    class Root(Section):
        rails: Probe = Probe()

    assert unread_fields(Root) == ["Probe.never_read_anywhere_xyz"]
