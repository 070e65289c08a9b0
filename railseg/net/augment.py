"""Seeded training augmentations: crops, rotation about z, flips, scaling, jitter, dropout and
density changes.

:func:`augment` returns the new :class:`~railseg.net.sources.Cloud` *and* the index of each
of its points in the input, so labels, weights and every per-point column stay aligned (the
tests check that bookkeeping). Every random draw comes from the ``rng`` passed in, which the
data module derives from (seed, epoch, sample): the same seed gives the same crops.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from railseg.classes import IGNORE_INDEX, OTHER
from railseg.net.sources import Cloud


@dataclass
class Augment:
    """Augmentation settings (LightningCLI YAML: ``data.init_args.augment``).

    ``crop``: ``square`` (ALS: a ``crop_min``-``crop_max`` m square around a random point, or
    around a railway point with probability ``centre_railway``), ``range`` (scans: points
    within a ``crop_min``-``crop_max`` m horizontal range of the sensor) or ``none``.
    ``dropout``: up to this fraction of points dropped at random. ``density_min``: one side of
    a random line through the crop keeps only a fraction in [density_min, 1] of its points
    (strip overlap and flight-line density steps). ``max_points`` caps a crop by random
    subsampling (time per step on a 2-core CPU). ``intensity_gain``: all intensities times
    1 +- up to this; ``intensity_gamma``: raised to exp(u), u uniform in +- this (the contrast
    between materials differs between sensors); ``intensity_drop``: the probability that a
    crop has none (all zeros, as a file without intensities is read); ``intensity_noise``:
    each point's intensity times exp(N(0, sigma)), sigma uniform in 0..this per crop (surveys
    whose ground returns vary by a factor of three, so that brightness alone is no rail).

    Survey conventions that one generator holds fixed (``docs/network.md``, "Zero-shot"):
    ``class_intensity``: the intensities of each class's points times exp(u), u uniform in
    +- this, drawn per crop and class (rails return brighter or darker than their ballast with
    the sensor's wavelength and the rails' polish; wires and masts likewise), of the classes
    ``class_intensity_classes`` (training indices; empty: every class);
    ``returns_single``: the probability that every point of a crop reads return 1 of 1 (a
    survey that numbers no returns, or a first-return file); ``returns_drop``: the
    probability that a crop has no return numbers at all (zeros, as a format without them).

    Train-LiDAR conventions (scans, ``docs/network.md``): ``intensity_range``: intensities
    times (r / 20 m)^-k, k uniform in 0..this, in half of the crops (a unit that reports raw
    echo strength, falling with range, rather than calibrated reflectivity); ``window``: the
    probability that a range crop keeps only an azimuth window ahead, ``window_min_deg`` to
    360 degrees wide (forward-facing units, or a spinning one whose rear the train hides).
    """

    crop: Literal["square", "range", "none"] = "square"
    crop_min: float = 25.0
    crop_max: float = 40.0
    centre_railway: float = 0.5
    rotate_deg: float = 180.0
    flip: bool = True
    scale_min: float = 0.95
    scale_max: float = 1.05
    jitter: float = 0.01
    dropout: float = 0.1
    density_min: float = 0.5
    intensity_gain: float = 0.1
    intensity_gamma: float = 0.0
    intensity_drop: float = 0.0
    intensity_noise: float = 0.0
    class_intensity: float = 0.0
    class_intensity_classes: tuple[int, ...] = ()
    returns_single: float = 0.0
    returns_drop: float = 0.0
    max_points: int = 40_000
    intensity_range: float = 0.0
    window: float = 0.0
    window_min_deg: float = 70.0
    min_points: int = 64


#: No augmentation at all: the whole cloud, as it is (validation).
NO_AUGMENT = Augment(
    crop="none",
    centre_railway=0.0,
    rotate_deg=0.0,
    flip=False,
    scale_min=1.0,
    scale_max=1.0,
    jitter=0.0,
    dropout=0.0,
    density_min=1.0,
    intensity_gain=0.0,
    max_points=0,
)


def _crop(cloud: Cloud, rng: np.random.Generator, aug: Augment) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the crop and its centre (x, y); retried until ``min_points`` are in it."""
    xy = cloud.xyz[:, :2]
    if aug.crop == "none":
        return np.arange(len(cloud)), np.zeros(2, np.float32)
    if aug.crop == "range":
        radius = rng.uniform(aug.crop_min, aug.crop_max)
        r2 = xy[:, 0].astype(np.float64) ** 2 + xy[:, 1].astype(np.float64) ** 2
        return np.flatnonzero(r2 < radius * radius), np.zeros(2, np.float32)
    railway = (cloud.labels != OTHER) & (cloud.labels != IGNORE_INDEX)
    best = (np.arange(len(cloud)), xy.mean(0))
    for _ in range(8):
        on_rail = rng.random() < aug.centre_railway and railway.any()
        pool = np.flatnonzero(railway) if on_rail else None
        k = pool[rng.integers(len(pool))] if pool is not None else rng.integers(len(cloud))
        centre = xy[k].astype(np.float64)
        half = rng.uniform(aug.crop_min, aug.crop_max) / 2.0
        d = np.abs(xy - centre)
        idx = np.flatnonzero((d[:, 0] < half) & (d[:, 1] < half))
        best = (idx, centre)
        if len(idx) >= aug.min_points:
            break
    return best


