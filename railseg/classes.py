"""The one class map: training index, name, LAS code and colour.

Training uses contiguous indices 0..K-1. Files carry ASPRS LAS codes (LAS 1.4, point format >= 6)
and SemanticKITTI label ids, which use the same codes in their low 16 bits. Code 0 in a *truth*
file (LAS or SemanticKITTI) means "ignore": cantilevers, droppers and other ambiguous hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RailClass:
    index: int
    name: str
    las_code: int
    colour: tuple[int, int, int]
    description: str


CLASSES: tuple[RailClass, ...] = (
    RailClass(0, "other", 1, (160, 160, 160), "everything else; keeps its input code on write"),
    RailClass(1, "rail", 10, (220, 40, 40), "rail head, web and foot"),
    RailClass(2, "contact_wire", 14, (250, 190, 20), "the wire the pantograph touches"),
    RailClass(3, "catenary_wire", 64, (40, 120, 240), "messenger wire carrying the droppers"),
    RailClass(4, "mast", 15, (30, 170, 80), "catenary masts, poles and portals"),
)

NUM_CLASSES = len(CLASSES)
NAMES: tuple[str, ...] = tuple(c.name for c in CLASSES)
OTHER, RAIL, CONTACT_WIRE, CATENARY_WIRE, MAST = range(NUM_CLASSES)
RAILWAY_INDICES: tuple[int, ...] = (RAIL, CONTACT_WIRE, CATENARY_WIRE, MAST)

#: Training index that losses and metrics skip.
IGNORE_INDEX = 255
#: Code that marks "ignore" in truth files (LAS classification and SemanticKITTI low 16 bits).
IGNORE_CODE = 0
#: LAS codes the railway classes are written with.
RAILWAY_CODES: tuple[int, ...] = tuple(CLASSES[i].las_code for i in RAILWAY_INDICES)

_CODE_TO_INDEX = np.zeros(256, dtype=np.uint8)  # every code not listed is "other"
for _c in CLASSES[1:]:
    _CODE_TO_INDEX[_c.las_code] = _c.index
_CODE_TO_INDEX_TRUTH = _CODE_TO_INDEX.copy()
_CODE_TO_INDEX_TRUTH[IGNORE_CODE] = IGNORE_INDEX


def by_name(name: str) -> RailClass:
    """Look a class up by its name (e.g. ``"contact_wire"``)."""
    for c in CLASSES:
        if c.name == name:
            return c
    raise KeyError(f"unknown class {name!r}; known: {', '.join(NAMES)}")


def codes_to_indices(codes: np.ndarray, truth: bool = False) -> np.ndarray:
    """Map LAS codes (or SemanticKITTI semantic ids) to training indices.

    With ``truth=True`` the ignore code maps to :data:`IGNORE_INDEX`; otherwise it is "other".
    """
    codes = np.asarray(codes)
    table = _CODE_TO_INDEX_TRUTH if truth else _CODE_TO_INDEX
    return table[np.clip(codes, 0, 255).astype(np.intp)]


def indices_to_codes(indices: np.ndarray, original: np.ndarray | None = None) -> np.ndarray:
    """Map training indices to LAS codes (the write rule of docs/architecture.md).

    Railway classes get their code. "other" points keep ``original`` except that an original
    railway code (which the prediction no longer supports) becomes 1. Without ``original``,
    "other" becomes 1.
    """
    indices = np.asarray(indices)
    table = np.array([c.las_code for c in CLASSES], dtype=np.uint8)
    out = table[np.minimum(indices, NUM_CLASSES - 1).astype(np.intp)]
    other = indices == OTHER
    if original is not None:
        orig = np.asarray(original).astype(np.uint8)
        keep = np.where(np.isin(orig, RAILWAY_CODES), np.uint8(1), orig)
        out = np.where(other, keep, out)
    return out.astype(np.uint8)


def semantic_kitti_split(labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Split uint32 SemanticKITTI labels into (semantic id, instance id)."""
    labels = np.asarray(labels, dtype=np.uint32)
    return (labels & 0xFFFF).astype(np.uint16), (labels >> 16).astype(np.uint16)


def semantic_kitti_join(semantic: np.ndarray, instance: np.ndarray | None = None) -> np.ndarray:
    """Pack semantic ids (LAS codes) and instance ids into uint32 SemanticKITTI labels."""
    sem = np.asarray(semantic).astype(np.uint32) & 0xFFFF
    if instance is None:
        return sem
    return sem | (np.asarray(instance).astype(np.uint32) << 16)
