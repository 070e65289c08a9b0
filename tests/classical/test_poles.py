"""Pole detector on a hand-made sensor-frame scan: ground, poles, a tree and a wall."""

from __future__ import annotations

import numpy as np

from railseg.classes import MAST
from railseg.classical.poles import detect_poles, read_scan

POLES = [(12.0, 4.0, 7.5), (30.0, -4.5, 8.0), (45.0, 6.0, 4.0)]  # x, y, height


def _scan(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    parts, truth = [], []
    g = np.column_stack([rng.uniform(0, 60, 20000), rng.uniform(-20, 20, 20000)])
    parts.append(np.column_stack([g, -3.8 + 0.02 * rng.standard_normal(len(g))]))
    truth.append(np.zeros(len(g), int))
    for k, (x, y, h) in enumerate(POLES, start=1):
        a, z = rng.uniform(0, 2 * np.pi, 300), rng.uniform(0, h, 300)
        parts.append(np.column_stack([x + 0.15 * np.cos(a), y + 0.15 * np.sin(a), z - 3.8]))
        truth.append(np.full(300, k))
    trunk = np.column_stack([20 + 0.1 * rng.standard_normal(150), -8 + 0.1 * rng.standard_normal(
        150), rng.uniform(-3.8, 0.0, 150)])  # fmt: skip
    crown = rng.normal([20, -8, 1.5], [1.5, 1.5, 1.0], (800, 3))
    wall = np.column_stack(
        [rng.uniform(5, 50, 3000), np.full(3000, 10.0), rng.uniform(-3.8, -1, 3000)]
    )
    parts += [trunk, crown, wall]
    truth += [np.full(len(trunk), -1), np.full(len(crown), -1), np.zeros(len(wall), int)]
    xyz = np.concatenate(parts)
    pts = np.column_stack([xyz, rng.uniform(0, 1, len(xyz))]).astype(np.float32)
    return pts, np.concatenate(truth)


def test_poles_found_tree_and_wall_rejected():
    pts, truth = _scan()
    r = detect_poles(pts)
    assert len(r.xy) == len(POLES)
    for x, y, h in POLES:
        j = np.argmin(np.hypot(r.xy[:, 0] - x, r.xy[:, 1] - y))
        assert np.hypot(r.xy[j, 0] - x, r.xy[j, 1] - y) < 0.3
        assert abs(r.height[j] - h) < 0.5
    assert list(r.is_mast[np.argsort(r.xy[:, 0])]) == [True, True, False]
    assert (r.labels[truth > 0] == MAST).mean() > 0.9
    assert not (r.labels[truth <= 0] == MAST).any()
    assert r.confidence.dtype == np.float32 and (r.confidence[r.instance > 0] > 0).all()


def test_read_scan_and_empty(tmp_path):
    pts, _ = _scan(1)
    pts.tofile(tmp_path / "000000.bin")
    assert np.array_equal(read_scan(tmp_path / "000000.bin"), pts)
    r = detect_poles(pts[:3])
    assert len(r.xy) == 0 and r.labels.shape == (3,)
