"""Samples and batches for training: seeded crops, validation windows and the collate step.

A *sample* is one crop (or validation window) of one cloud: its points moved by
:func:`railseg.net.inputs.crop_offset` (as inference moves its blocks), their features from
:func:`railseg.net.inputs.point_features`, labels and weights.

A *batch* concatenates samples. Voxel tables are built once over the concatenation after each
sample is shifted along x by a whole number of coarsest voxels beyond the previous one, with a
gap of two coarsest voxels, so no voxel and no 3×3×3 neighbour ever spans two samples; the
features are computed before the shift, so they are exactly those of the sample alone. With
``batch_size: 1`` (the default in ``configs/``) a batch is one sample.

Sampling: :class:`EpochSampler` yields ``(epoch, k)`` keys; the sample for a key is drawn
from ``numpy.random.default_rng([seed, epoch, k])``, so the same seed gives the same batches
in any worker and in any order (Lightning calls ``set_epoch`` on the sampler every epoch).
Its cloud is the ``(epoch * samples + k)``-th of a seeded permutation of all clouds (taken
round), so every cloud is drawn, however many there are against ``samples_per_epoch``: each
of ``n`` clouds once in every ``n / samples`` epochs. (Before 2026-12-16 the cloud was the
``k``-th, so only the first ``samples_per_epoch`` clouds were ever drawn.)

Several processes (DDP): the epoch's permutation of the keys depends on the seed and the
epoch only, so every rank computes the same one; rank ``r`` of ``world`` takes every
``world``-th key from position ``r``. The shards are disjoint and their union is the
single-process epoch; when ``world`` does not divide the number of samples, the last
``n % world`` keys of the permutation are left out that epoch (rather than repeated), so that
every rank takes the same number of steps. Step ``j`` of all ranks together holds the keys of
steps ``2j`` and ``2j + 1`` of one process (``world = 2``, batch size 1).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence

import numpy as np
import torch
from torch.utils.data import Dataset, DistributedSampler

from railseg.errors import RailsegError
from railseg.net.augment import NO_AUGMENT, Augment, augment
from railseg.net.config import NetConfig
from railseg.net.inputs import crop_offset, model_frame, point_features
from railseg.net.model import model_tables
from railseg.net.sources import Cloud

Sample = dict[str, np.ndarray]


def make_sample(cloud: Cloud, cfg: NetConfig) -> Sample:
    """Features, model-frame xyz, labels and weights of a (cropped) cloud, as the model of
    ``cfg`` reads them (its preset, frame, intensity and returns)."""
    xyz = model_frame(cloud.xyz.astype(np.float64), cfg.preset, cfg.frame)
    xyz = (xyz - crop_offset(cloud.xyz, cfg.preset)).astype(np.float32)
    feats = point_features(
        xyz,
        cloud.intensity,
        cloud.return_number,
        cloud.number_of_returns,
        cfg.intensity,
        returns=cfg.returns,
    )
    return {"feats": feats, "xyz": xyz, "labels": cloud.labels, "weights": cloud.weights}


class EpochSampler(DistributedSampler):
    """``(epoch, k)`` keys for ``k`` in a seeded permutation of ``range(n)`` (or in order);
    with ``world > 1`` only rank ``rank``'s shard of them (module docstring).

    A :class:`~torch.utils.data.DistributedSampler`, so that Lightning leaves it in place
    under DDP instead of wrapping it in its own (which would reshuffle the keys with another
    seed and repeat some to even out the shards).
    """

    def __init__(
        self, n: int, seed: int = 0, shuffle: bool = True, rank: int = 0, world: int = 1
    ) -> None:
        if world < 1 or not 0 <= rank < world:
            raise ValueError(f"rank {rank} is not one of {world} processes")
        if n < world:
            raise RailsegError(
                f"samples_per_epoch ({n}) is below the number of processes "
                f"({world}): every process needs at least one sample"
            )
        super().__init__(range(n), num_replicas=world, rank=rank, shuffle=shuffle, seed=seed)
        self.n, self.world = n, world

    def epoch_keys(self) -> np.ndarray:
        """The epoch's order of all ``n`` sample indices (the same on every rank)."""
        if not self.shuffle:
            return np.arange(self.n)
        return np.random.default_rng([self.seed, self.epoch, 1 << 20]).permutation(self.n)

    def __iter__(self) -> Iterator[tuple[int, int]]:
        ks = self.epoch_keys()[: len(self) * self.world][self.rank :: self.world]
        return iter([(self.epoch, int(k)) for k in ks])

    def __len__(self) -> int:
        return self.n // self.world


