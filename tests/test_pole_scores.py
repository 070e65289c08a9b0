"""Per-pole precision and recall of scan labels (railseg.scans.pole_scores) on built scans."""

from __future__ import annotations

import numpy as np

from railseg.scans.pole_scores import PoleCounts, score_poles


def _pole(x: float, y: float, n: int, rng: np.random.Generator) -> np.ndarray:
    return np.column_stack([x + rng.normal(0, 0.05, n), y + rng.normal(0, 0.05, n),
                            rng.uniform(0, 6, n)])  # fmt: skip


def _label(code: int, inst: int, n: int) -> np.ndarray:
    return np.full(n, code | (inst << 16), np.uint32)


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """Three truth masts (20 points each, one beyond 60 m), a lamp post and ground."""
    rng = np.random.default_rng(0)
    parts = [_pole(10, 3, 20, rng), _pole(30, -3, 20, rng), _pole(80, 3, 20, rng),
             _pole(15, 6, 20, rng), rng.uniform(-50, 50, (200, 3)) * [1, 1, 0]]  # fmt: skip
    truth = [_label(15, 1, 20), _label(15, 2, 20), _label(15, 3, 20), _label(65, 4, 20),
             _label(2, 0, 200)]  # fmt: skip
    return np.vstack(parts), np.concatenate(truth)


def test_perfect_labels_score_one_and_far_poles_do_not_count() -> None:
    xyz, truth = _scene()
    c = score_poles(xyz, truth, truth)
    assert (c.true_pos, c.predicted, c.truth) == (2, 2, 2)  # the mast at 80 m is out of range
    assert c.precision == c.recall == 1.0


def test_a_lamp_post_called_a_mast_is_a_false_positive() -> None:
    xyz, truth = _scene()
    pred = truth.copy()
    pred[60:80] = 15 | (9 << 16)  # the lamp post
    c = score_poles(xyz, truth, pred)
    assert (c.true_pos, c.predicted, c.truth) == (2, 3, 2)
    assert abs(c.precision - 2 / 3) < 1e-12


def test_a_missed_mast_and_a_split_mast() -> None:
    xyz, truth = _scene()
    pred = np.full(len(truth), 1, np.uint32)
    pred[0:10] = 15 | (1 << 16)  # half of mast 1: 10 points, all of them mast 1
    pred[10:20] = 15 | (2 << 16)  # the other half as a second instance
    c = score_poles(xyz, truth, pred)
    # one half claims mast 1, the other half is a duplicate (false positive); mast 2 missed
    assert (c.true_pos, c.predicted, c.truth) == (1, 2, 2)
    assert c.recall == 0.5


def test_small_instances_are_ignored_and_counts_add() -> None:
    xyz, truth = _scene()
    pred = np.full(len(truth), 1, np.uint32)
    pred[100:105] = 15 | (3 << 16)  # 5 ground points: below the 10-point rule
    total = PoleCounts()
    total += score_poles(xyz, truth, pred)
    total += score_poles(xyz, truth, truth)
    assert (total.true_pos, total.predicted, total.truth) == (2, 2, 4)
    assert np.isnan(PoleCounts().precision)
