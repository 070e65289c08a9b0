"""Train-LiDAR ray caster on a tiny hand-made scene: geometry, labels, wires and distortion."""

import numpy as np
import pytest

from railseg.classes import semantic_kitti_split
from synthetic.lidar import LidarConfig, ray_directions
from synthetic.lidar_scene import LidarScene
from synthetic.wire import Wire

MAST_XY, MAST_HALF, MAST_H, WIRE_Z = np.array([30.0, 5.0]), 0.2, 8.0, 5.5


def _box(cx, cy, half, h, base):
    v = np.array([[cx + sx * half, cy + sy * half, z] for z in (0, h)
                  for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])  # fmt: skip
    f = [[0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7],
         [4, 5, 6], [4, 6, 7]]  # fmt: skip
    return v, np.array(f) + base


def _scene(cfg, wall_x=None):
    v = [np.array([[-10, -60, 0], [300, -60, 0], [300, 60, 0], [-10, 60, 0]], float)]
    f, code, inst = [np.array([[0, 1, 2], [0, 2, 3]])], [2, 2], [0, 0]
    bv, bf = _box(*MAST_XY, MAST_HALF, MAST_H, 4)
    v.append(bv), f.append(bf)
    code += [15] * 10
    inst += [7] * 10
    if wall_x is not None:
        n = sum(len(x) for x in v)
        v.append(np.array([[wall_x, -80, 0], [wall_x, 80, 0], [wall_x, 80, 40], [wall_x, -80, 40]]))
        f.append(np.array([[0, 1, 2], [0, 2, 3]]) + n)
        code += [6, 6]
        inst += [0, 0]
    wire = Wire(np.c_[np.linspace(-10, 300, 311), np.zeros(311), np.full(311, WIRE_Z)], 14, 0.012)
    return LidarScene(np.vstack(v), np.vstack(f), code, inst, [wire], cfg)


def _pose(x=0.0):
    p = np.eye(4)
    p[0, 3], p[2, 3] = x, 3.8
    return p


def _world(pts, pose):
    return pts[:, :3].astype(np.float64) @ pose[:3, :3].T + pose[:3, 3]


def test_ray_directions_cover_the_field_of_view():
    cfg = LidarConfig(channels=16, columns=90, hfov_deg=120, vfov_deg=(-25, 15))
    d = ray_directions(cfg)
    assert d.shape == (16 * 90, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    az, el = np.degrees(np.arctan2(d[:, 1], d[:, 0])), np.degrees(np.arcsin(d[:, 2]))
    assert az.max() == pytest.approx(60) and az.min() == pytest.approx(-60)
    assert el.max() == pytest.approx(15) and el.min() == pytest.approx(-25)


def test_points_lie_on_labelled_surfaces():
    cfg = LidarConfig(channels=64, columns=1024)
    rng, pose = np.random.default_rng(0), _pose()
    pts, lab = _scene(cfg).scan(pose, rng)
    sem, inst = semantic_kitti_split(lab)
    assert pts.dtype == np.float32 and pts.shape[1] == 4 and lab.dtype == np.uint32
    assert len(pts) == len(lab) > 0.3 * 64 * 1024
    w = _world(pts, pose)
    tol = 5 * cfg.range_noise_m
    ground = sem == 2
    assert np.abs(w[ground, 2]).max() < tol
    mast = sem == 15
    assert mast.sum() > 20 and set(inst[mast]) == {7}
    assert (np.abs(w[mast, :2] - MAST_XY).max(0) < MAST_HALF + tol).all()
    assert (w[mast, 2] > -tol).all() and (w[mast, 2] < MAST_H + tol).all()
    wire = sem == 14
    assert wire.sum() > 5
    rng_ = np.linalg.norm(pts[wire, :3], axis=1)
    off = np.hypot(w[wire, 1], w[wire, 2] - WIRE_Z)  # distance from the wire axis
    assert (off <= 0.006 + 0.5e-3 * cfg.divergence_mrad * rng_ + tol).all()
    assert ((pts[:, 3] >= 0) & (pts[:, 3] <= 1)).all()
    r = np.linalg.norm(pts[:, :3], axis=1)
    assert r.max() <= cfg.max_range_m + tol


def test_dropout_and_seed():
    sc = _scene(LidarConfig(channels=32, columns=256, dropout=0.3))
    a = sc.scan(_pose(), np.random.default_rng(1))
    b = sc.scan(_pose(), np.random.default_rng(1))
    np.testing.assert_array_equal(a[0], b[0])
    full = _scene(LidarConfig(channels=32, columns=256, dropout=0.0))
    n_full = len(full.scan(_pose(), np.random.default_rng(1))[0])
    assert 0.6 * n_full < len(a[0]) < 0.8 * n_full


def test_motion_distortion_skews_a_wall():
    cfg = LidarConfig(channels=8, columns=256, hfov_deg=60, vfov_deg=(-2, 2), range_noise_m=0.0,
                      noise_weak_m=0.0, dropout=0.0)  # fmt: skip
    sc, wall = _scene(cfg, wall_x=60.0), 60.0
    poses = np.stack([_pose(x) for x in np.linspace(0.0, 4.0, cfg.columns)])  # 40 m/s
    still, ls = sc.scan(poses[0], np.random.default_rng(0))
    moving, lm = sc.scan(poses, np.random.default_rng(0))
    still, moving = still[(ls & 0xFFFF) == 6], moving[(lm & 0xFFFF) == 6]
    assert np.abs(still[:, 0] - wall).max() < 1e-3
    # column order is left (+y) to right; later columns see the wall from closer
    left, right = moving[moving[:, 1] > 10], moving[moving[:, 1] < -10]
    assert left[:, 0].mean() - right[:, 0].mean() > 2.0
    assert moving[:, 0].min() >= wall - 4.0 - 1e-3
