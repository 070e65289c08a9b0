"""Lineside objects and vegetation: codes, clearances, solid crowns, randomised draws."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic import poles as P
from synthetic.alignment import draw_corridor
from synthetic.lineside import SIGNALS, draw_params
from synthetic.scene import OHL_RANDOMISED, SceneParams, build_scene
from synthetic.vegetation import LINESIDE_GAP

QUIET = dict(electrified=True, electrified_fraction=1.0, overbridge=False, level_crossing=False,
             tunnel=False, noise_barrier=False)  # fmt: skip


def scene_of(seed: int, n_tracks: int, **over):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=n_tracks)
    params = SceneParams.draw(rng, **{**QUIET, **over})
    return build_scene(cor.axes, params, rng, extent=(-120.0, -120.0, 120.0, 120.0))


ALL = dict(n_signals=6, lamp_posts=True, telegraph_line=True, pole_spacing=45.0,
           n_lighting_poles=3, n_cabinets=4, cable_trough=True, lineside_veg_per_100m=4.0,
           station=True)  # fmt: skip


@pytest.fixture(scope="module", params=[(31, 1), (32, 2)])
def busy(request):
    seed, n = request.param
    return scene_of(seed, n, **ALL)


def _verts(m, sel):
    return m.vertices[np.unique(m.triangles[sel])]


def test_every_kind_is_present_with_its_own_code(busy):
    m, truth = busy.meshes, busy.truth
    kinds = {q["kind"] for q in truth["poles"]}
    assert {"lamp", "lighting", "telegraph", "platform_lamp"} <= kinds
    assert kinds & set(SIGNALS)
    for q in truth["poles"]:
        codes = set(np.unique(m.tri_code[m.tri_instance == q["instance"]]).tolist())
        assert codes == {q["code"]}
        assert q["code"] == (P.SIGNAL if q["kind"] in SIGNALS else P.POLE)
    assert len(truth["cabinets"]) >= 4
    assert (m.tri_code == P.TROUGH).sum() > 100
    masts = {q["instance"] for q in truth["masts"]}
    assert not masts & {q["instance"] for q in truth["poles"] + truth["cabinets"]}


def test_poles_and_signals_keep_clear_of_tracks_and_masts(busy):
    allaxes = np.concatenate([a.xyz[:, :2] for a in busy.axes])
    tree = cKDTree(allaxes)
    for q in busy.truth["poles"]:
        lo = {"dwarf_signal": 1.7, "post_signal": 2.3, "speed_board": 2.2}.get(q["kind"], 1.6)
        assert tree.query(q["xy"])[0] >= lo - 0.05, q
    masts = np.array([q["xy"] for q in busy.truth["masts"]]).reshape(-1, 2)
    if len(masts):
        pts = np.array([q["xy"] for q in busy.truth["poles"] + busy.truth["cabinets"]])
        assert cKDTree(masts).query(pts)[0].min() >= 2.0


def test_telegraph_wires_span_pole_to_pole(busy):
    wires = [w for w in busy.wires if w.kind == "telegraph"]
    line = busy.truth["telegraph_line"]
    assert line["poles"] >= 3 and wires
    tips = np.array([q["xy"] for q in busy.truth["poles"] if q["kind"] == "telegraph"])
    for w in wires:
        assert w.code == 13
        assert cKDTree(tips).query(w.points[[0, -1], :2])[0].max() < 1.0  # ends on cross arms
        chord = np.linspace(w.points[0, 2], w.points[-1, 2], len(w.points))
        assert 0.15 < (chord - w.points[:, 2]).max() < 0.65  # it sags 0.2-0.6 m


def test_trough_beyond_ballast_and_around_masts(busy):
    m = busy.meshes
    v = _verts(m, m.tri_code == P.TROUGH)
    bw = busy.truth["ballast_half_width"]
    allaxes = np.concatenate([a.xyz[:, :2] for a in busy.axes])
    assert cKDTree(allaxes).query(v[:, :2])[0].min() >= bw + 0.4 - 0.35
    masts = np.array([q["xy"] for q in busy.truth["masts"]]).reshape(-1, 2)
    if len(masts):
        assert cKDTree(masts).query(v[:, :2])[0].min() >= 0.3


def test_lineside_vegetation_within_two_to_five_m_of_the_outer_rail(busy):
    lv = busy.truth["lineside_vegetation"]
    assert lv["trees"] + lv["shrubs"] >= 3
    assert all(LINESIDE_GAP[0] - 1e-6 <= g <= LINESIDE_GAP[1] + 1e-6 for g in lv["gap_m"])
    m = busy.meshes
    v = _verts(m, np.isin(m.tri_code, [3, 4, 5]))
    rails = np.concatenate([r["top"][:, :2] for r in busy.rails])
    d = cKDTree(rails).query(v[:, :2])[0]
    assert d.min() >= LINESIDE_GAP[0] - 0.1  # no leaf nearer than 2 m to a rail
    assert (d < LINESIDE_GAP[1]).sum() > 50  # but many within 5 m


def test_tree_crowns_are_solid_lobes_not_shells():
    import open3d as o3d

    scene = scene_of(33, 1, trees_per_ha=30.0, lineside_veg_per_100m=0.0)
    m = scene.meshes
    sel = (m.tri_code == 5) & (m.tri_material == 5)  # crowns (trunks are wood)
    tri = m.triangles[sel]
    rc = o3d.t.geometry.RaycastingScene()
    rc.add_triangles(o3d.core.Tensor(m.vertices.astype(np.float32)),
                     o3d.core.Tensor(tri.astype(np.uint32)))  # fmt: skip
    v = _verts(m, sel)
    rng = np.random.default_rng(0)
    pick = v[rng.choice(len(v), 400)]
    o = np.column_stack([pick[:, :2] + rng.normal(0, 0.5, (400, 2)), np.full(400, 200.0)])
    rays = np.column_stack([o, np.tile([0, 0, -1.0], (400, 1))]).astype(np.float32)
    n = rc.count_intersections(o3d.core.Tensor(rays)).numpy()
    hit = n[n > 0]
    assert len(hit) > 200
    assert np.mean(hit) >= 3.0  # overlapping lobes: several surfaces per ray
    assert len(np.unique(hit)) >= 4  # irregular: not the fixed 2/4/6 of nested shells


def test_randomise_spans_the_ranges_and_leaves_other_fields():
    drawn = [draw_params(np.random.default_rng(s), randomise=True) for s in range(200)]
    sig = [d["n_signals"] for d in drawn]
    assert min(sig) == 0 and max(sig) == 8
    sp = [d["pole_spacing"] for d in drawn]
    assert 30 <= min(sp) < 35 and 65 < max(sp) <= 70
    assert max(d["lineside_veg_per_100m"] for d in drawn) > 5.5
    a = SceneParams.draw(np.random.default_rng(5))
    b = SceneParams.draw(np.random.default_rng(5), randomise=True)
    keys = set(draw_params(np.random.default_rng(0), randomise=True))
    # the railway objects (turnouts, trains, ...) have a randomise path of their own
    from synthetic.track_objects import draw_params as railway

    keys |= set(railway(np.random.default_rng(0), True)) | set(OHL_RANDOMISED)
    assert {k: v for k, v in vars(a).items() if k not in keys} == {
        k: v for k, v in vars(b).items() if k not in keys
    }
