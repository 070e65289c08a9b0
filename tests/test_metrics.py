"""IoU with torchmetrics: per class, ignore honoured, file pairing, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from railseg import classes
from railseg.errors import InputError
from railseg.evaluate import evaluate_pairs, pair_files
from railseg.evaluate import to_markdown as markdown
from railseg.io.las import write_points
from railseg.metrics import jaccard, new_metric


def test_jaccard_by_hand_and_ignore():
    truth = np.array([1, 1, 1, 0, 0, classes.IGNORE_INDEX])
    pred = np.array([1, 1, 0, 0, 1, 1])
    iou = jaccard(pred, truth)
    assert iou[1] == pytest.approx(2 / 4)  # the ignored point's prediction does not count
    assert iou[0] == pytest.approx(1 / 3)
    assert np.isnan(iou[classes.MAST])


def test_pooled_accumulates():
    m = new_metric()
    jaccard(np.array([1, 0]), np.array([1, 0]), m)
    jaccard(np.array([0, 0]), np.array([1, 0]), m)
    assert m.compute()[1].item() == pytest.approx(1 / 2)


def _las(path, codes):
    xyz = np.column_stack([np.arange(len(codes)), np.zeros(len(codes)), np.zeros(len(codes))])
    write_points(path, xyz + 1000.0, classification=np.asarray(codes, np.uint8))


def test_pairing_and_evaluation(tmp_path):
    (tmp_path / "p").mkdir()
    (tmp_path / "t").mkdir()
    _las(tmp_path / "t" / "tile_000.laz", [10, 10, 14, 0, 2])
    _las(tmp_path / "t" / "tile_000_input.laz", [1, 1, 1, 1, 1])  # inputs are not truth
    _las(tmp_path / "p" / "tile_000_input.las", [10, 2, 14, 10, 2])
    pairs = pair_files(tmp_path / "p", tmp_path / "t")
    assert [(a.name, b.name) for a, b in pairs] == [("tile_000_input.las", "tile_000.laz")]
    ev = evaluate_pairs(pairs)
    assert ev.pooled[classes.RAIL] == pytest.approx(1 / 2)
    assert ev.pooled[classes.CONTACT_WIRE] == pytest.approx(1.0)
    assert "| tile_000 | 0.500 | 1.000 |" in markdown(ev)


def test_mismatched_counts_is_an_input_error(tmp_path):
    _las(tmp_path / "a.laz", [10, 2])
    _las(tmp_path / "b.laz", [10, 2, 2])
    with pytest.raises(InputError, match="points"):
        evaluate_pairs(pair_files(tmp_path / "a.laz", tmp_path / "b.laz"))
    with pytest.raises(InputError):
        pair_files(tmp_path / "missing.laz", tmp_path / "b.laz")
