"""Non-mast poles: signal and lamp posts placed as asked; platform lamps stand on the platform."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from synthetic.alignment import draw_corridor
from synthetic.scene import SceneParams, build_scene

QUIET = dict(electrified=True, electrified_fraction=1.0, overbridge=False, level_crossing=False,
             tunnel=False, noise_barrier=False)  # fmt: skip


def scene_of(seed: int, n_tracks: int, **over):
    rng = np.random.default_rng(seed)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=n_tracks)
    params = SceneParams.draw(rng, **{**QUIET, **over})
    return build_scene(cor.axes, params, rng, extent=(-120.0, -120.0, 120.0, 120.0))


def _kind(q: dict) -> str:
    return q.get("kind", "")


@pytest.mark.parametrize("seed,n", [(11, 1), (12, 2), (13, 3)])
def test_requested_signals_and_lamp_posts_are_placed(seed, n):
    scene = scene_of(seed, n, n_signals=5, lamp_posts=True, station=False)
    poles = scene.truth.get("poles", [])
    signals = [q for q in poles if "signal" in _kind(q) or _kind(q) == "speed_board"]
    lamps = [q for q in poles if _kind(q) == "lamp"]
    assert len(signals) == 5
    assert len(lamps) >= 2
    m = scene.meshes
    for q in signals + lamps:  # every recorded pole has triangles of its own instance
        assert (m.tri_instance == q["instance"]).sum() >= 12


@pytest.mark.parametrize("seed,n", [(2, 1), (4, 3), (21, 2)])
def test_platform_lamp_posts_stand_on_the_platform(seed, n):
    from synthetic.furniture import PLATFORM_HEIGHT

    scene = scene_of(seed, n, station=True, n_signals=0, lamp_posts=False)
    plat = scene.truth["platform"]
    ax = scene.axes[plat["axis"]]
    tree = cKDTree(ax.xyz[:, :2])
    on = []
    for q in scene.truth.get("poles", []):
        d, v = tree.query(q["xy"])
        lat = plat["side"] * float(np.dot(np.subtract(q["xy"], ax.xyz[v, :2]), ax.normals()[v]))
        if plat["v0"] <= v <= plat["v1"] and plat["edge"] < lat < plat["edge"] + plat["width"]:
            on.append((q, v))
    assert len(on) >= 3
    m = scene.meshes
    for q, v in on:
        surface = ax.xyz[v, 2] + PLATFORM_HEIGHT
        z = m.vertices[np.unique(m.triangles[m.tri_instance == q["instance"]]), 2]
        assert surface - 0.31 <= z.min() <= surface  # foot set 0.3 m into the platform
        assert 4.0 <= z.max() - surface <= 4.6 + 1e-6  # visible 4-4.6 m above the platform
