"""The pole verifier and the portal merge after the scan network (railseg.scans.pole_verify,
railseg.scans.pole_portals), on hand-made scenes in the sensor frame (z 0 at the sensor, rails at
-3.9 m, contact wire at +1.7 m and messenger at +3.0 m, as on the synthetic trips)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from railseg import classes
from railseg.errors import InputError
from railseg.scans.labels import group_instances, net_instances
from railseg.scans.pole_portals import merge_portals
from railseg.scans.pole_verify import (
    FEATURES,
    MODEL,
    instance_features,
    load_verifier,
    verify_poles,
)

OTHER, RAIL, MAST = classes.OTHER, classes.RAIL, classes.MAST


def _line(p0, p1, step: float = 0.1) -> np.ndarray:
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    n = int(np.linalg.norm(p1 - p0) / step) + 1
    return p0 + np.linspace(0, 1, n)[:, None] * (p1 - p0)


def _column(x: float, y: float, z0: float, z1: float, r: float = 0.15) -> np.ndarray:
    z = np.arange(z0, z1, 0.1)
    ring = ((r, 0), (-r, 0), (0, r), (0, -r))
    return np.vstack([np.column_stack([np.full_like(z, x + a), np.full_like(z, y + b), z])
                      for a, b in ring])  # fmt: skip


def _scene(parts: list[tuple[np.ndarray, int, float]]):
    """Points, network labels and probabilities (``mast`` on mast points, 0.98 elsewhere)."""
    gx, gy = np.meshgrid(np.arange(0, 40, 0.5), np.arange(-12, 12, 0.5))
    ground = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, -4.1)])
    track = [(ground, OTHER, 0.0),
             (np.vstack([_line((0, s, -3.9), (40, s, -3.9)) for s in (-0.72, 0.72)]), RAIL, 0),
             (_line((0, 0.2, 1.7), (40, 0.2, 1.7)), classes.CONTACT_WIRE, 0.0),
             (_line((0, 0.2, 3.0), (40, 0.2, 3.0)), classes.CATENARY_WIRE, 0.0)]  # fmt: skip
    parts = track + parts
    xyz = np.vstack([p for p, _, _ in parts])
    idx = np.concatenate([np.full(len(p), c, np.uint8) for p, c, _ in parts])
    probs = np.zeros((len(xyz), classes.NUM_CLASSES), np.float32)
    sure = [np.full(len(p), m if c == MAST else 0.98) for p, c, m in parts]
    probs[np.arange(len(xyz)), idx] = np.concatenate(sure)
    probs[:, OTHER] += 1.0 - probs.sum(axis=1)
    return xyz, idx, probs


def _mast_and_lamp(lamp_confidence: float):
    """A mast 3.2 m beside the track with a cantilever to the wire, and a lamp post 7.5 m on
    the other side with its arm, both seen by the network as masts."""
    return _scene([
        (_column(12, 3.2, -4.0, 3.6), MAST, 0.9),
        (_line((12, 3.0, 3.1), (12, 0.4, 2.9)), OTHER, 0.0),
        (_column(15, -7.5, -4.0, 2.0, 0.1), MAST, lamp_confidence),
        (_line((15, -7.5, 2.0), (15, -6.3, 1.9)), MAST, lamp_confidence),
    ])  # fmt: skip


def test_the_features_of_a_wired_mast_and_of_a_lamp_post() -> None:
    xyz, idx, probs = _mast_and_lamp(0.9)
    inst = group_instances(xyz, idx == MAST)
    ids, feats = instance_features(xyz, idx, probs, inst)
    assert len(ids) == 2 and feats.shape == (2, len(FEATURES))
    mast, lamp = (dict(zip(FEATURES, row, strict=True)) for row in feats)
    assert mast["top_m"] == pytest.approx(7.6, abs=0.15) and mast["wire_m"] == pytest.approx(3.0)
    assert mast["wire_points"] > 1.5 and mast["top_over_wire_m"] > 0.5
    assert lamp["wire_m"] == pytest.approx(7.7) and lamp["wire_points"] == 0
    assert lamp["top_over_wire_m"] == -3.0 and lamp["width_m"] < 0.2


def test_the_wired_mast_ranks_above_a_lamp_post_of_the_same_confidence() -> None:
    xyz, idx, probs = _mast_and_lamp(0.9)
    inst = group_instances(xyz, idx == MAST)
    p_mast, p_lamp = load_verifier().probability(instance_features(xyz, idx, probs, inst)[1])
    assert p_mast > 0.95 and p_mast - p_lamp > 0.3


def test_a_mast_is_kept_and_a_lamp_post_of_a_usual_confidence_given_back() -> None:
    xyz, idx, probs = _mast_and_lamp(0.6)  # lamp-post instances on dev trips: median 0.56
    inst = group_instances(xyz, idx == MAST)
    new_idx, new_inst = verify_poles(xyz, idx, probs, inst, load_verifier())
    mast = inst == inst[np.argmin(np.hypot(xyz[:, 0] - 12, xyz[:, 1] - 3.2))]
    lamp = (inst > 0) & ~mast
    assert mast.sum() > 100 and lamp.sum() > 100
    assert (new_idx[mast] == MAST).all() and (new_inst[mast] == inst[mast]).all()
    assert (new_idx[lamp] == OTHER).all() and (new_inst[lamp] == 0).all()
    assert (idx[lamp] == MAST).all()  # the inputs are left as they were


def _legs(x: float, reach: float, beam: bool, top: float = 3.5):
    """Two legs 5.6 m either side of the track at ``x`` (tops at ``top``, the ground at
    -4.1 m); each one's top points reach ``reach`` m towards the other; with ``beam``, a beam
    between them."""
    parts = []
    for y, s in ((5.6, -1.0), (-5.6, 1.0)):
        parts.append((_column(x, y, -4.0, top), MAST, 0.9))
        if reach:
            parts.append((_line((x, y, top - 0.2), (x, y + s * reach, top - 0.2)), MAST, 0.9))
    if beam:
        parts.append((_line((x, 4.5, 3.3), (x, -4.5, 3.3), 0.2), OTHER, 0.0))
    return _scene(parts)


def test_portal_legs_with_their_beam_become_one_instance_and_the_beam_a_mast() -> None:
    xyz, idx, probs = _legs(25.0, 0.3, beam=True)
    inst = group_instances(xyz, idx == MAST)
    assert len(np.unique(inst[inst > 0])) == 2
    new_idx, new_inst = merge_portals(xyz, idx, inst)
    assert len(np.unique(new_inst[new_inst > 0])) == 1
    beam = (np.abs(xyz[:, 1]) < 4.0) & (np.abs(xyz[:, 2] - 3.3) < 0.05) & (xyz[:, 0] == 25.0)
    assert beam.sum() > 10 and (new_idx[beam] == MAST).all() and (new_inst[beam] > 0).all()


def test_two_masts_with_cantilevers_and_no_beam_stay_apart() -> None:
    xyz, idx, probs = _legs(6.0, 2.5, beam=False)
    inst = group_instances(xyz, idx == MAST)
    new_idx, new_inst = merge_portals(xyz, idx, inst)
    assert len(np.unique(new_inst[new_inst > 0])) == 2 and (new_idx == idx).all()


def test_a_portal_over_the_sensor_is_one_instance_without_its_beam() -> None:
    xyz, idx, probs = _legs(3.0, 0.0, beam=False)
    inst = group_instances(xyz, idx == MAST)
    _, new_inst = merge_portals(xyz, idx, inst)
    assert len(np.unique(inst[inst > 0])) == 2 and len(np.unique(new_inst[new_inst > 0])) == 1
    xyz, idx, _ = _legs(30.0, 0.0, beam=False)
    _, far = merge_portals(xyz, idx, group_instances(xyz, idx == MAST))
    assert len(np.unique(far[far > 0])) == 2  # far ahead, its beam would be in view


def test_the_tall_legs_of_a_head_span_become_one_instance_without_a_beam() -> None:
    """Legs 11.2 m apart across the track, 30 m ahead, no beam seen: 11.5 m tall (a
    head-span) they are joined; 7.6 m tall (two masts facing each other) they stay apart."""
    xyz, idx, _ = _legs(30.0, 0.3, beam=False, top=7.4)
    inst = group_instances(xyz, idx == MAST)
    assert len(np.unique(inst[inst > 0])) == 2
    _, joined = merge_portals(xyz, idx, inst)
    assert len(np.unique(joined[joined > 0])) == 1
    xyz, idx, _ = _legs(30.0, 0.3, beam=False)
    _, apart = merge_portals(xyz, idx, group_instances(xyz, idx == MAST))
    assert len(np.unique(apart[apart > 0])) == 2


def test_net_instances_runs_the_verifier_and_the_merge() -> None:
    xyz, idx, probs = _mast_and_lamp(0.6)
    plain_idx, plain = net_instances(xyz, idx, probs)
    v_idx, checked = net_instances(xyz, idx, probs, verifier=load_verifier(), portals=True)
    assert len(np.unique(plain[plain > 0])) == 2 and len(np.unique(checked[checked > 0])) == 1
    assert (plain_idx == MAST).sum() > (v_idx == MAST).sum() > 100


def test_a_bad_verifier_file_is_one_line(tmp_path) -> None:
    bad = tmp_path / "v.json"
    bad.write_text(json.dumps({"features": ["height"]}))
    with pytest.raises(InputError, match="not a pole verifier"):
        load_verifier(bad)
    with pytest.raises(InputError, match="cannot read"):
        load_verifier(tmp_path / "missing.json")
    good = json.loads(MODEL.read_text())
    good["coef"] = good["coef"][:-1]
    bad.write_text(json.dumps(good))
    with pytest.raises(InputError, match="wrong length"):
        load_verifier(bad)