def _thin(xy: np.ndarray, rng: np.random.Generator, aug: Augment) -> np.ndarray:
    """Keep-mask of dropout and a density step across a random line through the centre."""
    n = len(xy)
    keep = np.ones(n, bool)
    if aug.dropout > 0:
        keep &= rng.random(n) >= rng.uniform(0.0, aug.dropout)
    if aug.density_min < 1.0 and n:
        theta = rng.uniform(0.0, 2.0 * np.pi)
        side = xy @ np.array([np.cos(theta), np.sin(theta)]) > 0.0
        frac = rng.uniform(aug.density_min, 1.0)
        keep &= ~side | (rng.random(n) < frac)
    return keep


def augment(cloud: Cloud, rng: np.random.Generator, aug: Augment) -> tuple[Cloud, np.ndarray]:
    """A randomly cropped and transformed copy of ``cloud`` and the input index of each point.

    Square crops are moved to their xy centre and median height (the data module then
    subtracts :func:`railseg.net.inputs.crop_offset`, as inference does); range crops and
    ``none`` keep the frame (a scan's sensor at the origin).
    """
    idx, centre = _crop(cloud, rng, aug)
    local_xy = cloud.xyz[idx, :2].astype(np.float64) - centre
    idx = idx[_thin(local_xy, rng, aug)]
    if aug.max_points and len(idx) > aug.max_points:
        idx = np.sort(rng.choice(idx, aug.max_points, replace=False))
    out = cloud.take(idx)
    xyz = out.xyz.astype(np.float64)
    if aug.crop == "square" and len(xyz):  # rotate and scale about the crop's centre
        xyz -= np.array([*centre, np.median(xyz[:, 2])])
    theta = np.deg2rad(rng.uniform(-aug.rotate_deg, aug.rotate_deg))
    c, s = np.cos(theta), np.sin(theta)
    xyz[:, :2] = xyz[:, :2] @ np.array([[c, s], [-s, c]])
    if aug.flip and rng.random() < 0.5:
        xyz[:, 1] = -xyz[:, 1]
    xyz *= rng.uniform(aug.scale_min, aug.scale_max)
    if aug.jitter > 0:
        xyz += np.clip(rng.normal(0.0, aug.jitter, xyz.shape), -3 * aug.jitter, 3 * aug.jitter)
    out.xyz = xyz.astype(np.float32)
    if aug.intensity_gain > 0:
        gain = 1.0 + rng.uniform(-aug.intensity_gain, aug.intensity_gain)
        out.intensity = (out.intensity * gain).astype(np.float32)
    if aug.intensity_gamma > 0:
        gamma = np.exp(rng.uniform(-aug.intensity_gamma, aug.intensity_gamma))
        out.intensity = np.power(np.maximum(out.intensity, 0.0), gamma).astype(np.float32)
    if aug.intensity_noise > 0:
        sigma = rng.uniform(0.0, aug.intensity_noise)
        out.intensity = (out.intensity * np.exp(rng.normal(0.0, sigma, len(xyz)))).astype(
            np.float32
        )
    if aug.class_intensity > 0:
        gains = np.exp(rng.uniform(-aug.class_intensity, aug.class_intensity, 256))
        if aug.class_intensity_classes:
            keep = np.ones(256, bool)
            keep[list(aug.class_intensity_classes)] = False
            gains[keep] = 1.0
        out.intensity = (out.intensity * gains[out.labels]).astype(np.float32)
    if aug.intensity_range > 0 and rng.random() < 0.5:
        k = rng.uniform(0.0, aug.intensity_range)
        r = np.maximum(np.hypot(xyz[:, 0], xyz[:, 1]), 2.0) / 20.0
        out.intensity = (out.intensity * r**-k).astype(np.float32)
    if aug.intensity_drop > 0 and rng.random() < aug.intensity_drop:
        out.intensity = np.zeros_like(out.intensity)
    _returns(out, rng, aug)
    if aug.window > 0 and aug.crop == "range" and rng.random() < aug.window:
        half = np.radians(rng.uniform(aug.window_min_deg, 360.0)) / 2
        keep = np.flatnonzero(np.abs(np.arctan2(out.xyz[:, 1], out.xyz[:, 0])) <= half)
        if len(keep) >= aug.min_points:
            out, idx = out.take(keep), idx[keep]
    return out, idx


def _returns(out: Cloud, rng: np.random.Generator, aug: Augment) -> None:
    """Another survey's return numbering, in place: every point 1 of 1, or none at all."""
    if out.return_number is None or (aug.returns_single <= 0 and aug.returns_drop <= 0):
        return
    u = rng.random()
    if u < aug.returns_single:
        out.return_number = np.ones_like(out.return_number)
        out.number_of_returns = np.ones_like(out.return_number)
    elif u < aug.returns_single + aug.returns_drop:
        out.return_number = out.number_of_returns = None
