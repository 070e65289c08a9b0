"""Training: a one-epoch run of ``train.py fit`` and the same seed giving the same weights."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import lightning as L
import pytest
import torch
import yaml

from railseg.errors import InputError
from railseg.net.augment import Augment
from railseg.net.data import RailDataModule
from railseg.net.module import RailSegModule, model_from_checkpoint

ROOT = Path(__file__).resolve().parents[2]
TINY = {"widths": [8, 8, 8, 8], "point_width": 8}

torch.set_num_threads(1)  # 2 threads on a loaded 2-core machine are far slower


def _train_cli():
    spec = importlib.util.spec_from_file_location("railseg_train_cli", ROOT / "train.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_two_epoch_fit_writes_config_checkpoints_and_a_csv_log(small_tile, tmp_path):
    tiles = str(small_tile["dir"])
    cli = _train_cli().main([
        "fit", "--config", str(ROOT / "configs" / "net_als.yaml"),
        "--trainer.max_epochs", "2", "--trainer.logger.init_args.save_dir", str(tmp_path),
        "--trainer.enable_progress_bar", "false",
        "--model.net", yaml.safe_dump(TINY, default_flow_style=True).strip(),
        "--data.train_truth", f"[{tiles}]", "--data.val_truth", f"[{tiles}]",
        "--data.samples_per_epoch", "2", "--data.augment.max_points", "2000",
        "--data.val_window_m", "30",
        "--model.lr", "0", "--model.schedule", "constant",  # the same score every epoch
    ])  # fmt: skip
    run = Path(cli.trainer.log_dir)
    assert run.parent == tmp_path / "net_als"
    assert (run / "config.yaml").is_file()
    assert yaml.safe_load((run / "config.yaml").read_text())["model"]["net"] == TINY
    ckpts = sorted(p.name for p in (run / "checkpoints").iterdir())
    # the score ties, so the best stays epoch 0; last.ckpt holds the final epoch all the same
    assert "last.ckpt" in ckpts and any(p.startswith("best-000-") for p in ckpts)
    last = torch.load(run / "checkpoints" / "last.ckpt", map_location="cpu", weights_only=False)
    assert last["epoch"] == 1
    assert last["net_cfg"]["intensity"] == "median"  # the als preset's, saved with the weights
    old = {k: v for k, v in last.items() if k != "net_cfg"}  # a checkpoint from before
    torch.save(old, tmp_path / "old.ckpt")
    assert model_from_checkpoint(tmp_path / "old.ckpt").cfg.intensity == "raw"
    assert model_from_checkpoint(run / "checkpoints" / "last.ckpt").cfg.intensity == "median"
    rows = list(csv.DictReader((run / "metrics.csv").open()))
    val = [r for r in rows if r.get("val/miou")]
    assert len(val) == 2 and all(0.0 <= float(r["val/miou"]) <= 1.0 for r in val)
    assert {f"val/iou_{n}" for n in ("rail", "contact_wire", "catenary_wire", "mast")} <= set(
        rows[0]
    )
    net = model_from_checkpoint(run / "checkpoints" / "last.ckpt")
    assert net.cfg.widths == (8, 8, 8, 8) and not net.training
    # the tiny training feeds export and inference end to end, through the command line
    from railseg.cli import main

    onnx = tmp_path / "tiny.onnx"
    main(["export", str(run / "checkpoints" / "last.ckpt"), str(onnx)])
    out = tmp_path / "pred.laz"
    main(["segment", str(small_tile["input"]), str(out), "--method", "net", "--model", str(onnx),
          "--threads", "1", "--no-progress"])  # fmt: skip
    assert out.is_file()
    (tmp_path / "bad.ckpt").write_text("not a checkpoint")
    with pytest.raises(InputError, match="not a railseg training checkpoint"):
        model_from_checkpoint(tmp_path / "bad.ckpt")


def test_prepare_runs_the_generator_cli_for_train_and_val(tmp_path):
    cmds = _train_cli().prepare_commands(tmp_path, "als", 1, 2, 3, 1, 80.0)
    assert [c[3:9] for c in cmds] == [
        ["als", str(tmp_path / "train"), "--tiles", "3", "--seed", "1"],
        ["als", str(tmp_path / "val"), "--tiles", "1", "--seed", "2"],
    ]
    scan = _train_cli().prepare_commands(tmp_path, "scan", 1, 2, 6, 2, 80.0)
    assert scan[0][3:9] == ["trip", str(tmp_path / "train"), "--seed", "1", "--duration", "6"]
    trips = _train_cli().prepare_commands(tmp_path, "scan", 1, 2, 6, 2, 80.0, trips=4)
    assert [c[4] for c in trips] == [str(tmp_path / "train" / f"trip_{k}") for k in range(4)] + [
        str(tmp_path / "val")
    ]
    assert [c[6] for c in trips] == ["1", "2", "3", "4", "2"]  # seeds: train_seed + k, val
    assert [c[c.index("--poles") + 1] for c in trips] == ["many", "many", "few", "many", "many"]
    short = _train_cli().prepare_commands(tmp_path, "scan", 1, 2, 2.5, 0, 80.0, trips=2)
    assert [c[8] for c in short] == ["2.5", "2.5"]  # no validation trip for --val-count 0


def test_missing_training_data_is_one_line_and_exit_2(tmp_path, capsys):
    rc = _train_cli().run([
        "fit", "--config", str(ROOT / "configs" / "net_als.yaml"),
        "--data.train_truth", f"[{tmp_path}]", "--data.val_truth", "[]",
        "--trainer.logger.init_args.save_dir", str(tmp_path / "runs"),
    ])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2
    assert err[-1] == (
        f"error: {tmp_path}: no training data: the folder (data.train_truth) has no LAS/LAZ "
        "truth tiles"
    )
    assert not (tmp_path / "runs").exists()  # a failed fit leaves no run folder


def _weights_after_steps(tiles: str, data_seed: int, steps: int = 2) -> dict[str, torch.Tensor]:
    L.seed_everything(0, verbose=False)
    model = RailSegModule(net=TINY, lr=0.01)
    dm = RailDataModule(train_truth=[tiles], samples_per_epoch=steps, seed=data_seed,
                        augment=Augment(max_points=1500))  # fmt: skip
    trainer = L.Trainer(accelerator="cpu", max_epochs=1, logger=False, deterministic=True,
                        enable_checkpointing=False, enable_progress_bar=False,
                        enable_model_summary=False, limit_val_batches=0)  # fmt: skip
    trainer.fit(model, datamodule=dm)
    return {k: v.clone() for k, v in model.model.state_dict().items()}


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_same_seed_gives_the_same_weights(small_tile):
    tiles = str(small_tile["dir"])
    a, b = _weights_after_steps(tiles, 0), _weights_after_steps(tiles, 0)
    start = RailSegModule(net=TINY).model.state_dict()
    for k in a:
        torch.testing.assert_close(a[k], b[k], rtol=0, atol=0)
    assert any(not torch.equal(a[k], start[k]) for k in a if a[k].is_floating_point())
