"""Near pole instances whose top the field of view cuts off (railseg.scans.pole_cut): kept on
the network's word, where the verifier cannot see what a mast carries."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from railseg import classes
from railseg.scans import pole_cut
from railseg.scans.labels import net_instances
from railseg.scans.pole_verify import load_verifier

TOP_DEG = 15.0  # the scan's top beam


def stub(x: float, y: float, top_deg: float) -> np.ndarray:
    """An upright column 0.3 m wide at (x, y) from 4 m below the sensor up to ``top_deg``."""
    rng = np.hypot(x, y)
    z = np.arange(-4.0, rng * np.tan(np.radians(top_deg)), 0.1)
    ring = np.array([[0.0, 0.0], [0.0, 0.1], [0.0, 0.2], [0.0, 0.3]]) - [0.0, 0.15]
    xy = np.repeat(ring + [x, y], len(z), axis=0)
    return np.column_stack([xy, np.tile(z, len(ring))])


def scene(poles: list[np.ndarray], mast_p: float):
    """Flat ground 4 m below the sensor, a tree whose top reaches the top beam, ``poles`` that
    the network labels mast at ``mast_p``; no wire anywhere (they are above the field)."""
    gx, gy = np.meshgrid(np.arange(2, 40, 0.5), np.arange(-12, 12, 0.5))
    ground = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, -4.0)])
    tree = np.array([[30.0, -10.0, 30.0 * np.tan(np.radians(TOP_DEG))]])
    xyz = np.vstack([ground, tree, *poles])
    idx = np.zeros(len(xyz), np.uint8)
    idx[len(ground) + 1 :] = classes.MAST
    probs = np.full((len(xyz), classes.NUM_CLASSES), 0.02, np.float32)
    probs[:, classes.OTHER] = 0.92
    probs[idx == classes.MAST] = (1 - mast_p) / (classes.NUM_CLASSES - 1)
    probs[idx == classes.MAST, classes.MAST] = mast_p
    return xyz, idx, probs


def test_a_top_at_the_top_beam_is_cut_off_and_a_lower_one_is_not() -> None:
    cut, low = stub(7.0, 3.0, TOP_DEG - 0.3), stub(7.0, -3.0, TOP_DEG - 5.0)
    xyz, _, _ = scene([cut, low], 0.9)
    start = len(xyz) - len(cut) - len(low)
    members = [start + np.arange(len(cut)), start + len(cut) + np.arange(len(low))]
    assert pole_cut.cut_off(xyz, members).tolist() == [True, False]
    assert pole_cut.cut_off(xyz, []).shape == (0,)


@pytest.mark.parametrize(
    ("where", "top", "mast_p", "kept"),
    [
        ((7.0, 3.0), TOP_DEG - 0.3, 0.9, True),  # near, cut off, sure: the network's word
        ((7.0, 3.0), TOP_DEG - 0.3, 0.6, False),  # not sure enough
        ((25.0, 3.0), TOP_DEG - 0.3, 0.9, False),  # too far: the verifier judges
        ((7.0, 3.0), TOP_DEG - 5.0, 0.9, False),  # its top is in view: the verifier judges
    ],
)
def test_only_near_sure_cut_off_instances_pass_a_verifier_that_rejects_everything(
    where: tuple[float, float], top: float, mast_p: float, kept: bool
) -> None:
    pole = stub(*where, top)
    xyz, idx, probs = scene([pole], mast_p)
    v = replace(load_verifier(), threshold=1.0)  # rejects every instance it judges
    out_idx, out_inst = net_instances(xyz, idx, probs, verifier=v)
    mine = slice(len(xyz) - len(pole), len(xyz))
    assert bool((out_idx[mine] == classes.MAST).all()) is kept
    assert bool((out_inst[mine] > 0).all()) is kept
    assert (idx[mine] == classes.MAST).all()  # the inputs are left as they were
