"""The intensity feature: scale-free under ``intensity="median"`` (the ``als`` preset), the old
"raw" reading for models exported before the field, and the intensity augmentations."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from netmodels import TINY, cloud

from railseg.net.augment import Augment, augment
from railseg.net.config import PRESETS, NetConfig
from railseg.net.inputs import FEATURES, point_features
from railseg.net.sources import Cloud

COL = FEATURES.index("intensity")


def counts(n: int, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).integers(500, 20000, n).astype(np.uint16)


@settings(max_examples=25, deadline=None)
@given(gain=st.floats(0.2, 3.0))
def test_median_feature_does_not_depend_on_the_intensity_scale(gain: float) -> None:
    xyz = cloud(400)
    i = counts(400)
    scaled = np.round(i.astype(np.float64) * gain).astype(np.uint16)
    a = point_features(xyz, i, intensity_norm="median")[:, COL]
    b = point_features(xyz, scaled, intensity_norm="median")[:, COL]
    # the rounding of the scaled counts to integers is the only difference
    assert np.abs(a - b).max() < 2e-3 / min(gain, 1.0)
    assert np.median(a) == pytest.approx(0.5, abs=0.01)


def test_raw_feature_keeps_the_counts_and_other_columns_are_the_same() -> None:
    xyz, i = cloud(300), counts(300, 1)
    raw = point_features(xyz, i)
    med = point_features(xyz, i, intensity_norm="median")
    assert np.allclose(raw[:, COL], i / 65535.0)
    rest = [k for k in range(len(FEATURES)) if k != COL]
    assert np.array_equal(raw[:, rest], med[:, rest])


@pytest.mark.parametrize("values", [None, np.zeros(200, np.uint16)])
def test_median_feature_of_missing_or_zero_intensity_is_zero(values) -> None:
    f = point_features(cloud(200), values, intensity_norm="median")
    assert (f[:, COL] == 0).all()


def test_non_finite_float_intensities_give_finite_features() -> None:
    v = np.full(200, 0.3, np.float32)
    v[:5] = [np.nan, np.inf, -np.inf, -1.0, 5.0]
    for norm in ("raw", "median"):
        f = point_features(cloud(200), v, intensity_norm=norm)[:, COL]
        assert np.isfinite(f).all() and f.min() >= 0 and f.max() <= 2


def test_unknown_norm_is_refused() -> None:
    with pytest.raises(ValueError, match="intensity_norm"):
        point_features(cloud(50), counts(50), intensity_norm="log")


def test_presets_and_models_exported_before_the_field() -> None:
    assert PRESETS["als"].intensity == "median" and PRESETS["scan"].intensity == "raw"
    old = json.loads(TINY.model_dump_json())
    old.pop("intensity")
    assert NetConfig.model_validate_json(json.dumps(old)).intensity == "raw"
    with pytest.raises(ValueError):
        NetConfig(intensity="log")


def _cloud(n: int = 500) -> Cloud:
    xyz = cloud(n)
    inten = np.random.default_rng(4).uniform(0.05, 0.4, n).astype(np.float32)
    return Cloud("c", xyz, inten, None, None, np.zeros(n, np.uint8), np.ones(n, np.float32))


def test_intensity_gamma_and_drop_are_seeded() -> None:
    aug = Augment(crop="none", rotate_deg=0, flip=False, scale_min=1, scale_max=1, jitter=0,
                  dropout=0, density_min=1, intensity_gain=0, intensity_gamma=0.5,
                  intensity_drop=0.5, max_points=0)  # fmt: skip
    c = _cloud()
    runs = [augment(c, np.random.default_rng(s), aug)[0].intensity for s in range(12)]
    again = [augment(c, np.random.default_rng(s), aug)[0].intensity for s in range(12)]
    assert all(np.array_equal(a, b) for a, b in zip(runs, again, strict=True))
    dropped = [r for r in runs if not r.any()]
    kept = [r for r in runs if r.any()]
    assert dropped and kept  # both happen over 12 seeds at p = 0.5
    # a power keeps the order of the intensities but changes their contrast
    order = np.argsort(c.intensity, kind="stable")
    for r in kept:
        assert (np.diff(r[order]) >= 0).all()
    assert any(not np.allclose(r, c.intensity) for r in kept)


def test_intensity_noise_is_per_point_seeded_and_spread_up_to_its_bound() -> None:
    """Each point's intensity times exp(N(0, sigma)), sigma drawn in 0..intensity_noise per
    crop: the order of the intensities changes, their logs spread by at most about sigma."""
    aug = Augment(crop="none", rotate_deg=0, flip=False, scale_min=1, scale_max=1, jitter=0,
                  dropout=0, density_min=1, intensity_gain=0, intensity_noise=0.5,
                  max_points=0)  # fmt: skip
    c = _cloud(4000)
    runs = [augment(c, np.random.default_rng(s), aug)[0].intensity for s in range(6)]
    again = [augment(c, np.random.default_rng(s), aug)[0].intensity for s in range(6)]
    assert all(np.array_equal(a, b) for a, b in zip(runs, again, strict=True))
    spread = [float(np.std(np.log(r / c.intensity))) for r in runs]
    assert all(0.0 <= s < 0.5 * 1.1 for s in spread) and max(spread) > 0.05
    order = np.argsort(c.intensity, kind="stable")
    assert any((np.diff(r[order]) < 0).any() for r in runs)  # brightness no longer ranks
    off = augment(c, np.random.default_rng(0), replace(aug, intensity_noise=0.0))[0]
    assert np.array_equal(off.intensity, c.intensity)


def test_median_model_gives_the_same_labels_at_any_intensity_scale(tmp_path) -> None:
    from railseg.net.export import export_onnx
    from railseg.net.model import build_model, model_tables
    from railseg.net.runtime import OnnxSegmenter

    cfg = TINY.model_copy(update={"intensity": "median"})
    x = cloud(300, seed=2)
    path = tmp_path / "tiny_median.onnx"
    feats = point_features(x, counts(300), intensity_norm="median")
    export_onnx(build_model(cfg).eval(), path, {"feats": feats, **model_tables(cfg, x)})
    seg = OnnxSegmenter(path, threads=1)
    assert seg.cfg.intensity == "median"
    xyz, i = cloud(700, seed=5), counts(700, 5)
    a = seg.predict(xyz, i)[1]
    b = seg.predict(xyz, (i // 2).astype(np.uint16))[1]
    assert np.abs(a - b).max() < 1e-3


def test_local_feature_reads_contrast_with_the_points_own_cell() -> None:
    from railseg.net.readings import LOCAL_CELL
    from railseg.net.segments import Segments

    rng = np.random.default_rng(3)
    bed = np.column_stack([rng.uniform(0, LOCAL_CELL, (400, 2)), np.zeros(400)])
    road = bed + [3 * LOCAL_CELL, 0, 0]  # a bright surface in a cell of its own
    rail = np.column_stack([rng.uniform(0, LOCAL_CELL, 20), np.full(20, 1.0), np.full(20, 0.2)])
    xyz = np.concatenate([bed, road, rail]).astype(np.float32)
    i = np.concatenate([np.full(400, 8000), np.full(400, 24000), np.full(20, 24000)])
    f = point_features(xyz, i.astype(np.uint16), intensity_norm="local")[:, COL]
    assert np.allclose(f[400:800], 0.5) and (f[800:] > 1.4).all()  # as bright, other contrast
    scaled = point_features(xyz, (i // 2).astype(np.uint16), intensity_norm="local")[:, COL]
    assert np.allclose(f, scaled, atol=1e-3)
    # packed blocks: every run gets the features it gets alone
    seg = Segments.of_sizes(np.array([400, 420]))
    packed = point_features(xyz, i.astype(np.uint16), intensity_norm="local", segments=seg)
    alone = [point_features(xyz[s], i[s].astype(np.uint16), intensity_norm="local")
             for s in (slice(0, 400), slice(400, None))]  # fmt: skip
    assert np.array_equal(packed[:, COL], np.concatenate(alone)[:, COL])
