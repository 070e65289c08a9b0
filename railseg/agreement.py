"""The network checked against the classical teacher on every tile, and the ``auto`` blend.

The rules estimate their height bands from each tile, so they hold on surveys that the network
was never trained on; the network is better where it has learnt the survey. On every network
run, per tile and railway class, :func:`agreement` is the IoU of the network's and the
teacher's labels over the points where the teacher is confident (its "other" points and the
class points it gives a confidence of at least ``min_confidence``). A class that neither
labels on at least :data:`MIN_POINTS` of those points has no agreement (None): nothing to
compare. :func:`blend` (``--method auto``) keeps the network's labels of each class that
agrees, and gives the teacher's labels to the points of a class that does not (the points
either of them puts in it).
"""

from __future__ import annotations

import numpy as np

from railseg import classes

#: Fewer points than this in a class's union (over the teacher's confident points): no
#: agreement is measured for it (None).
MIN_POINTS = 50


def agreement(
    net: np.ndarray, teacher: np.ndarray, teacher_probs: np.ndarray, min_confidence: float
) -> dict[str, float | None]:
    """Per railway class name: the IoU of ``net`` and ``teacher`` (training indices, (N,))
    over the points where the teacher's probability of its own label is at least
    ``min_confidence``; None where that union holds fewer than :data:`MIN_POINTS` points."""
    net, teacher = np.asarray(net), np.asarray(teacher)
    if len(net) != len(teacher) or len(teacher_probs) != len(teacher):
        raise ValueError("net, teacher and teacher_probs need one row per point")
    conf = np.take_along_axis(np.asarray(teacher_probs), teacher[:, None].astype(np.int64), 1)
    sure = conf[:, 0] >= min_confidence
    n, t = net[sure], teacher[sure]
    out: dict[str, float | None] = {}
    for k in classes.RAILWAY_INDICES:
        a, b = n == k, t == k
        union = int(np.count_nonzero(a | b))
        out[classes.NAMES[k]] = (
            None if union < MIN_POINTS else float(np.count_nonzero(a & b) / union)
        )
    return out


def disagreeing(agree: dict[str, float | None], min_agreement: float) -> list[str]:
    """The class names whose agreement is below ``min_agreement`` (None never is)."""
    return [name for name, v in agree.items() if v is not None and v < min_agreement]


def blend(
    net: np.ndarray,
    net_probs: np.ndarray | None,
    teacher: np.ndarray,
    teacher_probs: np.ndarray,
    fallback: list[str],
) -> tuple[np.ndarray, np.ndarray | None]:
    """The network's labels (and probabilities), but the teacher's on every point that either
    of them puts in a class of ``fallback`` (names)."""
    ks = [classes.NAMES.index(name) for name in fallback]
    idx = np.array(net, copy=True)
    if not ks:
        return idx, net_probs
    take = np.isin(net, ks) | np.isin(teacher, ks)
    idx[take] = np.asarray(teacher)[take]
    probs = None
    if net_probs is not None:
        probs = np.array(net_probs, copy=True)
        probs[take] = np.asarray(teacher_probs)[take]
    return idx, probs


def describe(agree: dict[str, float | None]) -> str:
    """``rail 0.93, contact_wire 0.88, catenary_wire -, mast 0.71`` (- : nothing to compare)."""
    return ", ".join(f"{k} {'-' if v is None else f'{v:.2f}'}" for k, v in agree.items())
