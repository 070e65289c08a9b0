"""Turnouts: standard geometry, detection in corridors and networks, blades, nose, check rails."""

from __future__ import annotations

import numpy as np
import open3d as o3d
import pytest

from synthetic import turnout
from synthetic.alignment import draw_corridor
from synthetic.network import build_network
from synthetic.scene import SceneParams, build_scene


def test_offset_is_an_arc_then_the_crossing_angle():
    r, n = 300.0, 9.0
    a = np.arctan(1 / n)
    u1 = r * np.sin(a)
    assert turnout.offset(u1, r, n) == pytest.approx(r * (1 - np.cos(a)))
    assert turnout.offset(1.0, r, n) == pytest.approx(1 / (2 * r), rel=1e-3)
    slope = (turnout.offset(u1 + 11, r, n) - turnout.offset(u1 + 1, r, n)) / 10
    assert slope == pytest.approx(1 / n)
    ln = turnout.crossover_length(4.5, r, n)
    assert turnout.crossover(ln, 4.5, r, n) == pytest.approx(4.5)
    assert turnout.crossover(ln / 2, 4.5, r, n) == pytest.approx(2.25)


def test_network_turnouts_found_at_the_drawn_radius():
    net = build_network(np.random.default_rng(5), 1500.0)
    found = turnout.describe(net.axes(), 1.435)
    names = [(net.axes()[t["main"]].name, net.axes()[t["div"]].name) for t in found]
    assert sorted(names) == [("A", "X"), ("B", "C"), ("B", "X")]
    branch = next(t for t, nm in zip(found, names, strict=True) if nm == ("B", "C"))
    assert branch["radius_m"] == pytest.approx(net.params["turnout_radius_m"], rel=0.1)
    for t in found:
        assert 6.0 < t["ratio"] < 20.0 and 150 < t["radius_m"] < 1400
        assert t["u_blade"] < t["u_throat"] < t["u_tp"] < t["u_nose"] < t["u_split"]


FLAT = dict(curve_prob=0.0, max_grade=0.0)
QUIET = dict(turnouts=2, electrified=False, parked_trains=0, railway_bridge=False,
             n_lighting_poles=0, overbridge=False, tunnel=False, level_crossing=False,
             station=False, telegraph_line=False)  # fmt: skip


@pytest.fixture(scope="module")
def scene():
    rng = np.random.default_rng(3)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=2, **FLAT)
    p = SceneParams.draw(rng, **QUIET)
    return build_scene(cor.axes, p, rng, extent=(-120, -120, 120, 120)), p


def _hits(scene, t, u, lat):
    """LAS code and height of vertical rays at (u past the toe, lateral to the diverging side)."""
    ax = scene.axes[t["main"]]
    tg = ax.tangents()[t["v"]] * t["dirn"]
    n = np.array([-tg[1], tg[0]]) * t["dirn"] * t["side"]
    xy = np.asarray(t["toe_xy"]) + np.outer(u, tg) + np.outer(lat, n)
    o = np.column_stack([xy, np.full(len(xy), 50.0)])
    rays = np.hstack([o, np.tile([0, 0, -1.0], (len(o), 1))]).astype(np.float32)
    m = scene.meshes
    ans = scene.meshes.raycasting_scene().cast_rays(o3d.core.Tensor(rays))
    th, pid = ans["t_hit"].numpy(), ans["primitive_ids"].numpy()
    return m.tri_code[pid], 50.0 - th, ax.xyz[t["v"], 2]


def test_turnout_parts_where_the_geometry_puts_them(scene):
    sc, p = scene
    assert sc.truth["turnouts"]
    g, w = p.gauge, p.rail_head_width
    for t in sc.truth["turnouts"]:
        u0 = 0.5 * (t["u_nose"] + t["u_split"])
        h = float(np.interp(u0, *turnout.profile(sc.axes[t["main"]], sc.axes[t["div"]], t)[:2]))
        # nose (V) centre, flangeway beside it, check rail opposite, blade beside its stock rail
        code, z, zr = _hits(sc, t, [u0, u0, t["u_nose"], 1.5 * t["u_blade"], t["u_nose"]],
                            [h / 2, g / 2 - turnout.FLANGEWAY / 2,
                             -(g / 2 - turnout.CHECK_FLANGEWAY - 0.025), g / 2 + w / 2,
                             -(g / 2 + w / 2)])  # fmt: skip
        assert code[0] == 10 and code[2] == 10 and code[3] == 10 and code[4] == 10
        assert z[1] - zr < -0.1  # the flangeway is open down to the rail feet
        assert z[2] - z[4] == pytest.approx(0.02, abs=0.005)  # check rail 20 mm up
        assert abs(z[0] - zr) < 0.05


def test_turnout_hardware_is_ignore_and_json_has_positions(scene):
    sc, _ = scene
    m = sc.meshes
    assert (m.tri_code == 0).any()  # point machine, rods
    for t in sc.truth["turnouts"]:
        assert len(t["toe_xy"]) == 2 and len(t["frog_xy"]) == 2
        d = np.hypot(*np.subtract(t["frog_xy"], t["toe_xy"]))
        assert d == pytest.approx(t["u_tp"], rel=0.02)


def test_same_seed_same_turnout_mesh(scene):
    sc, _ = scene
    rng = np.random.default_rng(3)
    cor = draw_corridor(rng, 400.0, centre=(0.0, 0.0, 3.0), n_tracks=2, **FLAT)
    p = SceneParams.draw(rng, **QUIET)
    again = build_scene(cor.axes, p, rng, extent=(-120, -120, 120, 120))
    assert np.array_equal(again.meshes.vertices, sc.meshes.vertices)
    assert again.truth["turnouts"] == sc.truth["turnouts"]
