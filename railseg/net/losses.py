"""Training losses: weighted cross-entropy plus Lovász-softmax, both skipping the ignore label.

Cross-entropy carries two weights: a per-point weight (the classical teacher's confidence for
pseudo-labelled points, 1 for exact truth) and a per-class weight that lifts the rare wire
classes, which are a fraction of a percent of an ALS tile. Lovász-softmax (Berman et al. 2018)
optimises the Jaccard index directly, which is what the IoU targets measure; written here
from the paper's formulas (docs/architecture.md: everything is written in this repository).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn
from torch.nn import functional as F

from railseg.classes import IGNORE_INDEX


def lovasz_grad(gt_sorted: torch.Tensor) -> torch.Tensor:
    """Gradient of the Lovász extension of the Jaccard loss for errors sorted descending.

    ``gt_sorted`` is the (P,) 0/1 foreground indicator in the order of decreasing error; the
    result is the vector of increments J(1..i) - J(1..i-1) of the Jaccard loss.
    """
    gts = gt_sorted.sum()
    intersection = gts - gt_sorted.cumsum(0)
    union = gts + (1.0 - gt_sorted).cumsum(0)
    jaccard = 1.0 - intersection / union
    if len(gt_sorted) > 1:
        jaccard = torch.cat([jaccard[:1], jaccard[1:] - jaccard[:-1]])
    return jaccard


def lovasz_softmax(
    probs: torch.Tensor,
    labels: torch.Tensor,
    classes: str = "present",
    ignore_index: int = IGNORE_INDEX,
) -> torch.Tensor:
    """Lovász-softmax loss of (P, C) class probabilities against (P,) labels.

    ``classes="present"`` averages over the classes that occur in ``labels`` (absent classes
    would add only false-positive terms and dominate small crops); ``"all"`` averages over
    every class. Points labelled ``ignore_index`` are skipped. Sorting is stable, so the loss
    and its gradient are deterministic.
    """
    valid = labels != ignore_index
    probs, labels = probs[valid], labels[valid]
    if probs.numel() == 0:
        return probs.sum() * 0.0
    losses = []
    for c in range(probs.shape[1]):
        fg = (labels == c).to(probs.dtype)
        if classes == "present" and fg.sum() == 0:
            continue
        errors = (fg - probs[:, c]).abs()
        errors_sorted, order = torch.sort(errors, descending=True, stable=True)
        losses.append(torch.dot(errors_sorted, lovasz_grad(fg[order])))
    if not losses:
        return probs.sum() * 0.0
    return torch.stack(losses).mean()


def weighted_cross_entropy(
    logits: torch.Tensor,
    labels: torch.Tensor,
    point_weights: torch.Tensor | None = None,
    class_weights: torch.Tensor | None = None,
    ignore_index: int = IGNORE_INDEX,
) -> torch.Tensor:
    """Cross-entropy averaged with weight point weight × class weight over non-ignored points."""
    valid = labels != ignore_index
    safe = torch.where(valid, labels, torch.zeros_like(labels))
    nll = F.cross_entropy(logits, safe, reduction="none")
    w = valid.to(logits.dtype)
    if point_weights is not None:
        w = w * point_weights.to(logits.dtype)
    if class_weights is not None:
        w = w * class_weights.to(logits.dtype)[safe]
    return (nll * w).sum() / w.sum().clamp_min(1e-6)


class SegLoss(nn.Module):
    """``ce_weight`` × weighted cross-entropy + ``lovasz_weight`` × Lovász-softmax."""

    def __init__(
        self,
        class_weights: Sequence[float] | None = None,
        ce_weight: float = 1.0,
        lovasz_weight: float = 1.0,
        min_point_weight: float = 0.0,
        ignore_index: int = IGNORE_INDEX,
    ) -> None:
        super().__init__()
        cw = torch.tensor(list(class_weights), dtype=torch.float32) if class_weights else None
        self.register_buffer("class_weights", cw, persistent=False)
        self.ce_weight = ce_weight
        self.lovasz_weight = lovasz_weight
        self.min_point_weight = min_point_weight
        self.ignore_index = ignore_index

    def forward(
        self, logits: torch.Tensor, labels: torch.Tensor, point_weights: torch.Tensor | None = None
    ) -> dict[str, torch.Tensor]:
        """``{"loss", "ce", "lovasz"}`` for (N, K) logits, (N,) labels and (N,) point weights.

        Points with a weight below ``min_point_weight`` are left out of Lovász-softmax as well
        (it has no per-point weights).
        """
        labels = labels.long()
        ce = weighted_cross_entropy(
            logits, labels, point_weights, self.class_weights, self.ignore_index
        )
        lov_labels = labels
        if point_weights is not None and self.min_point_weight > 0:
            low = point_weights < self.min_point_weight
            lov_labels = torch.where(low, torch.full_like(labels, self.ignore_index), labels)
        lov = lovasz_softmax(logits.softmax(dim=1), lov_labels, ignore_index=self.ignore_index)
        return {"loss": self.ce_weight * ce + self.lovasz_weight * lov, "ce": ce, "lovasz": lov}
