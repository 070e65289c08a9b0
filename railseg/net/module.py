"""The LightningModule that trains :class:`~railseg.net.model.PointVoxelNet`.

Loss: :class:`~railseg.net.losses.SegLoss` (weighted cross-entropy + Lovász-softmax).
Optimiser: AdamW with a one-cycle (default) or cosine schedule stepped every batch.
Validation: torchmetrics ``MulticlassJaccardIndex`` (``average="none"``, ignore label 255),
logged per class by name (``val/iou_rail``, ...) and as ``val/miou``, the mean over the four
railway classes, which the checkpoint and early-stopping callbacks of ``configs/net_*.yaml``
monitor. The weights start from ``NetConfig.seed``, or from a trained model
(``init_from``: a ``.ckpt`` of ``train.py`` or an exported ``.onnx``, e.g. the shipped
``railseg/models/als.onnx``, to fine-tune it); the data carry their own seed.
``freeze_norm`` keeps every BatchNorm in eval mode (running statistics fixed, affine
parameters trained): what fine-tuning a model recovered from ONNX needs
(:mod:`railseg.net.unfold`), and free of the batch-statistic noise of one crop per batch.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any, Literal

import lightning as L
import torch
from torchmetrics.classification import MulticlassJaccardIndex

from railseg.classes import IGNORE_INDEX, NAMES, NUM_CLASSES, RAILWAY_INDICES
from railseg.errors import InputError
from railseg.net.losses import SegLoss
from railseg.net.model import PRESETS, NetConfig, PointVoxelNet, build_model


def net_config(preset: str, overrides: dict[str, Any] | None = None) -> NetConfig:
    """The preset's :class:`NetConfig` with ``overrides`` applied (validated again)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; known: {', '.join(PRESETS)}")
    return NetConfig.model_validate({**PRESETS[preset].model_dump(), **(overrides or {})})


