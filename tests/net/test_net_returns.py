"""The return-number features: read by models exported before ``NetConfig.returns``, never by a
model with ``returns="ignore"``, whose labels then do not depend on how a survey numbers its
returns (every point 1 of 1, first and last only, or every echo)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from netmodels import TINY, cloud

from railseg.net.batches import make_sample
from railseg.net.config import PRESETS, NetConfig
from railseg.net.inputs import FEATURES, point_features
from railseg.net.sources import Cloud

COLS = [FEATURES.index("return_number"), FEATURES.index("number_of_returns")]


def numbering(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    number = rng.integers(1, 4, n).astype(np.uint8)
    return (rng.integers(0, 3, n) % number + 1).astype(np.uint8), number


def test_ignore_zeros_the_return_columns_and_keeps_the_others() -> None:
    xyz = cloud(300)
    rn, nr = numbering(300)
    read = point_features(xyz, None, rn, nr)
    ignored = point_features(xyz, None, rn, nr, returns="ignore")
    assert read[:, COLS].any() and not ignored[:, COLS].any()
    rest = [k for k in range(len(FEATURES)) if k not in COLS]
    assert np.array_equal(read[:, rest], ignored[:, rest])


def test_unknown_use_is_refused_and_old_models_read_the_returns() -> None:
    with pytest.raises(ValueError, match="returns"):
        point_features(cloud(50), None, *numbering(50), returns="sometimes")
    with pytest.raises(ValueError):
        NetConfig(returns="sometimes")
    assert PRESETS["als"].returns == "read" and PRESETS["scan"].returns == "read"
    old = json.loads(TINY.model_dump_json())
    old.pop("returns")
    assert NetConfig.model_validate_json(json.dumps(old)).returns == "read"


def test_training_samples_follow_the_models_config() -> None:
    n = 400
    rn, nr = numbering(n, 3)
    c = Cloud("c", cloud(n), None, rn, nr, np.zeros(n, np.uint8), np.ones(n, np.float32))
    read = make_sample(c, TINY)["feats"]
    ignored = make_sample(c, TINY.model_copy(update={"returns": "ignore"}))["feats"]
    assert read[:, COLS].any() and not ignored[:, COLS].any()


def test_an_ignoring_model_gives_the_same_scores_for_any_numbering(tmp_path) -> None:
    from railseg.net.export import export_onnx
    from railseg.net.model import build_model, model_tables
    from railseg.net.runtime import OnnxSegmenter

    cfg = TINY.model_copy(update={"returns": "ignore"})
    x = cloud(300, seed=2)
    path = tmp_path / "tiny_ignore.onnx"
    feats = point_features(x, None, *numbering(300), returns="ignore")
    export_onnx(build_model(cfg).eval(), path, {"feats": feats, **model_tables(cfg, x)})
    seg = OnnxSegmenter(path, threads=1)
    assert seg.cfg.returns == "ignore"
    xyz = cloud(700, seed=5)
    full = seg.predict(xyz, None, *numbering(700, 5))[1]
    single = seg.predict(xyz, None, np.ones(700, np.uint8), np.ones(700, np.uint8))[1]
    absent = seg.predict(xyz)[1]
    assert np.array_equal(full, single) and np.array_equal(full, absent)
