"""The levelled scan frame (``NetConfig.frame = "level"``): heights above the track bed ahead,
so one scan model reads a unit mounted at any height and pitch alike."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from netmodels import TINY

from railseg.features import above_plane, ground_plane
from railseg.net.augment import Augment, augment
from railseg.net.inputs import model_frame
from railseg.net.sources import Cloud


def corridor(seed: int = 0, n: int = 6000) -> np.ndarray:
    """A level track bed ahead of a sensor at the origin (bed at z = 0), with a platform, a
    wall and masts standing on it: (N, 3) float64."""
    rng = np.random.default_rng(seed)
    xy = np.column_stack([rng.uniform(-40, 60, n), rng.uniform(-20, 20, n)])
    z = rng.normal(0.0, 0.02, n)
    z[(xy[:, 1] > 2.5) & (xy[:, 1] < 6)] += 0.9  # a platform beside the track
    z[xy[:, 1] < -9] += rng.uniform(0, 4, (xy[:, 1] < -9).sum())  # a cutting wall
    mast = rng.random(n) < 0.05
    xy[mast] = np.column_stack([np.round(xy[mast, 0] / 10) * 10, np.full(mast.sum(), -3.0)])
    z[mast] = rng.uniform(0, 8, mast.sum())
    return np.column_stack([xy, z])


def mounted(xyz: np.ndarray, height: float, pitch_deg: float) -> np.ndarray:
    """The points as a unit ``height`` m above the bed, pitched by ``pitch_deg`` (nose down
    for negative), writes them in its own frame."""
    p = np.radians(pitch_deg)
    c, s = np.cos(p), np.sin(p)
    out = xyz - [0.0, 0.0, height]
    # the sensor's x axis points pitch_deg above the horizon: world -> sensor is R(-pitch)
    x, z = out[:, 0] * c + out[:, 2] * s, -out[:, 0] * s + out[:, 2] * c
    return np.column_stack([x, out[:, 1], z])


@settings(max_examples=25, deadline=None)
@given(st.floats(1.5, 4.0), st.floats(-10.0, 5.0), st.integers(0, 2**16))
def test_the_bed_plane_gives_the_mounting_height_and_pitch(height, pitch, seed) -> None:
    # 7.5 points/m², still sparser than a 64-beam scan ahead; at 1.5 (n=6000) about one draw
    # in 300 left under 3 points a cell on the bed and the fit took the platform for a roll
    xyz = mounted(corridor(seed, n=30000), height, pitch)
    a, b, _ = ground_plane(xyz)
    assert a == pytest.approx(-height / np.cos(np.radians(pitch)), abs=0.1)
    assert np.degrees(np.arctan(-b)) == pytest.approx(pitch, abs=0.5)


def test_a_levelled_scan_is_the_same_from_any_mounting() -> None:
    bed = corridor(3)
    low, high = (model_frame(mounted(bed, h, p), "scan", "level") for h, p in ((1.5, -8), (4, 3)))
    far = np.hypot(bed[:, 0], bed[:, 1]) < 40
    # heights above the bed agree to a few centimetres over the first 40 m
    assert np.abs(low[far, 2] - high[far, 2]).max() < 0.2
    assert np.median(np.abs(low[far, 2] - bed[far, 2])) < 0.05


def test_the_sensor_frame_and_als_models_read_the_points_as_given() -> None:
    xyz = mounted(corridor(1), 3.0, -5.0)
    assert model_frame(xyz, "scan", "sensor") is xyz
    assert model_frame(xyz, "als", "level") is xyz
    with pytest.raises(ValueError, match="frame must be one of"):
        model_frame(xyz, "scan", "tilted")


def test_few_points_ahead_fall_back_to_a_flat_plane() -> None:
    assert (ground_plane(np.zeros((0, 3))) == 0).all()
    behind = np.column_stack([-np.arange(1.0, 30.0), np.zeros(29), np.full(29, -2.0)])
    assert ground_plane(behind) == pytest.approx([-2.0, 0.0, 0.0])
    assert above_plane(behind, ground_plane(behind))[:, 2] == pytest.approx(0.0)


def test_a_level_model_gives_the_same_scores_from_any_mounting_height(tmp_path) -> None:
    from railseg.net.export import export_onnx
    from railseg.net.inputs import point_features
    from railseg.net.model import build_model, model_tables
    from railseg.net.runtime import OnnxSegmenter

    cfg = TINY.model_copy(update={"preset": "scan", "frame": "level", "block_m": 400.0})
    x = model_frame(mounted(corridor(2, 800), 3.0, 0.0), "scan", "level").astype(np.float32)
    path = tmp_path / "tiny_level.onnx"
    export_onnx(build_model(cfg).eval(), path, {"feats": point_features(x), **model_tables(cfg, x)})
    seg = OnnxSegmenter(path, threads=1, preset="scan")
    assert seg.cfg.frame == "level"
    bed = corridor(4, 3000)
    a = seg.predict(mounted(bed, 2.0, 0.0))[1]
    b = seg.predict(mounted(bed, 3.7, 0.0))[1]
    assert np.abs(a - b).max() < 1e-3


def test_the_window_and_range_augmentations_keep_their_points_consistent() -> None:
    xyz = mounted(corridor(5), 3.0, 0.0).astype(np.float32)
    n = len(xyz)
    ones = np.ones(n, np.float32)
    cloud = Cloud("s", xyz, 0.3 * ones, None, None, np.zeros(n, np.uint8), ones)
    aug = Augment(
        crop="range",
        crop_min=80,
        crop_max=80,
        rotate_deg=0,
        flip=False,
        scale_min=1,
        scale_max=1,
        jitter=0,
        dropout=0,
        density_min=1,
        intensity_gain=0,
        intensity_range=2.0,
        window=1.0,
        window_min_deg=70,
    )
    widths, falls = [], 0
    for seed in range(8):
        out, idx = augment(cloud, np.random.default_rng(seed), aug)
        assert np.allclose(out.xyz, xyz[idx])  # the index names every kept point
        az = np.degrees(np.abs(np.arctan2(out.xyz[:, 1], out.xyz[:, 0])))
        widths.append(2 * az.max())
        r = np.hypot(out.xyz[:, 0], out.xyz[:, 1])
        falls += (
            int(np.corrcoef(r, out.intensity)[0, 1] < -0.5) if out.intensity.std() > 1e-4 else 0
        )
    assert min(widths) < 300 and all(w >= 69 for w in widths)
    assert falls >= 1  # raw echo strength falls with range in some crops
