"""Odometry: sweep time, deskew, forward information and KISS-ICP on straight corridors."""

from __future__ import annotations

import numpy as np

from railseg.localization.odometry import (
    Odometry,
    OdometryConfig,
    above_ground,
    deskew,
    forward_information,
    se2,
    sweep_fraction,
    yaw_of,
)


def test_sweep_fraction_runs_clockwise_over_the_window() -> None:
    xy = np.array([[1.0, 1.0 * np.tan(np.radians(60))], [1.0, 0.0], [1.0, -np.tan(np.radians(60))]])
    assert np.allclose(
        sweep_fraction(xy, OdometryConfig(sweep_start_deg=60, sweep_deg=120)),
        [0.0, 0.5, 1.0],
        atol=1e-9,
    )


def test_deskew_moves_early_points_back_by_the_motion_left() -> None:
    cfg = OdometryConfig(sweep_start_deg=60, sweep_deg=120)
    p = np.array([[10.0, 10.0 * np.tan(np.radians(60)), 0.0], [10.0, 0.0, 0.0]])
    out = deskew(p, (3.0, 0.0, 0.0), cfg)
    assert np.allclose(out[0], p[0] - [3.0, 0, 0]) and np.allclose(out[1], p[1] - [1.5, 0, 0])
    assert np.array_equal(deskew(p, (3.0, 0.0, 0.0), OdometryConfig(deskew=False)), p)
    behind = deskew(np.array([[-10.0, 0.0, 0.0]]), (3.0, 0.0, 0.0), OdometryConfig())
    assert np.allclose(behind, [[-13.0, 0.0, 0.0]])  # a 360-degree frame starts behind


def test_forward_information_sees_walls_across_the_track() -> None:
    rng = np.random.default_rng(0)
    ground = np.column_stack([rng.uniform(0, 50, 2000), rng.uniform(-10, 10, 2000), np.zeros(2000)])
    wall = np.column_stack(
        [np.full(2000, 30.0), rng.uniform(-10, 10, 2000), rng.uniform(0, 5, 2000)]
    )
    assert forward_information(ground) < 0.01
    assert forward_information(np.vstack([ground, wall])) > 0.3


def _corridor(x0: float, rng: np.random.Generator, walls: bool) -> np.ndarray:
    n = 4000
    g = np.column_stack([rng.uniform(-60, 60, n), rng.uniform(-8, 8, n), np.full(n, -3.8)])
    rails = np.column_stack([rng.uniform(-60, 60, n), np.repeat([-0.75, 0.75], n // 2),
                             np.full(n, -3.6)])  # fmt: skip
    parts = [g, rails]
    if walls:
        for wx in np.arange(-300.0, 300.0, 20.0):
            yy, zz = rng.uniform(9, 15, 300), rng.uniform(-3.8, 2, 300)
            parts.append(np.column_stack([np.full(300, wx), yy, zz]))
    pts = np.vstack(parts)
    if walls:
        pts[len(g) + len(rails) :, 0] -= x0
    keep = (pts[:, 0] > 2) & (pts[:, 0] < 60)
    return pts[keep]


def test_open_corridor_is_degenerate_and_walls_are_not() -> None:
    rng = np.random.default_rng(2)
    for walls in (False, True):
        odo = Odometry(OdometryConfig())
        steps = [odo.step(_corridor(2.0 * k, rng, walls), se2(2.0, 0, 0)) for k in range(4)]
        assert steps[0].degenerate  # the first scan has no motion yet
        if walls:
            assert not any(s.degenerate for s in steps[1:])
            assert abs(steps[-1].dx - 2.0) < 0.3
        else:
            assert all(s.degenerate for s in steps[1:])


def test_se2_and_yaw() -> None:
    t = se2(1.0, 2.0, 0.3)
    assert np.isclose(yaw_of(t), 0.3) and np.allclose(t[:2, 3], [1, 2])


def _rings_and_posts(x0: float, rng: np.random.Generator) -> np.ndarray:
    """A spinning sensor at x0 over flat ground: the ground as rings about the sensor (what a
    real unit draws), and world-fixed posts in the sensor frame."""
    r = np.repeat(np.geomspace(4.0, 40.0, 24), 360)
    a = np.tile(np.radians(np.arange(360.0)), 24)
    ground = np.column_stack([r * np.cos(a), r * np.sin(a), np.full(len(r), -3.8)])
    posts = []
    for px, py in [(-30.0, 6.0), (-12.0, -7.0), (15.0, 5.5), (33.0, -6.5), (48.0, 7.0)]:
        z = rng.uniform(-3.8, 3.0, 150)
        ang = rng.uniform(0, 2 * np.pi, 150)
        posts.append(np.column_stack([px - x0 + 0.15 * np.cos(ang), py + 0.15 * np.sin(ang), z]))
    return np.vstack([ground, *posts])


def test_icp_leaving_a_stop_keeps_its_motion_without_the_ground_rings() -> None:
    truth = np.r_[np.zeros(5), np.linspace(0.02, 0.3, 25)]  # standing, then pulling away
    out = {}
    for clearance in (0.0, 0.4):
        rng = np.random.default_rng(3)
        odo = Odometry(OdometryConfig(ground_clearance_m=clearance))
        x, motion, total = 0.0, 0.0, 0.0
        for k, dx in enumerate(truth):
            x += dx
            step = odo.step(_rings_and_posts(x, rng), se2(motion, 0.0, 0.0))
            if k:
                motion = step.dx
                total += step.dx
        out[clearance] = total
    moved = truth[1:].sum()
    assert abs(out[0.4] - moved) < 0.1 * moved  # without the ground: the motion
    assert out[0.0] < 0.8 * moved  # with it, ICP matches the rings where the sensor stood


def test_above_ground_drops_the_ground_and_keeps_what_stands_on_it() -> None:
    rng = np.random.default_rng(1)
    g = np.column_stack([rng.uniform(-20, 20, 3000), rng.uniform(-20, 20, 3000),
                         rng.normal(-3.8, 0.02, 3000)])  # fmt: skip
    pole = np.column_stack([np.full(300, 5.0), np.full(300, 3.0), np.linspace(-3.8, 3.0, 300)])
    pts = np.vstack([g, pole])
    kept = above_ground(pts, OdometryConfig())
    assert len(kept) < 320 and (kept[:, 2] > -3.5).all() and (kept[:, 0] == 5.0).sum() >= 250
    assert len(above_ground(g, OdometryConfig())) == len(g)  # nothing above it: all kept
    assert above_ground(pts, OdometryConfig(ground_clearance_m=0)) is pts
