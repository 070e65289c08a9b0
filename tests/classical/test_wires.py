"""Contact and catenary wires on small synthetic tiles with truth tracks."""

from __future__ import annotations

import numpy as np
from _wire_data import iou, wire_tile

from railseg.classical.catenary import CatenaryConfig, grow_step
from railseg.classical.contact import ContactConfig
from railseg.classical.corridor import Corridor
from railseg.classical.wires import contact_band, segment_wires

CC, KC = ContactConfig(), CatenaryConfig()


def test_wires_match_truth_with_distractors():
    w = wire_tile(5, 2, feeder=True, hv_crossing=True, portal_prob=1.0)
    contact, catenary, conf = segment_wires(w.xyz, w.corridor(), CC, KC)
    assert iou(contact, w.codes, 14) > 0.85
    assert iou(catenary, w.codes, 64) > 0.85
    assert not (contact & catenary).any()
    assert not ((contact | catenary) & (w.codes == 13)).any()  # feeders, HV line rejected
    assert conf.dtype == np.float32 and (conf[contact | catenary] > 0).all()
    assert (conf[~(contact | catenary)] == 0).all()


def test_sparse_messenger_is_grown_across_gaps():
    w = wire_tile(6, 2)
    k = np.random.default_rng(0).random(len(w.xyz)) < 0.2  # about 6 pts/m2: a sparse ALS
    xyz, codes = w.xyz[k], w.codes[k]
    _, catenary, _ = segment_wires(xyz, w.corridor(xyz), CC, KC)
    assert iou(catenary, codes, 64) > 0.9
    _, fixed, _ = segment_wires(xyz, w.corridor(xyz), CC, CatenaryConfig(grow_gaps=0))
    assert iou(fixed, codes, 64) < 0.5  # a fixed 3 m step breaks the messenger up


def test_grow_step_scales_only_at_low_density():
    cfg = CatenaryConfig()
    assert grow_step(np.linspace(0, 100, 1001), cfg) == cfg.grow_ds  # dense: unchanged
    assert np.isclose(grow_step(np.linspace(0, 100, 101), cfg), cfg.grow_gaps * 1.0)
    assert grow_step(np.linspace(0, 100, 21), cfg) == cfg.max_grow_ds  # 5 m gaps: capped
    assert grow_step(np.zeros(1), cfg) == cfg.grow_ds


def test_contact_band_is_estimated_from_the_data():
    w = wire_tile(6, 1, contact_height=6.3)
    f = w.corridor().frame(w.xyz)
    near = (f.track == 0) & (f.h > 3)
    hc = contact_band(f.s[near], f.d[near], f.h[near], CC)
    assert hc is not None and abs(hc - 6.3) < 0.1


def test_unelectrified_tile_has_no_wires():
    w = wire_tile(5, 2, electrified=False, hv_crossing=True)
    contact, catenary, _ = segment_wires(w.xyz, w.corridor(), CC, KC)
    assert contact.sum() == 0 and catenary.sum() == 0


def test_no_tracks_no_points():
    xyz = np.random.default_rng(0).uniform(0, 50, (100, 3))
    for tracks, pts in (([], xyz), (wire_tile(5, 2).tracks, xyz[:0])):
        contact, catenary, conf = segment_wires(pts, Corridor.build(pts, tracks), CC, KC)
        assert contact.shape == catenary.shape == conf.shape == (len(pts),)
        assert not contact.any() and not catenary.any()
