"""A tiny exported network shared by the net tests (exported once per session, cached)."""

from __future__ import annotations

import atexit
import functools
import shutil
import tempfile
from pathlib import Path

import numpy as np

from railseg.net.config import NetConfig

TINY = NetConfig(voxel_sizes=(0.5, 1.5), widths=(8, 8), blocks=(0, 1), point_width=8, seed=3)


def cloud(n: int = 600, seed: int = 0, extent: float = 12.0) -> np.ndarray:
    """Random float32 points: a ground plane, a few poles and a wire (structure for features)."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(-extent / 2, extent / 2, (n, 2))
    z = 0.02 * xy[:, 0] + rng.normal(0, 0.03, n)
    pole = rng.random(n) < 0.15
    xy[pole] = np.round(xy[pole] / 4) * 4 + rng.normal(0, 0.05, (pole.sum(), 2))
    z[pole] = rng.uniform(0, 6, pole.sum())
    return np.column_stack([xy, z]).astype(np.float32)


@functools.cache
def tiny_onnx() -> tuple[Path, object]:
    """(path of the exported tiny model, the eval-mode torch model it came from)."""
    import torch

    from railseg.net.export import export_onnx
    from railseg.net.inputs import point_features
    from railseg.net.model import build_model, model_tables

    torch.set_num_threads(1)
    model = build_model(TINY)
    with torch.no_grad():  # non-trivial BatchNorm statistics, so eval differs from init
        model.train()
        x = cloud(800, seed=1)
        tabs = {k: torch.from_numpy(v) for k, v in model_tables(TINY, x).items()}
        model(torch.from_numpy(point_features(x)), **tabs)
    model.eval()
    out = Path(tempfile.mkdtemp(prefix="railseg-net-"))
    atexit.register(shutil.rmtree, out, True)
    x = cloud(300, seed=2)
    path = out / "tiny.onnx"
    export_onnx(model, path, {"feats": point_features(x), **model_tables(TINY, x)})
    return path, model
