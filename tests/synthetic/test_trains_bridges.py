"""Parked trains (code 69, hiding the rails) and railway bridges (deck 17 over a lowered gap)."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from synthetic.alignment import draw_corridor
from synthetic.network import build_network
from synthetic.scene import SceneParams, build_scene
from synthetic.trains import TRAIN

QUIET = dict(electrified=False, overbridge=False, tunnel=False, level_crossing=False,
             station=False, turnouts=0, telegraph_line=False, n_lighting_poles=0)  # fmt: skip


def _scene(seed: int, **over):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=2)
    p = SceneParams.draw(rng, **{**QUIET, **over})
    return build_scene(cor.axes, p, rng, extent=(-120, -120, 120, 120))


def _down(scene, xy):
    o = np.column_stack([xy, np.full(len(xy), 80.0)])
    rays = np.hstack([o, np.tile([0, 0, -1.0], (len(o), 1))]).astype(np.float32)
    ans = scene.meshes.raycasting_scene().cast_rays(o3d.core.Tensor(rays))
    return scene.meshes.tri_code[ans["primitive_ids"].numpy()], 80.0 - ans["t_hit"].numpy()


def test_parked_train_hides_its_rails():
    sc = _scene(4, parked_trains=2, railway_bridge=False)
    trains = sc.truth["trains"]
    assert len(trains) == 2
    m = sc.meshes
    assert set(np.unique(m.tri_instance[m.tri_code == TRAIN])) == {t["instance"] for t in trains}
    for t in trains:
        ax = sc.axes[t["axis"]]
        s = np.linspace(t["s0"] + 3, t["s1"] - 3, 50)
        rails = [r["top"] for r in sc.rails if r["axis"] == t["axis"]]
        xy = np.concatenate([np.column_stack([np.interp(s, ax.s, r[:, k]) for k in range(2)])
                             for r in rails])  # fmt: skip
        code, z = _down(sc, xy)
        assert (code == TRAIN).mean() > 0.9  # seen from the air: the roof, not the rails
        zr = np.tile(np.interp(s, ax.s, ax.xyz[:, 2]), len(rails))
        assert np.median(z - zr) == pytest.approx(4.0, abs=0.4)  # roof 3.7-4.05 m up


def test_trains_keep_off_network_tracks_unless_named():
    net = build_network(np.random.default_rng(2), 1200.0)
    rng = np.random.default_rng(2)
    p = SceneParams.draw(rng, **{**QUIET, "parked_trains": 1, "railway_bridge": False})
    assert not build_scene(net.axes(), p, rng).truth["trains"]
    p = SceneParams.draw(rng, **{**QUIET, "parked_trains": 1, "railway_bridge": False,
                                 "train_tracks": ["C"]})  # fmt: skip
    got = build_scene(net.axes(), p, rng).truth["trains"]
    assert got and net.axes()[got[0]["axis"]].name == "C"


def test_railway_bridge_deck_over_a_lowered_gap():
    sc = _scene(6, railway_bridge=True, parked_trains=0)
    b = sc.truth["railway_bridge"]
    assert b and b["deck_top_z"] < b["rail_z"]
    c, d = np.asarray(b["centre_xy"]), np.asarray(b["dir"])
    lo, hi = b["deck_lateral"]
    ax = sc.axes[0]
    n = ax.normals()[b["vertex"]]
    # beside the deck, the gap is open down to the road or stream bed
    out = c + (hi + 6.0) * d * np.sign(d @ n) if d @ n else c
    code, z = _down(sc, out[None])
    assert z[0] == pytest.approx(b["bottom_z"], abs=0.35)
    assert sc.ground(out[None])[0] == pytest.approx(b["bottom_z"], abs=0.35)
    # the deck edge between the tracks' ballast and the parapet is bridge deck (17)
    edge = ax.xyz[b["vertex"], :2] + (hi - 0.15) * n
    code, z = _down(sc, edge[None])
    assert code[0] == 17 and z[0] > b["deck_top_z"] + 0.9


def test_randomise_railway_objects():
    from synthetic.track_objects import RANGES, draw_params

    rng = np.random.default_rng(0)
    got = [draw_params(rng, randomise=True) for _ in range(300)]
    for k, (lo, hi) in RANGES.items():
        v = np.array([float(g[k]) for g in got])
        assert v.min() >= lo and v.max() <= hi
        assert v.max() - v.min() >= 0.8 * (hi - lo)  # spans the range
    plain = [draw_params(rng) for _ in range(300)]
    assert max(g["turnouts"] for g in plain) <= 2 and max(g["parked_trains"] for g in plain) <= 1
    a = SceneParams.draw(np.random.default_rng(7), randomise=True)
    b = SceneParams.draw(np.random.default_rng(7), randomise=False)
    assert a.stagger == b.stagger  # the other fields do not move
