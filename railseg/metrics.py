"""Per-class IoU with torchmetrics (per tile, and pooled by accumulation).

File pairing, reading and reporting live in :mod:`railseg.evaluate`, which uses this module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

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
