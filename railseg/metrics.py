"""Per-class IoU with torchmetrics, per tile and pooled; prediction/truth file pairing.

Pairing rule: a prediction matches the truth file with the same stem after stripping one
``_input``, ``_pred`` or ``_prediction`` suffix from either (``tile_000_input.laz`` ↔
``tile_000.laz``); the extension (.las/.laz) does not matter.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.errors import InputError

REPORTED = classes.RAILWAY_INDICES
_SUFFIX = re.compile(r"_(input|pred|prediction)$")


def _key(path: Path) -> str:
    return _SUFFIX.sub("", path.stem)


def pair_files(pred: Path | str, truth: Path | str) -> list[tuple[Path, Path]]:
    """(prediction, truth) pairs from two files or two directories."""
    pred, truth = Path(pred), Path(truth)
    for p in (pred, truth):
        if not p.exists():
            raise InputError(p, "no such file or directory")
    if pred.is_file() and truth.is_file():
        return [(pred, truth)]
    if pred.is_dir() != truth.is_dir():
        raise InputError(pred, "PRED and TRUTH must both be files or both be directories")
    from railseg.segment import list_tiles

    truths = {}
    for t in list_tiles(truth):
        if not _SUFFIX.search(t.stem):
            truths.setdefault(_key(t), t)
    pairs = [(p, truths[_key(p)]) for p in list_tiles(pred) if _key(p) in truths]
    if not pairs:
        raise InputError(pred, f"no prediction matches a truth file in {truth}")
    return pairs


def jaccard(pred_idx, truth_idx, metric=None) -> np.ndarray:
    """Per-class IoU (K,) of one tile; NaN where a class is absent from truth and prediction.

    Pass a torchmetrics ``MulticlassJaccardIndex`` as ``metric`` to also accumulate it.
    """
    import torch

    p = torch.as_tensor(np.asarray(pred_idx, np.int64))
    t = torch.as_tensor(np.asarray(truth_idx, np.int64))
    m = new_metric()
    m.update(p, t)
    if metric is not None:
        metric.update(p, t)
    iou = m.compute().numpy().astype(float)
    valid = t != classes.IGNORE_INDEX
    present = np.zeros(classes.NUM_CLASSES, bool)
    for arr in (p[valid], t[valid]):
        present[np.unique(arr.numpy())] = True
    return np.where(present, iou, np.nan)


def new_metric():
    """A torchmetrics IoU over the class map, ignore label honoured."""
    from torchmetrics.classification import MulticlassJaccardIndex

    return MulticlassJaccardIndex(
        num_classes=classes.NUM_CLASSES, average="none", ignore_index=classes.IGNORE_INDEX
    )


@dataclass
class Evaluation:
    tiles: list[tuple[str, np.ndarray]] = field(default_factory=list)
    pooled: np.ndarray | None = None


def read_codes(path: Path) -> np.ndarray:
    """The classification codes of a file (validated, chunked; no coordinates kept)."""
    from railseg.io.las import iter_chunks

    return np.concatenate([np.asarray(c.classification, np.uint8) for c in iter_chunks(path)])


def evaluate_pairs(pairs: list[tuple[Path, Path]]) -> Evaluation:
    """IoU per tile and pooled over all points of all tiles."""
    pooled, out = new_metric(), Evaluation()
    for pred, truth in pairs:
        pc, tc = read_codes(pred), read_codes(truth)
        if len(pc) != len(tc):
            raise InputError(pred, f"{len(pc)} points but truth {truth.name} has {len(tc)}")
        out.tiles.append(
            (
                _key(pred),
                jaccard(
                    classes.codes_to_indices(pc), classes.codes_to_indices(tc, truth=True), pooled
                ),
            )
        )
    out.pooled = pooled.compute().numpy().astype(float)
    return out


def markdown(ev: Evaluation, title: str = "") -> str:
    """The evaluation as a markdown table (reported classes, per tile and pooled)."""
    head = "| tile | " + " | ".join(classes.NAMES[k] for k in REPORTED) + " |"
    rows = [head, "|" + "---|" * (len(REPORTED) + 1)]
    fmt = lambda v: "-" if np.isnan(v) else f"{v:.3f}"  # noqa: E731
    for name, iou in ev.tiles:
        rows.append(f"| {name} | " + " | ".join(fmt(iou[k]) for k in REPORTED) + " |")
    rows.append("| **pooled** | " + " | ".join(fmt(ev.pooled[k]) for k in REPORTED) + " |")
    return (f"{title}\n\n" if title else "") + "\n".join(rows) + "\n"
