"""Masts and portals on small synthetic tiles with truth tracks."""

from __future__ import annotations

import numpy as np
import pytest
from _wire_data import iou, wire_tile

from railseg.classes import CATENARY_WIRE, CONTACT_WIRE
from railseg.classical.catenary import CatenaryConfig
from railseg.classical.contact import ContactConfig
from railseg.classical.corridor import Corridor
from railseg.classical.masts import MastConfig, segment_masts
from railseg.classical.wires import segment_wires

CC, KC, MC = ContactConfig(), CatenaryConfig(), MastConfig()


def _run(w):
    corridor = w.corridor()
    contact, catenary, _ = segment_wires(w.xyz, corridor, CC, KC)
    labels = np.zeros(len(w.xyz), np.uint8)
    labels[contact], labels[catenary] = CONTACT_WIRE, CATENARY_WIRE
    return segment_masts(w.xyz, corridor, labels, MC)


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
    none = Corridor.build(w.xyz, [])
    mask, conf, inst = segment_masts(w.xyz, none, np.zeros(len(w.xyz), np.uint8), MC)
    assert not mask.any() and not inst.any() and not conf.any()


def _post(track, at: float, lateral: float, height: float, n: int = 40) -> np.ndarray:
    """Points of a slim pole ``lateral`` m beside ``track`` vertex ``at``, up to ``height``."""
    v = int(at * (len(track.axis) - 1))
    t = track.tangent[v]
    xy = track.axis[v, :2] + lateral * np.array([-t[1], t[0]])
    rng = np.random.default_rng(0)
    z = track.axis[v, 2] - 0.8 + np.linspace(0.0, height + 0.8, n)
    return np.column_stack([xy + rng.normal(0, 0.05, (n, 2)), z])


def test_no_masts_on_unelectrified_track():
    """Signal and lamp posts beside track without an overhead line are not masts."""
    w = wire_tile(2, 1, electrified=False, n_signals=6)
    assert ((w.codes == 66) & (w.instance > 0)).any()  # the tile has signal posts (code 66)
    assert not (w.codes == 15).any()
    # a tall signal post reaching wire height (what a mast looks like without its wire)
    post = _post(w.tracks[0], 0.5, 3.2, 7.0)
    xyz = np.vstack([w.xyz, post])
    labels = np.zeros(len(xyz), np.uint8)
    corridor = w.corridor(xyz)
    contact, catenary, _ = segment_wires(xyz, corridor, CC, KC)
    labels[contact], labels[catenary] = CONTACT_WIRE, CATENARY_WIRE
    mask, conf, inst = segment_masts(xyz, corridor, labels, MC)
    assert not mask.any() and not inst.any()
    # the post itself passes every shape test: only the missing wire rules it out
    ungated = segment_masts(xyz, corridor, labels, MastConfig(min_wire_points=0))[0]
    assert ungated[len(w.xyz) :].mean() > 0.5
