"""A small synthetic block run once through every model at load, to refuse one that cannot be
right: its scores must be (points, number of classes) and finite.

The block is a fixed scene of 240 points (ground, two rails, a contact and a
catenary wire, a mast) in the model's own frame (its preset's :func:`crop_offset`, or the
sensor frame of a scan), with intensities and return numbers, and the features and voxel
tables of its config. The feeds are built once per config in a process.
"""

from __future__ import annotations

import functools

import numpy as np

from railseg.classes import CLASSES, NUM_CLASSES
from railseg.errors import InputError
from railseg.net.config import NetConfig, conv_scales
from railseg.net.inputs import crop_offset, model_frame, point_features
from railseg.net.voxels import build_tables

#: where the scene stands in a scan's sensor frame: ahead of the sensor, below it
_SCAN_SHIFT = np.array([14.0, 0.0, -2.6])


def probe_scene() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(240, 3) float64 points of a short railway stretch, intensities (uint16), return
    numbers and numbers of returns."""
    gx, gy = np.meshgrid(np.linspace(-9.0, 9.0, 12), np.linspace(-9.0, 9.0, 12))
    ground = np.column_stack([gx.ravel(), gy.ravel(), 0.01 * gx.ravel()])
    t = np.linspace(-9.0, 9.0, 20)
    line = [np.column_stack([t, np.full(20, y), np.full(20, z)]) for y, z in _LINES]
    mast = np.column_stack([np.full(16, 6.0), np.full(16, 3.5), np.linspace(0.0, 7.5, 16)])
    xyz = np.concatenate([ground, *line, mast])
    n = len(xyz)
    intensity = (3000 + (np.arange(n) * 97) % 5000).astype(np.uint16)
    returns = np.ones(n, np.uint8)
    wires = slice(len(ground) + 40, len(ground) + 80)
    number = returns.copy()
    number[wires] = 2
    return xyz, intensity, returns, number


#: (y, z) of the rails (1.435 m gauge), the contact wire and the catenary wire
_LINES = ((-0.7175, 0.17), (0.7175, 0.17), (0.0, 5.5), (0.0, 6.8))


@functools.cache
def _feeds(config_json: str) -> tuple[tuple[str, np.ndarray], ...]:
    cfg = NetConfig.model_validate_json(config_json)
    xyz, intensity, returns, number = probe_scene()
    shift = _SCAN_SHIFT if cfg.preset == "scan" else -crop_offset(xyz, cfg.preset)
    local = model_frame(xyz + shift, cfg.preset, cfg.frame).astype(np.float32)
    feats = point_features(local, intensity, returns, number, cfg.intensity, returns=cfg.returns)
    tables = build_tables(local, cfg.voxel_sizes, cfg.max_per_voxel, conv_scales(cfg))
    return (("feats", feats), *tables.as_inputs().items())


def probe_feeds(cfg: NetConfig) -> dict[str, np.ndarray]:
    """The named inputs of the probe block for a model of config ``cfg``."""
    return dict(_feeds(cfg.model_dump_json()))


def check_scores(path: object, scores: object, n: int) -> None:
    """An :class:`InputError` naming ``path`` unless ``scores`` are finite (n, classes)."""
    shape = np.shape(scores)
    if len(shape) != 2 or shape[0] != n:
        raise InputError(path, f"model gives scores of shape {shape} for {n} probe points")
    if shape[1] != NUM_CLASSES:
        names = ", ".join(c.name for c in CLASSES)
        raise InputError(
            path,
            f"model gives {shape[1]} scores per point; railseg has {NUM_CLASSES} classes ({names})",
        )
    if not np.isfinite(scores).all():
        raise InputError(path, "model gives non-finite scores (NaN or infinity) on a probe block")
