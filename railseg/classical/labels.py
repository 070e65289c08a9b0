"""Labels and confidences shared by both classical variants (robust pipeline and seed 000)."""

from __future__ import annotations

import numpy as np

from railseg import classes


def to_probs(indices: np.ndarray, confidence: np.ndarray) -> np.ndarray:
    """(N, K) soft scores: the assigned class gets its confidence, the rest goes to "other"."""
    n = len(indices)
    probs = np.zeros((n, classes.NUM_CLASSES), np.float32)
    conf = np.where(indices == classes.OTHER, 1.0, np.clip(confidence, 0.0, 1.0))
    probs[np.arange(n), indices] = conf
    probs[:, classes.OTHER] += np.where(indices == classes.OTHER, 0.0, 1.0 - conf)
    return probs


def assign(
    indices: np.ndarray, conf: np.ndarray, mask: np.ndarray, k: int, mask_conf: np.ndarray
) -> None:
    """Give class ``k`` and its confidence to the ``mask`` points still "other" (in place).

    A later stage never overwrites an earlier one: rails first, then wires, then masts.
    """
    m = np.asarray(mask, bool) & (indices == classes.OTHER)
    indices[m], conf[m] = k, np.asarray(mask_conf)[m]
