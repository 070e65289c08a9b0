"""Scene geometry against the drawn parameters: gauge, wires, stagger, sag, masts, labels."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic.alignment import TrackAxis, draw_corridor
from synthetic.ohl import CLEARANCE
from synthetic.scene import SceneParams, build_scene

ON = dict(electrified=True, electrified_fraction=1.0)


def corridor_scene(seed: int, n_tracks: int, **over):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=n_tracks)
    params = SceneParams.draw(rng, **{**ON, **over})
    ext = (-120.0, -120.0, 120.0, 120.0)
    return build_scene(cor.axes, params, rng, extent=ext), params


@pytest.fixture(scope="module", params=[(1, 1), (2, 2), (3, 4)])
def built(request):
    seed, n = request.param
    return corridor_scene(seed, n)


def test_gauge_between_inner_rail_faces(built):
    scene, p = built
    by_axis: dict = {}
    for r in scene.rails:
        by_axis.setdefault(r["axis"], {})[r["side"]] = r["top"]
    assert len(by_axis) == len(scene.axes)
    for sides in by_axis.values():
        d = np.linalg.norm(sides["left"] - sides["right"], axis=1)
        assert d - p.rail_head_width == pytest.approx(np.full(len(d), p.gauge), abs=1e-6)
    tri = scene.meshes.triangles[scene.meshes.tri_code == 10]
    v = scene.meshes.vertices[np.unique(tri)]
    top = np.concatenate([r["top"] for r in scene.rails])
    dist, _ = cKDTree(top).query(v)
    assert dist.max() < 0.2  # rail triangles are the ~0.17 m tall profile around the head


def _lateral(axis: TrackAxis, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    _, v = cKDTree(axis.xyz[:, :2]).query(pts[:, :2])
    return np.einsum("ij,ij->i", pts[:, :2] - axis.xyz[v, :2], axis.normals()[v]), v


def test_contact_wire_height_stagger_and_sag(built):
    scene, p = built
    contact = [w for w in scene.wires if w.kind == "contact"]
    mess = [w for w in scene.wires if w.kind == "messenger"]
    assert contact and len(contact) == len(mess)
    for c, m in zip(contact, mess, strict=True):
        ax = scene.axes[c.axis]
        lat, v = _lateral(ax, c.points)
        assert c.points[:, 2] - ax.xyz[v, 2] == pytest.approx(
            np.full(len(v), p.contact_height), abs=0.03
        )
        assert abs(abs(lat[0]) - p.stagger) < 0.02 and abs(abs(lat[-1]) - p.stagger) < 0.02
        assert np.abs(lat).max() <= p.stagger + 0.45  # the wire stays over the pantograph
        gap = m.points[:, 2] - c.points[:, 2]
        assert gap[0] == pytest.approx(p.system_height, abs=1e-6)
        assert gap[-1] == pytest.approx(p.system_height, abs=1e-6)
    for span in scene.truth["spans"]:
        want = min(p.sag_60m * (span["length"] / 60) ** 2, p.system_height - 0.4)
        assert span["sag"] == pytest.approx(want)
    sags = []
    for c, m in zip(contact, mess, strict=True):
        gap = m.points[:, 2] - c.points[:, 2]
        sags.append(p.system_height - gap.min())
    spans = scene.truth["spans"]
    assert np.allclose(sorted(sags), sorted(s["sag"] for s in spans), atol=2e-3)


def test_stagger_alternates_on_straights(built):
    scene, p = built
    for i in range(len(scene.axes)):
        sup = [s for s in scene.truth["supports"] if s["axis"] == i]
        assert all(abs(abs(s["stagger"]) - p.stagger) < 1e-9 for s in sup)
        kap = np.gradient(np.unwrap(np.arctan2(*scene.axes[i].tangents().T[::-1])))
        straight = [s for s in sup if abs(kap[s["vertex"]]) < 1e-5]
        signs = [np.sign(s["stagger"]) for s in straight]
        assert len(set(signs)) == 2 or len(signs) < 2


def test_mast_spacing_and_clearance(built):
    scene, p = built
    masts = scene.truth["masts"]
    assert masts
    for i, ax in enumerate(scene.axes):
        s = np.sort([ax.s[q["vertex"]] for q in scene.truth["supports"] if q["axis"] == i])
        gaps = np.diff(s)
        assert gaps.size and gaps.max() <= 2 * 70 * 1.1 + 12
        assert np.median(gaps) <= p.mast_spacing * 1.1 + 6 and gaps.min() >= 20
    xy = np.array([m["xy"] for m in masts])
    for ax in scene.axes:
        d, _ = cKDTree(ax.xyz[:, :2]).query(xy)
        assert d.min() >= CLEARANCE - 1e-6


def test_instances_per_mast_and_pole(built):
    scene, _ = built
    m = scene.meshes
    mast_inst = set(np.unique(m.tri_instance[m.tri_code == 15]).tolist())
    assert 0 not in mast_inst
    assert mast_inst == {q["instance"] for q in scene.truth["masts"]}
    poles = {q["instance"] for q in scene.truth.get("poles", [])}
    assert not poles & mast_inst
    assert set(np.unique(m.tri_instance[np.isin(m.tri_code, [65, 66])]).tolist()) == poles
    cabinets = {q["instance"] for q in scene.truth.get("cabinets", [])}
    assert set(np.unique(m.tri_instance[m.tri_code == 67]).tolist()) == cabinets
    assert np.all(m.tri_instance[np.isin(m.tri_code, [0, 1, 2, 10, 14, 64, 68])] == 0)


def test_network_with_diverging_branch_keeps_masts_clear():
    x = np.arange(0.0, 400.0, 1.0)
    main = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    s = np.arange(0.0, 250.0, 1.0)
    r = 300.0
    branch = np.column_stack([100 + r * np.sin(s / r), r * (1 - np.cos(s / r)), 0 * s])
    rng = np.random.default_rng(3)
    params = SceneParams.draw(rng, **ON, mast_side="left", portal_prob=0.0)
    scene = build_scene([main, TrackAxis(branch)], params, rng)
    assert scene.truth["masts"] and len(scene.truth["spans"]) >= 4
    xy = np.array([m["xy"] for m in scene.truth["masts"]])
    for ax in scene.axes:
        assert cKDTree(ax.xyz[:, :2]).query(xy)[0].min() >= CLEARANCE - 1e-6
    assert {w.axis for w in scene.wires if w.kind == "contact"} == {0, 1}


def test_unelectrified_has_no_masts_or_railway_wires():
    scene, _ = corridor_scene(5, 2, electrified=False, hv_crossing=True)
    assert not scene.truth["masts"]
    assert not np.isin(scene.meshes.tri_code, [14, 15, 64]).any()
    assert {w.code for w in scene.wires} == {13}


def test_same_seed_same_scene_and_overrides():
    a, pa = corridor_scene(7, 2)
    b, pb = corridor_scene(7, 2)
    assert pa == pb
    assert np.array_equal(a.meshes.vertices, b.meshes.vertices)
    assert np.array_equal(a.meshes.tri_code, b.meshes.tri_code)
    assert SceneParams.draw(np.random.default_rng(0), contact_height=6.0).contact_height == 6.0
    with pytest.raises(TypeError):
        SceneParams.draw(np.random.default_rng(0), no_such_field=1)


NO_FURNITURE = dict(noise_barrier=False, overbridge=False, level_crossing=False, tunnel=False)


@pytest.mark.parametrize("seed,n", [(2, 1), (4, 3)])
def test_station_platform_beside_outer_track_at_edge_height(seed, n):
    from synthetic.furniture import PLATFORM_EDGE, PLATFORM_HEIGHT

    scene, _ = corridor_scene(seed, n, station=True, **NO_FURNITURE)
    plat = scene.truth["platform"]
    assert plat["v1"] - plat["v0"] >= 40
    m = scene.meshes
    sel = (m.tri_code == 1) & (m.tri_instance == 0) & (m.tri_material == 3)  # concrete
    v = m.vertices[np.unique(m.triangles[sel])]
    assert len(v)
    ax = scene.axes[plat["axis"]]
    lat, k = _lateral(ax, v)
    lat = plat["side"] * lat
    w = plat["width"]
    assert lat.min() == pytest.approx(PLATFORM_EDGE, abs=0.02)
    assert lat.max() == pytest.approx(PLATFORM_EDGE + w, abs=0.02)
    top = v[:, 2] - ax.xyz[k, 2] > 0
    assert v[top, 2] - ax.xyz[k[top], 2] == pytest.approx(np.full(top.sum(), PLATFORM_HEIGHT))
    allaxes = np.concatenate([a.xyz[:, :2] for a in scene.axes])
    assert cKDTree(allaxes).query(v[:, :2])[0].min() >= PLATFORM_EDGE - 0.02
    mid = (plat["v0"] + plat["v1"]) // 2
    for j, other in enumerate(scene.axes):  # an outer track: no other track on its side
        if j != plat["axis"]:
            d, _ = _lateral(ax, other.xyz[::20])
            assert (plat["side"] * d < 0).all() or cKDTree(other.xyz[:, :2]).query(ax.xyz[mid, :2])[
                0
            ] > 20


def test_forced_tunnel_over_tracks_with_wires_and_no_masts_inside():
    scene, p = corridor_scene(3, 2, tunnel=True, **ON)
    assert p.tunnel and scene.tunnel is not None
    tun, tr = scene.tunnel, scene.truth["tunnel"]
    assert 30 <= tr["length"] <= 81
    m = scene.meshes
    v = m.vertices[np.unique(m.triangles[m.tri_code == 1])]
    assert tun.contains(v[:, :2], 3.5).sum() > 8  # walls, roof and portal walls
    for ax in scene.axes:  # every track crossing the tunnel lies between its walls
        _, lat, _ = tun.local(ax.xyz[tun.contains(ax.xyz[:, :2]), :2])
        assert (lat > tun.lo + 3.5).all() and (lat < tun.hi - 3.5).all()
    masts = np.array([q["xy"] for q in scene.truth["masts"]])
    assert not tun.contains(masts, 1.0).any()
    assert any(s.get("ceiling") for s in scene.truth["supports"])
    for kind in ("contact", "messenger"):
        wires = [w for w in scene.wires if w.kind == kind]
        pts = np.concatenate([w.points for w in wires])
        inside = tun.contains(pts[:, :2], outer=False)
        assert inside.sum() > 0.5 * tr["length"]  # the line continues through the tunnel
        assert (pts[inside, 2] < tun.ceiling_z(pts[inside, :2])).all()


def test_tunnel_draw_leaves_other_draws_alone():
    a = SceneParams.draw(np.random.default_rng(0), tunnel_prob=0.0)
    b = SceneParams.draw(np.random.default_rng(0), tunnel_prob=1.0)
    assert not a.tunnel and b.tunnel
    assert {**vars(a), "tunnel": 0, "tunnel_prob": 0} == {**vars(b), "tunnel": 0, "tunnel_prob": 0}
    drawn = [SceneParams.draw(np.random.default_rng(s)).tunnel for s in range(400)]
    assert 0.08 < np.mean(drawn) < 0.22