class CropDataset(Dataset):
    """``samples_per_epoch`` augmented crops per epoch, cycling over the clouds."""

    def __init__(
        self,
        clouds: Sequence[Cloud],
        aug: Augment,
        cfg: NetConfig,
        seed: int,
        samples: int,
    ) -> None:
        self.clouds, self.aug, self.cfg, self.seed = list(clouds), aug, cfg, seed
        self.samples = samples
        self.order = np.random.default_rng([seed, 1 << 21]).permutation(len(self.clouds))

    def cloud_index(self, epoch: int, k: int) -> int:
        """The cloud of key ``(epoch, k)`` (module docstring)."""
        return int(self.order[(epoch * self.samples + k) % len(self.clouds)])

    def __len__(self) -> int:
        return self.samples

    def __getitem__(self, key: tuple[int, int]) -> Sample:
        epoch, k = key
        rng = np.random.default_rng([self.seed, epoch, k])
        cloud, _ = augment(self.clouds[self.cloud_index(epoch, k)], rng, self.aug)
        return make_sample(cloud, self.cfg)


def window_index(xyz: np.ndarray, window_m: float) -> list[np.ndarray]:
    """Indices of the points in each ``window_m`` square (every point in exactly one)."""
    lo = xyz[:, :2].min(axis=0)
    ij = np.floor((xyz[:, :2] - lo) / window_m).astype(np.int64)
    key = ij[:, 0] * (int(ij[:, 1].max()) + 1) + ij[:, 1]
    order = np.argsort(key, kind="stable")
    cuts = np.flatnonzero(np.diff(key[order])) + 1
    return np.split(order, cuts)


class WindowDataset(Dataset):
    """Validation: every point of every cloud once, un-augmented, in ``window_m`` squares
    (``window_m <= 0``: whole clouds, as for scans)."""

    def __init__(
        self,
        clouds: Sequence[Cloud],
        cfg: NetConfig,
        window_m: float,
    ) -> None:
        self.clouds, self.cfg = list(clouds), cfg
        self.items = []
        for c, cloud in enumerate(self.clouds):
            parts = window_index(cloud.xyz, window_m) if window_m > 0 else [np.arange(len(cloud))]
            self.items += [(c, p) for p in parts]

    def __len__(self) -> int:
        return len(self.items)

    def __getitem__(self, i: int | tuple[int, int]) -> Sample:
        c, idx = self.items[i[1] if isinstance(i, tuple) else i]
        cloud, _ = augment(self.clouds[c].take(idx), np.random.default_rng(0), NO_AUGMENT)
        return make_sample(cloud, self.cfg)


class Collate:
    """Samples → one batch: ``feats``, ``labels``, ``weights``, ``sizes`` and ``tables``
    (torch tensors; the tables the model of ``cfg`` consumes, from
    :func:`railseg.net.model.model_tables`)."""

    def __init__(self, cfg: NetConfig) -> None:
        self.cfg = cfg

    def shifted_xyz(self, samples: Sequence[Sample]) -> np.ndarray:
        """The concatenated xyz, each sample moved clear of the previous one along x."""
        big = self.cfg.voxel_sizes[-1]
        parts, edge = [], 0.0
        for s in samples:
            x = s["xyz"].astype(np.float64)
            shift = edge - np.floor(x[:, 0].min() / big) * big if parts else 0.0
            x[:, 0] += shift
            parts.append(x)
            edge = (np.floor(x[:, 0].max() / big) + 3.0) * big
        return np.concatenate(parts)

    def __call__(self, samples: Sequence[Sample]) -> dict[str, object]:
        xyz = self.shifted_xyz(samples) if len(samples) > 1 else samples[0]["xyz"]
        tables = model_tables(self.cfg, xyz)
        cat = {k: np.concatenate([s[k] for s in samples]) for k in ("feats", "labels", "weights")}
        return {
            "feats": torch.from_numpy(cat["feats"]),
            "labels": torch.from_numpy(cat["labels"].astype(np.int64)),
            "weights": torch.from_numpy(cat["weights"].astype(np.float32)),
            "sizes": torch.tensor([len(s["labels"]) for s in samples]),
            "tables": {k: torch.from_numpy(v) for k, v in tables.items()},
        }
