"""Pole landmarks: instance checks, range-dependent sigma, the classical detector, NetPoles."""

from __future__ import annotations

import numpy as np
import pytest

from railseg.errors import RailsegError
from railseg.localization.landmarks import (
    ClassicalPoles,
    LandmarkConfig,
    NetPoles,
    check_instances,
    make_detector,
    trunks,
)
from railseg.scans.labels import group_instances


def _column(x: float, y: float, h: float = 6.0, r: float = 0.12, n: int = 40) -> np.ndarray:
    rng = np.random.default_rng(0)
    a = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([x + r * np.cos(a), y + r * np.sin(a), np.linspace(-3.8, h - 3.8, n)])


def test_a_vertical_column_is_kept_with_its_foot_and_a_sigma_growing_with_range() -> None:
    pts = np.vstack([_column(10, 3), _column(40, -3)])
    inst = np.repeat([1, 2], 40)
    d = check_instances(pts, inst, LandmarkConfig())
    assert len(d) == 2
    assert np.allclose(d.foot_xy, [[10, 3], [40, -3]], atol=0.05)
    assert d.sigma[1] > d.sigma[0] and np.all(d.n_points == 40)
    assert np.allclose(d.height, 6.0, atol=0.01)


@pytest.mark.parametrize(
    "bad",
    [_column(10, 3, n=5),  # too few points
     _column(10, 3, h=1.0),  # too short
     _column(10, 3, r=1.5),  # too wide
     np.column_stack([np.linspace(10, 13, 40), np.full(40, 3.0), np.linspace(-3.8, 0, 40)])],
)  # fmt: skip
def test_unlikely_instances_are_rejected(bad: np.ndarray) -> None:
    assert len(check_instances(bad, np.ones(len(bad), np.int64), LandmarkConfig())) == 0


def test_far_instances_are_dropped() -> None:
    assert len(check_instances(_column(70, 3), np.ones(40, np.int64), LandmarkConfig())) == 0


def test_classical_detector_finds_poles_on_ground() -> None:
    rng = np.random.default_rng(1)
    g = np.column_stack([rng.uniform(3, 50, 3000), rng.uniform(-10, 10, 3000), np.full(3000, -3.8)])
    pts = np.vstack([g, _column(20, 4, n=80), _column(35, -5, n=80)])
    scan = np.column_stack([pts, np.full(len(pts), 0.5)]).astype(np.float32)
    d = ClassicalPoles().detect(scan)
    assert len(d) == 2
    assert np.allclose(np.sort(d.foot_xy[:, 0]), [20, 35], atol=0.2)
    assert len(ClassicalPoles().detect(np.zeros((0, 4), np.float32))) == 0


def test_the_trunk_of_a_mast_with_its_cantilever_arm_is_a_pole_at_the_trunk() -> None:
    """A network labels the arm as mast too: whole, the instance is too wide and tilted."""
    trunk = _column(20, 3)
    arm = np.column_stack([np.linspace(20.2, 22.5, 30), np.full(30, 3.0), np.full(30, 1.6)])
    pts = np.vstack([trunk, arm])
    inst = np.ones(len(pts), np.int64)
    cfg = LandmarkConfig()
    assert len(check_instances(pts, inst, cfg)) == 0
    kept = trunks(pts, inst, cfg.trunk_radius_m)
    out = arm[:, 0] - 20.0 > cfg.trunk_radius_m + 0.15  # beyond the radius, trunk mean jitter
    assert (kept[:40] == 1).all() and (kept[40:][out] == 0).all()
    d = check_instances(pts, kept, cfg)
    assert len(d) == 1 and np.allclose(d.foot_xy, [[20, 3]], atol=0.05)
    assert (trunks(pts, np.zeros(len(pts), np.int64), 0.5) == 0).all()


def test_net_pole_instances_join_neighbouring_cells() -> None:
    pts = np.vstack([_column(10, 3), _column(30, 3)])
    inst = group_instances(pts, np.ones(len(pts), bool), LandmarkConfig().cluster_cell_m)
    assert len(np.unique(inst)) == 2 and (inst > 0).all()


def test_net_detector_defaults_to_the_shipped_scan_model() -> None:
    det = NetPoles(None)
    assert det.segmenter.preset == "scan"
    with pytest.raises(RailsegError, match="classical or net"):
        make_detector("magic", None, LandmarkConfig())


def test_net_detector_segments_every_nth_scan() -> None:
    det = NetPoles(None, LandmarkConfig(net_every_scans=2))
    scan = np.vstack([_column(10, 3), _column(30, -3)]).astype(np.float32)
    scan = np.column_stack([scan, np.full(len(scan), 0.5, np.float32)])
    spent = []
    for _ in range(4):
        det.detect(scan)
        spent.append(det.segmenter.timings["onnx"])
    assert spent[0] > 0 and spent[1] == spent[0] and spent[2] > spent[1] == spent[0]
    assert spent[3] == spent[2]


def test_net_detector_refuses_a_missing_model(tmp_path) -> None:
    with pytest.raises(RailsegError, match="model file not found"):
        NetPoles(tmp_path / "scan.onnx")
