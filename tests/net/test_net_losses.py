"""Losses of the network: Lovász-softmax against brute force, weighted cross-entropy."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import torch
from torch.nn import functional as F

from railseg.net.losses import SegLoss, lovasz_softmax, weighted_cross_entropy

torch.set_num_threads(1)


def _jaccard_loss(fg: np.ndarray, wrong: np.ndarray) -> float:
    """1 - |fg minus wrong| / |fg or wrong|: the Jaccard loss of a set of mispredicted points."""
    union = (fg | wrong).sum()
    return 0.0 if union == 0 else 1.0 - (fg & ~wrong).sum() / union


def _extension(fg: np.ndarray, m: np.ndarray) -> float:
    """Lovász extension at errors m in [0, 1]: the integral over t of loss({m >= t}) dt."""
    levels = np.unique(np.r_[0.0, m])
    return sum((hi - lo) * _jaccard_loss(fg, m >= hi) for lo, hi in itertools.pairwise(levels))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lovasz_softmax_equals_the_integral_form_of_the_extension(seed):
    rng = np.random.default_rng(seed)
    p, c = 9, 3
    probs = torch.softmax(torch.from_numpy(rng.normal(size=(p, c))), dim=1)
    labels = torch.from_numpy(rng.integers(0, c - 1, p))  # class 2 absent: "present" skips it
    labels[3] = 255
    valid = labels.numpy() != 255
    expected = []
    for k in range(c):
        fg = labels.numpy()[valid] == k
        if fg.any():
            m = np.abs(fg - probs.numpy()[valid, k])
            expected.append(_extension(fg, m))
    got = lovasz_softmax(probs, labels)
    assert got.item() == pytest.approx(np.mean(expected), abs=1e-9)


def test_lovasz_on_hard_predictions_is_one_minus_iou_for_every_prediction():
    labels = torch.tensor([0, 1, 1, 2, 0])
    for pred in itertools.product(range(3), repeat=len(labels)):
        probs = F.one_hot(torch.tensor(pred), 3).double()
        ious = []
        for k in range(3):
            t, q = labels.numpy() == k, np.array(pred) == k
            ious.append((t & q).sum() / (t | q).sum())
        loss = lovasz_softmax(probs, labels)
        assert loss.item() == pytest.approx(1.0 - np.mean(ious), abs=1e-12), pred


def test_lovasz_all_ignored_is_zero_with_a_gradient():
    logits = torch.zeros(4, 3, requires_grad=True)
    loss = lovasz_softmax(logits.softmax(1), torch.full((4,), 255))
    loss.backward()
    assert loss.item() == 0.0 and logits.grad is not None


def test_cross_entropy_point_weights_class_weights_and_ignore():
    rng = np.random.default_rng(3)
    logits = torch.from_numpy(rng.normal(size=(6, 5)))
    labels = torch.tensor([0, 1, 2, 255, 4, 1])
    pw = torch.tensor([1.0, 0.5, 1.0, 1.0, 0.0, 1.0], dtype=torch.float64)
    cw = torch.tensor([1.0, 2.0, 4.0, 4.0, 2.0], dtype=torch.float64)
    nll = -torch.log_softmax(logits, 1)
    keep = [0, 1, 2, 5]  # the ignored point and the zero-weight one drop out
    w = torch.tensor([1.0 * 1, 0.5 * 2, 1.0 * 4, 1.0 * 2], dtype=torch.float64)
    manual = (nll[keep, labels[keep]] * w).sum() / w.sum()
    got = weighted_cross_entropy(logits, labels, pw, cw)
    assert got.item() == pytest.approx(manual.item(), rel=1e-12)
    plain = weighted_cross_entropy(logits, labels)
    assert plain.item() == pytest.approx(F.cross_entropy(logits, labels, ignore_index=255).item())


def test_seg_loss_leaves_low_weight_points_out_of_lovasz():
    logits = torch.randn(8, 5, generator=torch.Generator().manual_seed(0))
    labels = torch.tensor([0, 1, 2, 3, 4, 0, 1, 2])
    w = torch.tensor([1.0, 1.0, 1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
    out = SegLoss([1.0] * 5, lovasz_weight=1.0, min_point_weight=0.5)(logits, labels, w)
    ref = lovasz_softmax(logits.softmax(1)[:5], labels[:5])
    assert out["lovasz"].item() == pytest.approx(ref.item())
    assert out["loss"].item() == pytest.approx(out["ce"].item() + out["lovasz"].item())
