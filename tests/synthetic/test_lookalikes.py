"""Look-alikes of masts (synthetic.lookalikes): every kind placed, never code 15, drawn only
when asked, the same bytes from the same seed."""

from __future__ import annotations

import numpy as np
import pytest

from synthetic import lookalikes as la
from synthetic import poles as P
from synthetic.alignment import draw_corridor
from synthetic.lidar import LidarConfig
from synthetic.lidar_scene import LidarScene
from synthetic.scene import SceneParams, build_scene

BASE = {
    "electrified": True,
    "electrified_fraction": 1.0,
    "tunnel": False,
    "overbridge": False,
    "level_crossing": False,
    "station": True,
    "turnouts": 0,
}
CODE = {"signal_gantry": P.SIGNAL, "tree_trunk": P.TRUNK}
ASK = {k: 2 for k in la.KINDS} | {"telegraph": 1}


def scene_of(seed: int, spec, n_tracks: int = 2):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 300.0, centre=(0.0, 0.0, 3.0), n_tracks=n_tracks)
    params = SceneParams.draw(rng, **BASE)
    la.attach(params, spec)
    return build_scene(cor.axes, params, rng, extent=(-100.0, -100.0, 100.0, 100.0))


@pytest.fixture(scope="module")
def busy():
    return scene_of(21, la.draw(21, lookalikes=ASK))


def test_every_kind_is_placed_and_never_a_mast(busy):
    m, truth = busy.meshes, busy.truth
    placed = truth["lookalikes"]["placed"]
    for kind in ("lamp_plain", "lamp_arm", "signal_gantry", "tree_trunk", "platform_lamp_tall"):
        assert placed[kind] >= 1, kind
    alike = [q for q in truth["poles"] if q["kind"] in la.KINDS]
    assert len(alike) >= sum(placed[k] for k in la.KINDS[:5])
    masts = {q["instance"] for q in truth["masts"]}
    for q in alike:
        codes = set(np.unique(m.tri_code[m.tri_instance == q["instance"]]).tolist())
        assert codes == {CODE.get(q["kind"], P.POLE)} and 15 not in codes
        assert q["instance"] not in masts
    assert set(np.unique(m.tri_instance[m.tri_code == 15]).tolist()) == masts


def test_look_alikes_stand_where_masts_do(busy):
    """The arm of a lamp_arm reaches over the track; a gantry's legs flank its tracks; the
    tall platform lamps are 6-8 m tall."""
    m, axes = busy.meshes, busy.axes
    allxy = np.concatenate([a.xyz[:, :2] for a in axes])
    for q in busy.truth["poles"]:
        v = m.vertices[np.unique(m.triangles[m.tri_instance == q["instance"]])]
        if q["kind"] == "lamp_arm":
            d = np.hypot(*(allxy - q["xy"]).T).min()
            assert 2.6 <= d <= 4.6
            assert np.hypot(*(v[:, :2] - q["xy"]).T).max() >= d - 1.2
        if q["kind"] == "signal_gantry":
            a, b = np.asarray(q["legs"])
            assert np.hypot(*(b - a)) >= 2 * 2.8
        if q["kind"] == "platform_lamp_tall":
            assert 6.0 <= q["height"] <= 8.0 + 1e-6
        if q["kind"] == "tree_trunk":
            assert 4.0 <= q["height"] <= 12.0 + 1e-6


def test_scan_never_labels_a_look_alike_as_mast(busy):
    cfg = LidarConfig(hfov_deg=360.0, columns=720, max_range_m=60.0, ego="none")
    lidar = LidarScene.from_scene(busy, cfg)
    alike = {q["instance"]: q["kind"] for q in busy.truth["poles"] if q["kind"] in la.KINDS}
    seen = set()
    for q in busy.truth["poles"]:
        if q["kind"] not in la.KINDS[:5] or q["kind"] in {alike.get(i) for i in seen}:
            continue
        pose = np.eye(4)
        ax = busy.axes[0]
        v = int(np.argmin(np.hypot(*(ax.xyz[:, :2] - q["xy"]).T)))
        pose[:3, 3] = [*ax.xyz[v, :2], ax.xyz[v, 2] + 3.8]
        _, lab = lidar.scan(pose, np.random.default_rng(0))
        inst, code = lab >> 16, lab & 0xFFFF
        mine = np.isin(inst, list(alike))
        assert not (code[mine] == 15).any()
        seen |= set(np.unique(inst[mine]).tolist())
    assert {alike[i] for i in seen} >= {"lamp_arm", "signal_gantry", "tree_trunk"}


def test_drawn_only_when_asked_and_the_rest_unchanged():
    assert la.draw(4) is None and la.draw(4, randomise=True, lookalikes=False) is None
    assert la.draw(4, randomise=True).counts == la.draw(4, randomise=True).counts
    with pytest.raises(ValueError, match="look-alike"):
        la.draw(4, lookalikes={"windmill": 1})
    plain = scene_of(22, None, 1)
    more = scene_of(22, la.draw(22, lookalikes=ASK), 1)
    assert "lookalikes" not in plain.truth
    assert more.truth["masts"] == plain.truth["masts"]
    kinds = set(la.KINDS)
    assert [q for q in more.truth["poles"] if q["kind"] not in kinds] == [
        q for q in plain.truth["poles"] if q["kind"] not in kinds
    ]


def test_same_seed_same_bytes(busy):
    again = scene_of(21, la.draw(21, lookalikes=ASK))
    assert again.truth["lookalikes"] == busy.truth["lookalikes"]
    for f in ("vertices", "triangles", "tri_code", "tri_instance"):
        assert getattr(again.meshes, f).tobytes() == getattr(busy.meshes, f).tobytes()


def test_bare_posts_are_thin_short_and_keep_the_other_draws():
    """Bare posts: plain 3.5-6.5 m posts of at most 0.08 m radius, code 65, off the tracks;
    a spec with them places every other look-alike where a spec without them does."""
    ask = {"bare_post": 6, "lamp_plain": 2}
    with_posts = scene_of(23, la.draw(23, lookalikes=ask))
    without = scene_of(23, la.draw(23, lookalikes=ask | {"bare_post": 0}))
    m, axes = with_posts.meshes, with_posts.axes
    posts = [q for q in with_posts.truth["poles"] if q["kind"] == "bare_post"]
    assert len(posts) == with_posts.truth["lookalikes"]["placed"]["bare_post"] >= 4
    allxy = np.concatenate([a.xyz[:, :2] for a in axes])
    for q in posts:
        sel = m.tri_instance == q["instance"]
        v = m.vertices[np.unique(m.triangles[sel])]
        assert set(np.unique(m.tri_code[sel]).tolist()) == {P.POLE}
        assert np.hypot(*(v[:, :2] - q["xy"]).T).max() <= 0.08 + 1e-6
        assert 3.5 <= q["height"] <= 6.5 + 1e-6
        assert np.hypot(*(allxy - q["xy"]).T).min() >= 2.0
    lamps = [q for q in with_posts.truth["poles"] if q["kind"] == "lamp_plain"]
    assert lamps == [q for q in without.truth["poles"] if q["kind"] == "lamp_plain"]
    rand = la.draw(5, randomise=True)
    assert 0 <= rand.counts["bare_post"] <= 12
