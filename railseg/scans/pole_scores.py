"""Per-pole scores of scan labels: which predicted pole instances are real masts.

A *pole* is a mast instance (LAS code 15 in the low 16 bits of a SemanticKITTI label, its id in
the high 16 bits) with at least ``min_points`` points within ``max_range`` metres (horizontal,
from the sensor at the scan origin). The same rule selects the truth poles and the predicted
ones. A predicted pole is a true positive when at least ``min_share`` of its points belong to
one truth pole that no other predicted pole has claimed with more shared points (one-to-one,
greedy by shared points). Truth poles that a detector sees with fewer points than the rule asks
are neither counted as missed nor as found, so a detection of one is not a false positive
either when it shares its points with it.

Precision is true positives over predicted poles, recall true positives over truth poles; the
point IoU of the mast class comes beside them (:func:`railseg.metrics.jaccard`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAST_CODE = 15
MAX_RANGE = 60.0  # m
MIN_POINTS = 10
MIN_SHARE = 0.5


@dataclass
class PoleCounts:
    """Counts summed over scans; :attr:`precision` and :attr:`recall` from them."""

    true_pos: int = 0
    predicted: int = 0
    truth: int = 0

    def __iadd__(self, other: PoleCounts) -> PoleCounts:
        self.true_pos += other.true_pos
        self.predicted += other.predicted
        self.truth += other.truth
        return self

    @property
    def precision(self) -> float:
        """Found real poles over predicted poles (nan without predictions)."""
        return self.true_pos / self.predicted if self.predicted else float("nan")

    @property
    def recall(self) -> float:
        """Found real poles over truth poles (nan without truth poles)."""
        return self.true_pos / self.truth if self.truth else float("nan")


def _poles(labels: np.ndarray, near: np.ndarray, min_points: int) -> tuple[np.ndarray, ...]:
    """(instance id per point or 0, the ids that qualify as poles)."""
    inst = np.where((labels & 0xFFFF) == MAST_CODE, labels >> 16, 0).astype(np.int64)
    ids, counts = np.unique(inst[near & (inst > 0)], return_counts=True)
    return inst, ids[counts >= min_points]


def score_poles(
    xyz: np.ndarray,
    truth: np.ndarray,
    pred: np.ndarray,
    max_range: float = MAX_RANGE,
    min_points: int = MIN_POINTS,
    min_share: float = MIN_SHARE,
) -> PoleCounts:
    """Per-pole counts of one scan: ``truth`` and ``pred`` uint32 labels of the ``xyz`` points."""
    near = np.hypot(xyz[:, 0], xyz[:, 1]) <= max_range
    t_inst, t_poles = _poles(np.asarray(truth, np.uint32), near, min_points)
    p_inst, p_poles = _poles(np.asarray(pred, np.uint32), near, min_points)
    out = PoleCounts(truth=len(t_poles))
    pairs = []
    for pid in p_poles:
        mine = p_inst == pid
        ids, shared = np.unique(t_inst[mine], return_counts=True)
        best = int(np.argmax(np.where(ids > 0, shared, -1))) if len(ids) else 0
        tid, share = (int(ids[best]), int(shared[best])) if len(ids) and ids[best] > 0 else (0, 0)
        if tid and tid not in t_poles:  # a pole too faint for the rule: neither side counts
            continue
        out.predicted += 1
        if tid and share >= min_share * int(mine.sum()):
            pairs.append((share, int(pid), tid))
    claimed: set[int] = set()
    for _, _, tid in sorted(pairs, reverse=True):
        if tid not in claimed:
            claimed.add(tid)
            out.true_pos += 1
    return out
