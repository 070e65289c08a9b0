"""Alignment geometry against the drawn design elements."""

from __future__ import annotations

import numpy as np
import pytest

from synthetic.alignment import CANT_MAX, GRADE_MAX, R_MAX, R_MIN, draw_alignment, draw_corridor


def _heading(xyz: np.ndarray) -> np.ndarray:
    d = np.diff(xyz[:, :2], axis=0)
    return np.unwrap(np.arctan2(d[:, 1], d[:, 0]))


@pytest.mark.parametrize("seed", range(6))
def test_curve_radius_matches_drawn_arcs(seed):
    al = draw_alignment(np.random.default_rng(seed), 1500.0, curve_prob=0.9)
    arcs = [e for e in al.elements if e["type"] == "arc" and e["s1"] - e["s0"] > 30]
    assert arcs, "a curve-heavy alignment of 1.5 km must contain an arc"
    h = _heading(al.xyz)
    s = np.arange(len(h)) * al.ds
    for e in arcs:
        m = (s > max(e["s0"], 0) + 2) & (s < min(e["s1"], s[-1]) - 2)
        if m.sum() < 20:
            continue
        radius = 1.0 / np.polyfit(s[m], h[m], 1)[0]
        assert R_MIN <= abs(e["radius"]) <= R_MAX
        assert radius == pytest.approx(e["radius"], rel=0.01)


@pytest.mark.parametrize("seed", range(4))
def test_grade_and_cant_limits(seed):
    al = draw_alignment(np.random.default_rng(seed), 2000.0)
    grade = np.diff(al.xyz[:, 2]) / np.linalg.norm(np.diff(al.xyz[:, :2], axis=0), axis=1)
    assert np.abs(grade).max() <= GRADE_MAX + 1e-6
    assert np.abs(np.diff(grade)).max() < 0.001  # vertical curves: no grade jumps
    assert np.abs(al.cant).max() <= CANT_MAX + 1e-9
    curved = np.abs(al.curvature) > 1 / 2000
    if curved.any():  # cant raises the outer rail: opposite sign to the curvature
        assert np.all(al.cant[curved] * al.curvature[curved] <= 0)
        assert np.all(np.abs(al.cant[curved]) > 0)
    assert np.all(al.cant[al.curvature == 0] == 0)


@pytest.mark.parametrize("seed", range(5))
def test_corridor_tracks_parallel_and_any_heading(seed):
    rng = np.random.default_rng(seed)
    heading = float(rng.uniform(-np.pi, np.pi))
    cor = draw_corridor(rng, 300.0, centre=(50.0, 60.0, 5.0), heading=heading)
    assert 1 <= len(cor.axes) <= 4
    mid = len(cor.axes[0].xyz) // 2
    t = cor.axes[0].tangents()[mid]
    assert np.arctan2(t[1], t[0]) == pytest.approx(heading, abs=0.02)
    for a, b in zip(cor.axes[:-1], cor.axes[1:], strict=True):
        d = np.linalg.norm(a.xyz[:, :2] - b.xyz[:, :2], axis=1)
        assert 4.0 - 1e-6 <= d.min() and d.max() <= 5.0 + 1e-6
        assert d.max() - d.min() < 1e-6  # parallel: constant spacing on the common normal
    centre = np.mean([a.xyz[mid] for a in cor.axes], axis=0)
    assert centre == pytest.approx([50.0, 60.0, 5.0], abs=1e-6)
