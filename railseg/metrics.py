"""Per-class IoU with torchmetrics (per tile, and pooled by accumulation).

File pairing, reading and reporting live in :mod:`railseg.evaluate`; its older names
(``pair_files``, ``evaluate_pairs``, ``markdown``, ``Evaluation``, ``read_codes``) are still
importable from here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from railseg import classes

if TYPE_CHECKING:
    from torchmetrics.classification import MulticlassJaccardIndex

REPORTED = classes.RAILWAY_INDICES


def jaccard(
    pred_idx: np.ndarray,
    truth_idx: np.ndarray,
    metric: MulticlassJaccardIndex | None = None,
) -> np.ndarray:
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


def new_metric() -> MulticlassJaccardIndex:
    """A torchmetrics IoU over the class map, ignore label honoured."""
    from torchmetrics.classification import MulticlassJaccardIndex

    return MulticlassJaccardIndex(
        num_classes=classes.NUM_CLASSES, average="none", ignore_index=classes.IGNORE_INDEX
    )


_MOVED = {
    "Evaluation": "Evaluation",
    "evaluate_pairs": "evaluate_pairs",
    "markdown": "to_markdown",
    "pair_files": "pair_files",
    "read_codes": "read_codes",
}


def __getattr__(name: str) -> Any:
    """The names that moved to :mod:`railseg.evaluate` (imported lazily: no import cycle)."""
    if name in _MOVED:
        from railseg import evaluate

        return getattr(evaluate, _MOVED[name])
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
