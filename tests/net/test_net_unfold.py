"""Fine-tuning an exported model: weights recovered from ONNX, BatchNorms frozen in training."""

from __future__ import annotations

import lightning as L
import numpy as np
import pytest
import torch
from netmodels import TINY, cloud, tiny_onnx

from railseg.errors import InputError
from railseg.net.augment import Augment
from railseg.net.data import RailDataModule
from railseg.net.inputs import point_features
from railseg.net.model import model_tables
from railseg.net.module import RailSegModule
from railseg.net.unfold import model_from_onnx

torch.set_num_threads(1)
# the architecture of netmodels.TINY, as the module's ``net`` overrides of the als preset
ARCH = {"voxel_sizes": [0.5, 1.5], "widths": [8, 8], "blocks": [0, 1], "point_width": 8,
        "intensity": TINY.intensity}  # fmt: skip


def _logits(model: torch.nn.Module, xyz: np.ndarray) -> np.ndarray:
    tables = {k: torch.from_numpy(v) for k, v in model_tables(TINY, xyz).items()}
    with torch.no_grad():
        return model(torch.from_numpy(point_features(xyz)), **tables).numpy()


def test_recovered_weights_give_the_exported_models_logits():
    path, original = tiny_onnx()
    recovered = model_from_onnx(path)
    assert recovered.cfg == original.cfg and not recovered.training
    xyz = cloud(700, seed=5)
    np.testing.assert_allclose(_logits(recovered, xyz), _logits(original, xyz), atol=1e-4)


def _fit(tiles: str, lr: float, steps: int = 2) -> RailSegModule:
    L.seed_everything(0, verbose=False)
    module = RailSegModule(net=ARCH, lr=lr, schedule="constant", init_from=str(tiny_onnx()[0]),
                           freeze_norm=True)  # fmt: skip
    dm = RailDataModule(train_truth=[tiles], samples_per_epoch=steps, seed=0,
                        augment=Augment(max_points=1500))  # fmt: skip
    trainer = L.Trainer(accelerator="cpu", max_epochs=1, logger=False, deterministic=True,
                        enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, limit_val_batches=0)  # fmt: skip
    trainer.fit(module, datamodule=dm)
    return module


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_fine_tuning_starts_from_the_file_and_keeps_batchnorm_statistics(small_tile):
    tiles = str(small_tile["dir"])
    xyz = cloud(500, seed=6)
    still = _fit(tiles, lr=0.0)  # no step moves a weight, and no batch moves a statistic
    np.testing.assert_allclose(_logits(still.model.eval(), xyz), _logits(tiny_onnx()[1], xyz),
                               atol=1e-4)  # fmt: skip
    moved = _fit(tiles, lr=0.01)
    state, start = moved.model.state_dict(), still.model.state_dict()
    stats = [k for k in state if k.endswith(("running_mean", "running_var"))]
    assert stats and all(torch.equal(state[k], start[k]) for k in stats)
    assert any(not torch.equal(state[k], start[k]) for k in state if k.endswith("weight"))


def test_another_architecture_or_a_bad_file_is_an_input_error(tmp_path):
    path, _ = tiny_onnx()
    with pytest.raises(InputError, match="another architecture than model.net .*widths"):
        RailSegModule(init_from=str(path)).configure_model()
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not a model")
    with pytest.raises(InputError, match="not a railseg ONNX model"):
        RailSegModule(net=ARCH, init_from=str(bad)).configure_model()
    with pytest.raises(InputError, match="no such model file"):
        model_from_onnx(tmp_path / "missing.onnx")
