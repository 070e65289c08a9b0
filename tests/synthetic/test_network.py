"""Rail network topology and geometry, route continuity and the speed profile."""

import numpy as np
import pytest

from synthetic.network import MAX_TURN, build_network
from synthetic.route import Trajectory, draw_route, draw_speed_profile


@pytest.fixture(scope="module")
def net():
    return build_network(np.random.default_rng(5), 1500.0)


def test_switches_have_three_edges_and_geometric_moves(net):
    g = net.graph()
    for sw in net.switches:
        assert g.degree(sw) == 3
    # approaching SW1 along A, a train may go straight on A or take the crossover, not reverse
    a0 = next(e.id for e in net.edges.values() if e.u == "A_start")
    nxt = {net.edges[i].track for i, _ in net.continuations(a0, True)}
    assert nxt == {"A", "X"}
    # approaching SW2 along B from its start, the crossover would be a reversal
    b0 = next(e.id for e in net.edges.values() if e.u == "B_start")
    assert {net.edges[i].track for i, _ in net.continuations(b0, True)} == {"B"}


def test_parallel_tracks_at_drawn_distance(net):
    a, b = net.tracks["A"].xyz, net.tracks["B"].xyz
    gap = np.linalg.norm(a[:, :2] - b[:, :2], axis=1)
    np.testing.assert_allclose(gap, net.params["track_distance_m"], atol=0.05)


def test_crossover_slope_within_turnout_angle(net):
    x, a = net.tracks["X"].xyz, net.tracks["A"].xyz
    t = np.gradient(x[:, :2], axis=0)
    ta = np.gradient(a[net.params["crossover_s"] : net.params["crossover_s"] + len(x), :2], axis=0)
    cosang = (t * ta).sum(1) / np.linalg.norm(t, axis=1) / np.linalg.norm(ta, axis=1)
    assert np.degrees(np.arccos(np.clip(cosang, -1, 1))).max() < np.degrees(MAX_TURN)
    assert np.linalg.norm(x[0] - a[net.params["crossover_s"]]) < 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_route_is_smooth_through_switches(net, seed):
    route = draw_route(np.random.default_rng(seed), net, 1200.0)
    step = np.linalg.norm(np.diff(route.points[:, :2], axis=0), axis=1)
    assert step.min() > 0.5 and step.max() < 1.5
    h = np.unwrap(np.arctan2(route.tangent[:, 1], route.tangent[:, 0]))
    assert np.abs(np.diff(h)).max() < np.radians(3.0)  # no kinks, even at switches
    assert route.length >= 1200.0


@pytest.mark.parametrize("seed", range(6))
def test_speed_profile_limits(seed):
    sp = draw_speed_profile(np.random.default_rng(seed), 90.0)
    assert sp.v.min() >= 0 and sp.v.max() <= 160 / 3.6 + 1e-9
    acc = np.diff(sp.v) / np.diff(sp.t)
    assert np.abs(acc).max() <= 1.1 + 1e-9
    cruising = np.abs(acc) < 1e-9
    assert (sp.v[1:][cruising & (sp.v[1:] > 0)] >= 60 / 3.6 - 1e-9).all()  # line speeds
    assert np.all(np.diff(sp.s) >= 0)
    for t0, t1, s in sp.stops:
        assert sp.distance(t0) == pytest.approx(s) and sp.distance(t1) == pytest.approx(s)


def test_poses_are_rigid_and_follow_the_axis(net):
    sp = draw_speed_profile(np.random.default_rng(0), 20.0)
    route = draw_route(np.random.default_rng(0), net, 1200.0)
    traj = Trajectory(route, sp, height=3.8)
    poses = traj.poses(np.linspace(0, 20, 50))
    r = poses[:, :3, :3]
    np.testing.assert_allclose(np.einsum("nji,njk->nik", r, r), np.tile(np.eye(3), (50, 1, 1)),
                               atol=1e-9)  # fmt: skip
    np.testing.assert_allclose(np.linalg.det(r), 1.0, atol=1e-9)
    foot = poses[:, :3, 3] - 3.8 * r[:, :, 2]
    fine = np.arange(0, route.length, 0.05)
    dense = np.stack([np.interp(fine, route.arc, route.points[:, k]) for k in range(3)], 1)
    d = np.linalg.norm(foot[:, None] - dense[None], axis=2).min(1)
    assert d.max() < 0.05