class RailSegModule(L.LightningModule):
    """Training, validation and optimiser of the point-voxel network (module docstring).

    ``net`` overrides fields of the preset's :class:`NetConfig` (e.g. ``{"widths": [8, 16,
    16, 16]}``); ``class_weights`` (one per class) lift the rare wire classes in the
    cross-entropy; ``min_point_weight`` leaves low-confidence points out of Lovász-softmax.
    """

    def __init__(
        self,
        preset: Literal["als", "scan"] = "als",
        net: dict[str, Any] | None = None,
        lr: float = 0.01,
        weight_decay: float = 1e-4,
        schedule: Literal["onecycle", "cosine", "constant"] = "onecycle",
        warmup_pct: float = 0.1,
        class_weights: list[float] | None = None,
        ce_weight: float = 1.0,
        lovasz_weight: float = 1.0,
        min_point_weight: float = 0.0,
        init_from: str | None = None,
        freeze_norm: bool = False,
    ) -> None:
        super().__init__()
        self.save_hyperparameters()
        self.net_cfg = net_config(preset, net)
        self.model = build_model(self.net_cfg)
        if class_weights is not None and len(class_weights) != NUM_CLASSES:
            raise ValueError(f"class_weights needs {NUM_CLASSES} values ({', '.join(NAMES)})")
        self.loss = SegLoss(class_weights, ce_weight, lovasz_weight, min_point_weight)
        self.val_iou = MulticlassJaccardIndex(
            num_classes=NUM_CLASSES, average="none", ignore_index=IGNORE_INDEX
        )
        self._initialised = False  # configure_model has loaded ``init_from``

    def configure_model(self) -> None:
        """Start from ``init_from`` once, before the optimiser (and before a resumed
        checkpoint, which overrides it); :meth:`load_from_checkpoint` never reads it."""
        if self.hparams.init_from is None or self._initialised:
            return
        self._initialised = True
        init = initial_model(self.hparams.init_from)
        arch = (
            "preset",
            "voxel_sizes",
            "widths",
            "blocks",
            "point_width",
            "max_per_voxel",
        )  # how the inputs are read (intensity, returns, frame) may change in fine-tuning
        ours, theirs = self.net_cfg.model_dump(), init.cfg.model_dump()
        differ = [f"{k} {ours[k]} vs {theirs[k]}" for k in arch if ours[k] != theirs[k]]
        if differ:
            problem = f"another architecture than model.net ({'; '.join(differ)})"
            raise InputError(self.hparams.init_from, problem)
        self.model.load_state_dict(init.state_dict())

    def train(self, mode: bool = True) -> RailSegModule:
        """As :meth:`torch.nn.Module.train`, with BatchNorms kept in eval mode when
        ``freeze_norm``."""
        super().train(mode)
        if mode and self.hparams.get("freeze_norm", False):
            for m in self.modules():
                if isinstance(m, torch.nn.BatchNorm1d):
                    m.eval()
        return self

    def on_train_epoch_start(self) -> None:
        """Lightning leaves modules in the mode they were built in (train): apply
        ``freeze_norm`` before every epoch's first step."""
        self.train(True)

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        """The whole :class:`NetConfig` goes into the checkpoint (the preset's may change)."""
        checkpoint["net_cfg"] = self.net_cfg.model_dump(mode="json")

    def on_load_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        """Checkpoints saved before ``net_cfg`` was stored were trained on raw intensity,
        unless their ``net`` overrides said otherwise."""
        saved = checkpoint.get("net_cfg") or {}
        intensity = saved.get("intensity", (self.hparams.get("net") or {}).get("intensity", "raw"))
        if intensity != self.net_cfg.intensity:
            self.net_cfg = self.net_cfg.model_copy(update={"intensity": intensity})
            self.model.cfg = self.net_cfg

    def on_fit_start(self) -> None:
        """Starts the clock that ``val/minutes`` reads (training time for the learning curve)."""
        self._t0 = time.perf_counter()

    def forward(self, feats: torch.Tensor, tables: dict[str, torch.Tensor]) -> torch.Tensor:
        """(N, K) logits of a batch's features and voxel tables."""
        return self.model(feats, **tables)

    def _losses(self, batch: dict[str, Any]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        logits = self(batch["feats"], batch["tables"])
        return logits, self.loss(logits, batch["labels"], batch["weights"])

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> torch.Tensor:
        """One optimisation step; logs ``train/loss``, ``train/ce``, ``train/lovasz``."""
        _, parts = self._losses(batch)
        n = int(batch["labels"].numel())
        for k, v in parts.items():  # sync_dist: under DDP the mean over ranks
            self.log(
                f"train/{k}",
                v,
                on_step=True,
                on_epoch=True,
                batch_size=n,
                prog_bar=k == "loss",
                sync_dist=True,
            )
        return parts["loss"]

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        """Accumulates the IoU of every validation point; logs ``val/loss``."""
        logits, parts = self._losses(batch)
        self.val_iou.update(logits.argmax(dim=1), batch["labels"])
        n = int(batch["labels"].numel())
        self.log("val/loss", parts["loss"], on_epoch=True, batch_size=n, sync_dist=True)

    def on_validation_epoch_end(self) -> None:
        """Per-class IoU by name and ``val/miou`` over the railway classes."""
        iou = self.val_iou.compute()
        self.val_iou.reset()
        for i, name in enumerate(NAMES):
            self.log(f"val/iou_{name}", iou[i])
        self.log("val/miou", iou[list(RAILWAY_INDICES)].mean(), prog_bar=True)
        if hasattr(self, "_t0"):
            self.log("val/minutes", (time.perf_counter() - self._t0) / 60.0)

    def configure_optimizers(self) -> dict[str, Any]:
        """AdamW and a per-step schedule over the run's estimated number of steps."""
        hp = self.hparams
        opt = torch.optim.AdamW(self.parameters(), lr=hp.lr, weight_decay=hp.weight_decay)
        if hp.schedule == "constant":
            return {"optimizer": opt}
        total = max(int(self.trainer.estimated_stepping_batches), 1)
        if hp.schedule == "onecycle":
            sched = torch.optim.lr_scheduler.OneCycleLR(
                opt, max_lr=hp.lr, total_steps=total, pct_start=hp.warmup_pct
            )
        else:
            sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=total)
        return {"optimizer": opt, "lr_scheduler": {"scheduler": sched, "interval": "step"}}


def initial_model(path: str | Path) -> PointVoxelNet:
    """The trained network of a ``.ckpt`` or an exported ``.onnx`` (to start training from)."""
    if Path(path).suffix.lower() == ".onnx":
        from railseg.net.unfold import model_from_onnx

        return model_from_onnx(path)
    return model_from_checkpoint(path)


def model_from_checkpoint(path: str | Path) -> PointVoxelNet:
    """The trained network of a ``train.py`` checkpoint, in eval mode (its ``cfg`` is the
    :class:`NetConfig` it was trained with); an unreadable file is an :class:`InputError`."""
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "no such checkpoint")
    try:
        module = RailSegModule.load_from_checkpoint(path, map_location="cpu")
    except Exception as exc:  # noqa: BLE001 - pickle, zip and key errors alike
        raise InputError(
            path, f"not a railseg training checkpoint ({type(exc).__name__})"
        ) from None
    return module.model.eval()
