"""Network pole instances the network is unsure of are given back (railseg.scans.labels)."""

from __future__ import annotations

import numpy as np

from railseg import classes
from railseg.scans.labels import drop_unsure_poles

MIN_POLE_CONFIDENCE = 0.8  # the option's value that bench/quality/scan_poles.py measures


def _probs(mast: float, second: int, n: int) -> np.ndarray:
    p = np.zeros((n, classes.NUM_CLASSES), np.float32)
    p[:, classes.MAST] = mast
    p[:, second] = 1.0 - mast
    return p


def test_an_unsure_instance_takes_its_next_class_and_loses_its_id() -> None:
    sure, unsure = _probs(0.95, 0, 20), _probs(0.6, classes.CATENARY_WIRE, 15)
    probs = np.vstack([sure, unsure, _probs(0.1, 0, 5)])
    idx = probs.argmax(axis=1).astype(np.uint8)
    inst = np.r_[np.full(20, 1), np.full(15, 2), np.zeros(5)].astype(np.uint32)
    new_idx, new_inst = drop_unsure_poles(idx, probs, inst, MIN_POLE_CONFIDENCE)
    assert (new_idx[:20] == classes.MAST).all() and (new_inst[:20] == 1).all()
    assert (new_idx[20:35] == classes.CATENARY_WIRE).all() and (new_inst[20:35] == 0).all()
    assert (new_idx[35:] == idx[35:]).all() and (new_inst[35:] == 0).all()
    assert (idx[20:35] == classes.MAST).all()  # the inputs are left as they were


def test_no_instances_pass_through() -> None:
    probs = _probs(0.1, 0, 4)
    idx = probs.argmax(axis=1).astype(np.uint8)
    inst = np.zeros(4, np.uint32)
    out_idx, out_inst = drop_unsure_poles(idx, probs, inst, 0.8)
    assert out_idx is idx and out_inst is inst
