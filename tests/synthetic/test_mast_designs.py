"""Mast designs (synthetic.mast_designs): code 15, one instance per mast, see-through lattice,
truth per mast, the same bytes from the same seed, no change without a spec."""

from __future__ import annotations

import numpy as np
import pytest

from synthetic import mast_designs as md
from synthetic import mast_shapes as ms
from synthetic.alignment import draw_corridor
from synthetic.lidar import LidarConfig
from synthetic.lidar_scene import LidarScene
from synthetic.mesh import MeshBuilder
from synthetic.scene import SceneParams, build_scene

QUIET = {
    "electrified": True,
    "electrified_fraction": 1.0,
    "tunnel": False,
    "overbridge": False,
    "level_crossing": False,
    "station": False,
    "trees_per_ha": 0.0,
    "shrubs_per_ha": 0.0,
    "turnouts": 0,
}
CFG = LidarConfig(hfov_deg=360.0, columns=720, max_range_m=60.0, ego="none", dropout=0.0)


def scene_of(seed: int, n_tracks: int, spec, **over):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 260.0, centre=(0.0, 0.0, 3.0), n_tracks=n_tracks)
    params = SceneParams.draw(rng, **{**QUIET, **over})
    md.attach(params, spec)
    return build_scene(cor.axes, params, rng, extent=(-90.0, -90.0, 90.0, 90.0))


def _pose(scene, frac: float = 0.5) -> np.ndarray:
    ax = scene.axes[0]
    v = int(frac * (len(ax.xyz) - 1))
    t = ax.tangents()[v]
    p = np.eye(4)
    p[:2, 0], p[:2, 1] = t, [-t[1], t[0]]
    p[:3, 3] = [*ax.xyz[v, :2], ax.xyz[v, 2] + 3.8]
    return p


@pytest.fixture(scope="module", params=md.DESIGNS)
def one_design(request):
    spec = md.draw(7, designs=request.param)
    return request.param, scene_of(40 + md.DESIGNS.index(request.param), 2, spec)


def test_each_design_casts_as_code_15_with_one_instance_per_mast(one_design):
    design, scene = one_design
    masts, m = scene.truth["masts"], scene.meshes
    assert masts and {q["design"] for q in masts} == {design}
    assert scene.truth["mast_designs"]["counts"][design] == len(masts)
    inst = [q["instance"] for q in masts]
    legs = 2 if design in md.CROSS else 1  # a portal or head-span: both legs one instance
    assert all(inst.count(i) == legs for i in set(inst))
    for i in set(inst):
        assert set(np.unique(m.tri_code[m.tri_instance == i]).tolist()) == {15}
    assert set(np.unique(m.tri_instance[m.tri_code == 15]).tolist()) == set(inst)
    if design == "head_span":
        assert len(scene.truth["head_spans"]) == len(set(inst))
        assert {w.kind for w in scene.wires} >= {"head_span", "cross_span"}
        assert all(w.code == 13 for w in scene.wires if w.kind in ("head_span", "cross_span"))
    pts, lab = LidarScene.from_scene(scene, CFG).scan(_pose(scene), np.random.default_rng(0))
    hit = lab[(lab & 0xFFFF) == 15] >> 16
    assert len(hit) > 50 and set(np.unique(hit).tolist()) <= set(inst)


def test_heights_and_offsets_from_practice(one_design):
    design, scene = one_design
    for q in scene.truth["masts"]:
        ax = scene.axes[q["axis"]]
        above = q["top"] - ax.xyz[q["vertex"], 2]
        assert (10.0 <= above <= 16.0) if design == "head_span" else (6.5 <= above <= 10.0)
    if design in md.SIDE:
        d = scene.truth["masts"][0]["dims"]
        width = d.get("foot", d.get("width"))
        assert 0.15 <= width <= 0.7


def test_lattice_is_see_through():
    """A lattice mast lets most rays through to a wall behind it; a solid one of the same
    width does not."""
    cfg = LidarConfig(hfov_deg=10.0, columns=400, channels=64, ego="none", dropout=0.0)
    counts = {}
    for design, dims in (
        ("lattice", {"foot": 0.6, "top": 0.6, "angle": 0.06, "panel": 0.8}),
        ("concrete", {"foot": 0.6, "top": 0.6}),
    ):
        b = MeshBuilder()
        ms.build(b, design, [15.0, 0.0], [0.0, 1.0], -0.3, 8.0, 5, dims)
        wall = np.array([[20, -10, -1], [20, 10, -1], [20, 10, 15], [20, -10, 15]], float)
        b.add(wall, np.array([[0, 1, 2], [0, 2, 3]]), 6)
        m = b.build()
        sc = LidarScene(m.vertices, m.triangles, m.tri_code, m.tri_instance, [], cfg)
        pose = np.eye(4)
        pose[2, 3] = 3.0
        pts, lab = sc.scan(pose, np.random.default_rng(0))
        code = lab & 0xFFFF
        shadow = (np.abs(pts[:, 1] * 20 / np.maximum(pts[:, 0], 1e-3)) < 0.2) & (code == 6)
        counts[design] = (int((code == 15).sum()), int(shadow.sum()))
    assert counts["lattice"][0] < 0.6 * counts["concrete"][0]
    assert counts["lattice"][1] > 30 and counts["concrete"][1] < 0.2 * counts["lattice"][1]


def test_randomised_mix_same_seed_same_bytes():
    a = scene_of(5, 2, md.draw(11, randomise=True))
    b = scene_of(5, 2, md.draw(11, randomise=True))
    assert a.truth["mast_designs"] == b.truth["mast_designs"]
    for f in ("vertices", "triangles", "tri_code", "tri_instance", "tri_material"):
        assert getattr(a.meshes, f).tobytes() == getattr(b.meshes, f).tobytes()
    assert [w.points.tobytes() for w in a.wires] == [w.points.tobytes() for w in b.wires]
    assert sum(a.truth["mast_designs"]["counts"].values()) == len(a.truth["masts"])


def test_no_spec_no_change():
    """Without randomise or designs there is no spec, and the truth keeps its keys."""
    assert md.draw(3) is None
    plain = scene_of(6, 1, None)
    again = scene_of(6, 1, md.draw(6))
    assert plain.meshes.vertices.tobytes() == again.meshes.vertices.tobytes()
    assert "design" not in plain.truth["masts"][0] and "mast_designs" not in plain.truth
    assert set(plain.truth["params"]) == {f for f in SceneParams.__dataclass_fields__}


def test_parse_checks_names():
    assert md.parse("h_beam, lattice,h_beam") == ("h_beam", "lattice")
    with pytest.raises(ValueError, match="mast designs"):
        md.parse("wooden")


def test_als_tiles_draw_each_masts_design_where_asked():
    """``make_tile(..., mast_designs=...)``: every side mast of the tile has a design from the
    list, at the positions the tile has without it; without it the tile keeps one mast type."""
    from synthetic.tiles import make_tile

    small = dict(size=60.0, density=6.0, n_tracks=1, scene_overrides=QUIET)
    _, plain, _ = make_tile(21, 0, **small)
    _, mixed, meta = make_tile(21, 0, **small, mast_designs="concrete")
    masts = mixed.truth["masts"]
    assert masts and {m["design"] for m in masts} == {"concrete"}
    assert all("design" not in m for m in plain.truth["masts"])
    assert [m["xy"] for m in masts] == [m["xy"] for m in plain.truth["masts"]]
    assert meta["scene"]["mast_designs"]["counts"]["concrete"] == len(masts)
