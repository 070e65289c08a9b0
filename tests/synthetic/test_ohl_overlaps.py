"""Catenary overlaps: two contact wires over a span, anchor masts with guy wires."""

from __future__ import annotations

import numpy as np
import pytest

from synthetic.alignment import draw_corridor
from synthetic.anchors import RISE, SEPARATION
from synthetic.scene import SceneParams, build_scene


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(1)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=1)
    p = SceneParams.draw(rng, overlap_prob=1.0, electrified=True, electrified_fraction=1.0,
                         tunnel=False)  # fmt: skip
    return build_scene(cor.axes, p, rng, extent=(-120, -120, 120, 120)), p


def test_two_contact_wires_side_by_side_over_the_overlap_span(scene):
    sc, p = scene
    (ov,) = sc.truth["overlaps"]
    wires = [w for w in sc.wires if w.kind == "overlap_contact"]
    mess = [w for w in sc.wires if w.kind == "overlap_messenger"]
    assert len(wires) == 2 and len(mess) == 2
    assert {w.code for w in wires} == {14} and {w.code for w in mess} == {64}
    a, b = wires
    for end in (0, -1):  # SEPARATION apart at each support, one of them raised by RISE
        assert np.linalg.norm(a.points[end, :2] - b.points[end, :2]) == pytest.approx(
            SEPARATION, abs=1e-6
        )
        assert abs(a.points[end, 2] - b.points[end, 2]) == pytest.approx(RISE, abs=1e-6)
    mid = len(a.points) // 2
    assert abs(a.points[mid, 2] - b.points[mid, 2]) < 0.02  # both in running mid-span
    ax = sc.axes[ov["axis"]]
    zr = np.interp(ov["span"][0], ax.s, ax.xyz[:, 2])
    assert min(a.points[0, 2], b.points[0, 2]) - zr == pytest.approx(p.contact_height, abs=0.03)


def test_anchor_masts_have_guy_wires_and_anchor_sections_are_ignore(scene):
    sc, _ = scene
    (ov,) = sc.truth["overlaps"]
    anchors = {a["mast"] for a in ov["anchors"]}
    masts = {m["instance"]: m for m in sc.truth["masts"]}
    assert all(masts[k].get("anchor") for k in anchors) and len(anchors) == 2
    guys = [w for w in sc.wires if w.kind == "guy"]
    assert len(guys) == 2 and {w.code for w in guys} == {13}
    for g, a in zip(guys, ov["anchors"], strict=True):
        top, foot = g.points[0], g.points[-1]
        assert np.linalg.norm(top[:2] - np.asarray(a["xy"])) < 1e-6
        assert np.linalg.norm(foot[:2] - top[:2]) > 4.0
        assert foot[2] == pytest.approx(sc.ground(foot[None, :2])[0] + 0.2, abs=1e-6)
    assert {w.code for w in sc.wires if w.kind == "anchor"} == {0}
    assert len(sc.truth["spans"]) >= 3  # the other spans are as before
