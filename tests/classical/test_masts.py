"""Masts and portals on small synthetic tiles with truth tracks."""

from __future__ import annotations

import numpy as np
import pytest
from _wire_data import iou, wire_tile

from railseg.classes import CATENARY_WIRE, CONTACT_WIRE
from railseg.classical.masts import segment_masts
from railseg.classical.wires import segment_wires


def _run(w):
    contact, catenary, _ = segment_wires(w.xyz, w.tracks, None, None)
    labels = np.zeros(len(w.xyz), np.uint8)
    labels[contact], labels[catenary] = CONTACT_WIRE, CATENARY_WIRE
    return segment_masts(w.xyz, w.tracks, labels, None)


@pytest.mark.parametrize("seed", [11, 12])
def test_side_masts(seed):
    w = wire_tile(seed, 1, mast_type="h_beam", mast_side="alternate", mast_spacing=40.0)
    mask, conf, inst = _run(w)
    assert iou(mask, w.codes, 15) > 0.8
    assert conf.dtype == np.float32 and inst.dtype == np.uint32
    # each predicted instance lies on one truth mast
    for i in np.unique(inst[mask]):
        truth = w.instance[(inst == i) & (w.codes == 15)]
        assert len(np.unique(truth)) == 1


def test_portal_beam_is_mast():
    w = wire_tile(5, 2, portal_prob=1.0, feeder=False)
    mask, _, inst = _run(w)
    assert iou(mask, w.codes, 15) > 0.8
    beam = (w.codes == 15) & (np.abs(w.xyz[:, 2] - w.xyz[w.codes == 15, 2].max()) < 0.3)
    assert (mask[beam]).mean() > 0.8


def test_no_masts_without_tracks():
    w = wire_tile(5, 2)
    mask, conf, inst = segment_masts(w.xyz, [], np.zeros(len(w.xyz), np.uint8), None)
    assert not mask.any() and not inst.any() and not conf.any()
