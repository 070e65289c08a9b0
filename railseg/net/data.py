"""The training data module: truth and pseudo-labelled ALS tiles or scans, seeded crops.

Folders are given in the config (LightningCLI YAML ``data:``); nothing is generated here
(``python train.py prepare`` or ``python -m synthetic als DIR --tiles N --seed S`` writes
them). For the ``als`` preset the folders hold LAS/LAZ tiles, for ``scan`` trip folders in the
SemanticKITTI layout:

- ``train_truth``: exact truth (synthetic ``tile_NNN.laz`` or ``labels/*.label``);
- ``train_pseudo``: the classical teacher's labels (:func:`railseg.classical.classify` for
  tiles, :func:`railseg.classical.poles.detect_poles` for scans), weighted by the teacher's
  confidence in the class it assigned; points below ``min_confidence`` are ignored;
- ``val_truth``: validation with truth, every point once, un-augmented (ALS tiles in
  ``val_window_m`` squares, scans whole);
- ``anchor``: an anchor set of synthetic truth crops (:mod:`railseg.net.anchor`, e.g. the
  shipped ``railseg/models/als_anchor.npz``) added to the training clouds
  (``configs/net_als_adapt.yaml``: a survey's own tiles with the teacher's labels, plus these).

This is the one module of :mod:`railseg.net` that imports :mod:`railseg.classical` (for the
pseudo-labels). Batching is described in :mod:`railseg.net.batches`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

import lightning as L
import numpy as np
from torch.utils.data import DataLoader

from railseg.classes import IGNORE_INDEX, MAST
from railseg.errors import InputError, RailsegError
from railseg.net.augment import Augment
from railseg.net.batches import Collate, CropDataset, EpochSampler, WindowDataset
from railseg.net.config import PRESETS
from railseg.net.sources import (
    Cloud,
    confidence_labels,
    list_scans,
    list_tiles,
    read_als,
    read_als_truth,
    read_scan,
    read_scan_truth,
)


def read_als_pseudo(path: Path | str, min_confidence: float = 0.5) -> Cloud:
    """An ALS tile labelled by the classical robust pipeline (its codes are not truth)."""
    from railseg.classical import classify
    from railseg.classical.config import ClassicalConfig

    cloud, codes = read_als(path)
    indices, probs = classify(cloud.xyz, codes, ClassicalConfig())
    cloud.labels, cloud.weights = confidence_labels(indices, probs, min_confidence)
    return cloud


def read_scan_pseudo(
    path: Path | str, min_confidence: float = 0.5, other_weight: float = 1.0
) -> Cloud:
    """A scan labelled by the pole detector: pole points are masts weighted by their pole's
    score, the rest "other" with ``other_weight``; below ``min_confidence`` → ignore."""
    from railseg.classical.poles import detect_poles

    cloud = read_scan(path)
    pts = np.column_stack([cloud.xyz, cloud.intensity])
    poles = detect_poles(pts)
    pole = poles.instance > 0
    conf = np.where(pole, poles.confidence, np.float32(other_weight)).astype(np.float32)
    low = conf < min_confidence
    cloud.labels = np.where(low, IGNORE_INDEX, np.where(pole, MAST, poles.labels))
    cloud.labels = cloud.labels.astype(np.uint8)
    cloud.weights = np.where(low, 0.0, conf).astype(np.float32)
    return cloud


def default_augment(preset: str) -> Augment:
    """ALS: 25-40 m square crops at full density, any heading. Scans: 40-80 m range, ±10°."""
    if preset == "scan":
        return Augment(
            crop="range",
            crop_min=40.0,
            crop_max=80.0,
            rotate_deg=10.0,
            centre_railway=0.0,
            max_points=40_000,
        )
    return Augment()


class RailDataModule(L.LightningDataModule):
    """Clouds from folders (module docstring); ``samples_per_epoch`` crops per epoch.

    ``scan_stride`` takes every n-th scan of a trip (neighbouring scans are near copies).
    Voxel tables follow the attached model's :class:`~railseg.net.config.NetConfig`
    (``net_cfg``; the preset's when no model is attached), so they always match the model.
    """

    def __init__(
        self,
        preset: Literal["als", "scan"] = "als",
        train_truth: list[str] | None = None,
        train_pseudo: list[str] | None = None,
        val_truth: list[str] | None = None,
        samples_per_epoch: int = 16,
        batch_size: int = 1,
        augment: Augment | None = None,
        val_window_m: float = 50.0,
        scan_stride: int = 1,
        min_confidence: float = 0.5,
        scan_other_weight: float = 1.0,
        seed: int = 0,
        num_workers: int = 0,
        anchor: str | None = None,
    ) -> None:
        super().__init__()
        self.preset = preset
        self.train_truth, self.train_pseudo = train_truth or [], train_pseudo or []
        self.val_truth = val_truth or []
        self.samples_per_epoch, self.batch_size = samples_per_epoch, batch_size
        self.augment = augment or default_augment(preset)
        self.val_window_m = val_window_m if preset == "als" else 0.0
        self.scan_stride, self.min_confidence = max(1, scan_stride), min_confidence
        self.scan_other_weight, self.seed, self.num_workers = scan_other_weight, seed, num_workers
        self.anchor = anchor
        self.train_clouds: list[Cloud] = []
        self.val_clouds: list[Cloud] = []

    def _files(self, folder: str, truth: bool, key: str) -> list[Path]:
        """The files of ``folder`` (set as ``data.<key>``); an :class:`InputError` naming the
        folder when it holds none (a folder set in the config is meant to hold data)."""
        if self.preset == "als":
            files = list_tiles(folder, truth=truth)
            what = "LAS/LAZ truth tiles" if truth else "LAS/LAZ tiles"
        else:
            files = list_scans(folder)[:: self.scan_stride]
            what = "velodyne/*.bin scans"
        if not files:
            role = "validation" if key.startswith("val") else "training"
            raise InputError(folder, f"no {role} data: the folder (data.{key}) has no {what}")
        return files

    def _sources(self, stage: str | None) -> list[tuple[str, list[str], bool]]:
        """``(key, folders, truth)`` of the data that ``setup(stage)`` reads."""
        train = [
            ("train_truth", self.train_truth, True),
            ("train_pseudo", self.train_pseudo, False),
        ]
        return (train if stage in (None, "fit") else []) + [("val_truth", self.val_truth, True)]

    def check_folders(self, stage: str | None = "fit") -> None:
        """Check, before anything is read, that every folder set holds data of the preset's
        kind (an :class:`InputError` naming the first that does not) and, for ``fit``, that
        training data is set at all (:class:`RailsegError`)."""
        for key, folders, truth in self._sources(stage):
            for folder in folders:
                self._files(folder, truth, key)
        if stage in (None, "fit") and not (self.train_truth or self.train_pseudo):
            raise RailsegError("no training data: set data.train_truth or data.train_pseudo")

    def _read(self, folders: list[str], truth: bool, key: str) -> list[Cloud]:
        out = []
        for folder in folders:
            for f in self._files(folder, truth, key):
                if truth:
                    reader = read_als_truth if self.preset == "als" else read_scan_truth
                    out.append(reader(f))
                elif self.preset == "als":
                    out.append(read_als_pseudo(f, self.min_confidence))
                else:
                    out.append(read_scan_pseudo(f, self.min_confidence, self.scan_other_weight))
        return out

    def setup(self, stage: str | None = None) -> None:
        """Read every cloud once (pseudo-labels computed here, once per run), after
        :meth:`check_folders` (an empty folder is reported before any file is read)."""
        read_train = not self.train_clouds and stage in (None, "fit")
        if read_train or not self.val_clouds:
            self.check_folders(stage)
        if read_train:
            self.train_clouds = self._read(self.train_truth, True, "train_truth")
            self.train_clouds += self._read(self.train_pseudo, False, "train_pseudo")
            if self.anchor:
                from railseg.net.anchor import load_anchor

                self.train_clouds += load_anchor(self.anchor)
            if not self.train_clouds:
                raise RailsegError("no training data: set data.train_truth or data.train_pseudo")
        if not self.val_clouds:
            self.val_clouds = self._read(self.val_truth, True, "val_truth")

    def collate(self) -> Collate:
        """The batch builder, with the voxel sizes of the model being trained."""
        cfg = getattr(getattr(self.trainer, "lightning_module", None), "net_cfg", None)
        return Collate(cfg if cfg is not None else PRESETS[self.preset])

    def shard(self) -> tuple[int, int]:
        """``(rank, world)``: this process's place among the trainer's processes (DDP:
        ``devices × num_nodes``); ``(0, 1)`` without a trainer."""
        trainer = self.trainer
        if trainer is None:
            return 0, 1
        return int(trainer.global_rank), int(trainer.world_size)

    def train_dataloader(self) -> DataLoader:
        """Seeded crops; ``set_epoch`` on the sampler gives every epoch new ones. Under DDP
        each rank draws its own disjoint shard of the epoch's ``samples_per_epoch`` crops
        (:class:`~railseg.net.batches.EpochSampler`); ``batch_size`` is per process."""
        coll = self.collate()
        ds = CropDataset(
            self.train_clouds, self.augment, coll.cfg, self.seed, self.samples_per_epoch
        )
        rank, world = self.shard()
        sampler = EpochSampler(len(ds), self.seed, rank=rank, world=world)
        return DataLoader(
            ds,
            batch_size=self.batch_size,
            sampler=sampler,
            collate_fn=coll,
            num_workers=self.num_workers,
        )

    def val_dataloader(self) -> DataLoader | list:
        """Every validation point once; an empty list when there is no validation data."""
        if not self.val_clouds:
            return []
        coll = self.collate()
        ds = WindowDataset(self.val_clouds, coll.cfg, self.val_window_m)
        return DataLoader(
            ds, batch_size=1, shuffle=False, collate_fn=coll, num_workers=self.num_workers
        )
