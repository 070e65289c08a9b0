"""Pole landmarks in one scan: instances, checked, reduced to 2D foot points.

A :class:`PoleDetector` turns a scan (N, 4) float32 in the sensor frame into
:class:`Detections`: one foot point per pole (the mean xy of its points, so height-invariant as
in the method of docs/architecture.md), an uncertainty ``sigma`` that grows with range, the
point count and the height extent. :class:`ClassicalPoles` runs
:func:`railseg.classical.poles.detect_poles`; :class:`NetPoles` runs the ``scan`` ONNX model
(:mod:`railseg.net.runtime`), clusters its mast points and keeps each cluster's upright trunk
(:func:`trunks`: the network's masts carry their cantilever arms). Both reject unlikely instances by
point count, height extent, diameter and verticality (:func:`check_instances`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np
from pydantic import Field

from railseg.classes import MAST
from railseg.classical.poles import detect_poles
from railseg.errors import RailsegError
from railseg.scans.labels import group_instances
from railseg.section import Section


class LandmarkConfig(Section):
    min_points: int = Field(8, ge=1, description="fewest points of a pole instance")
    min_height_m: float = Field(2.0, gt=0, description="smallest height extent of a pole (m)")
    max_diameter_m: float = Field(1.2, gt=0, description="largest horizontal extent (m)")
    min_verticality: float = Field(
        0.85, ge=0, le=1, description="|z| of the instance's main axis, at least"
    )
    max_range_m: float = Field(60.0, gt=0, description="farther instances are dropped (m)")
    min_range_m: float = Field(
        2.5, ge=0, description="nearer points are not searched (m, horizontal; the own train)"
    )
    sigma0_m: float = Field(0.15, gt=0, description="foot point std at zero range (m)")
    sigma_per_m: float = Field(0.006, ge=0, description="std growth per metre of range")
    cluster_cell_m: float = Field(0.4, gt=0, description="column grid of NetPoles clustering")
    trunk_radius_m: float = Field(
        0.5, gt=0, description="NetPoles: keep the points this near (xy) the lower half's mean"
    )
    net_every_scans: int = Field(
        2, ge=1, description="NetPoles segments every n-th scan it is given (others: no poles)"
    )
    beside_odometry: bool = Field(
        True,
        description="detect poles in a thread beside odometry (the same result, less wall time)",
    )


#: m beyond ``max_range_m`` still searched, so that a pole at the limit keeps its far side
SEARCH_MARGIN_M = 2.0


def in_range(xyz: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Mask of the points (N, >=2) with a horizontal range in [lo, hi]."""
    r2 = xyz[:, 0] ** 2 + xyz[:, 1] ** 2
    return (r2 >= lo * lo) & (r2 <= hi * hi)


@dataclass
class Detections:
    """Pole foot points of one scan, sensor frame."""

    foot_xy: np.ndarray  # (P, 2) float64
    sigma: np.ndarray  # (P,) std of the foot point (m)
    n_points: np.ndarray  # (P,) int
    height: np.ndarray  # (P,) height extent (m)
    ids: np.ndarray | None = None  # (P,) the instance id of each (by :func:`check_instances`)

    def __len__(self) -> int:
        return len(self.foot_xy)


def no_detections() -> Detections:
    """An empty set of detections."""
    z = np.zeros(0, np.int64)
    return Detections(np.zeros((0, 2)), np.zeros(0), z, np.zeros(0), z)


class PoleDetector(Protocol):
    """Anything that finds pole landmarks in a scan."""

    def detect(self, scan: np.ndarray) -> Detections:
        """Poles in ``scan`` (N, 4) float32, sensor frame."""
        ...


def _percentile90(r: np.ndarray, g: np.ndarray, start: np.ndarray, cnt: np.ndarray) -> np.ndarray:
    """Per group: the 90th percentile of ``r`` (numpy's linear method); ``g`` sorted groups."""
    rs = r[np.lexsort((r, g))]
    q = 0.9 * (cnt - 1)
    lo = np.floor(q).astype(np.int64)
    hi = np.minimum(lo + 1, cnt - 1)
    return rs[start + lo] + (q - lo) * (rs[start + hi] - rs[start + lo])


def check_instances(xyz: np.ndarray, inst: np.ndarray, cfg: LandmarkConfig) -> Detections:
    """Detections from per-point instance ids (0 = none), unlikely instances rejected; every
    instance at once (sums per instance, one batched eigen-decomposition)."""
    on = np.flatnonzero(inst > 0)
    if not len(on):
        return no_detections()
    order = on[np.argsort(inst[on], kind="stable")]
    ids, g, cnt = np.unique(inst[order], return_inverse=True, return_counts=True)
    p = np.asarray(xyz[order, :3], np.float64)
    start = np.r_[0, np.cumsum(cnt)[:-1]]
    h = np.maximum.reduceat(p[:, 2], start) - np.minimum.reduceat(p[:, 2], start)
    mean = np.add.reduceat(p, start, axis=0) / cnt[:, None]
    c = mean[:, :2]
    rng = np.hypot(c[:, 0], c[:, 1])
    diam = 2.0 * _percentile90(np.linalg.norm(p[:, :2] - c[g], axis=1), g, start, cnt)
    good = (cnt >= cfg.min_points) & (h >= cfg.min_height_m) & (diam <= cfg.max_diameter_m)
    good &= rng <= cfg.max_range_m
    d = p - mean[g]
    cov = np.empty((len(cnt), 3, 3))
    for i in range(3):
        for j in range(i, 3):
            cov[:, i, j] = cov[:, j, i] = np.bincount(g, d[:, i] * d[:, j], len(cnt))
    _, vec = np.linalg.eigh(cov)
    good &= np.abs(vec[:, 2, -1]) >= cfg.min_verticality  # the main axis stands upright
    if not good.any():
        return no_detections()
    sigma = cfg.sigma0_m + cfg.sigma_per_m * rng[good]
    return Detections(c[good], sigma, cnt[good].astype(np.int64), h[good], ids[good])


class ClassicalPoles:
    """Poles by :func:`railseg.classical.poles.detect_poles`, then :func:`check_instances`."""

    def __init__(self, cfg: LandmarkConfig | None = None) -> None:
        self.cfg = cfg or LandmarkConfig()

    def detect(self, scan: np.ndarray) -> Detections:
        """Poles in ``scan`` (N, >=3), sensor frame: among the points between ``min_range_m``
        and ``max_range_m`` + SEARCH_MARGIN_M horizontally (nearer ones are the own train)."""
        xyz = np.asarray(scan[:, :3], np.float64)
        xyz = xyz[in_range(xyz, self.cfg.min_range_m, self.cfg.max_range_m + SEARCH_MARGIN_M)]
        if len(xyz) == 0:
            return no_detections()
        return check_instances(xyz, detect_poles(xyz).instance, self.cfg)


def trunks(xyz: np.ndarray, inst: np.ndarray, radius: float) -> np.ndarray:
    """Instance ids (N,) kept only on each instance's upright trunk: the points within
    ``radius`` (xy) of the mean of the instance's lower half. A network labels a mast's
    cantilever arms and brackets as mast too; they reach a metre or more out at the top, so
    they would widen the instance past ``max_diameter_m``, tilt its axis and pull the foot
    point toward the track."""
    out = np.zeros_like(inst)
    on = np.flatnonzero(inst > 0)
    if not len(on):
        return out
    _, g = np.unique(inst[on], return_inverse=True)
    z = xyz[on, 2]
    n = int(g.max()) + 1
    lo, hi = np.full(n, np.inf), np.full(n, -np.inf)
    np.minimum.at(lo, g, z)
    np.maximum.at(hi, g, z)
    low = z <= (lo + 0.5 * (hi - lo))[g]
    cnt = np.maximum(np.bincount(g[low], minlength=n), 1)
    c = np.column_stack([np.bincount(g[low], xyz[on[low], k], n) / cnt for k in range(2)])
    near = np.hypot(*(xyz[on, :2] - c[g]).T) <= radius
    out[on[near]] = inst[on[near]]
    return out


class NetPoles:
    """Poles from the ``scan`` ONNX network (a model of another preset is refused): its mast
    points clustered into column instances, then :func:`check_instances`."""

    def __init__(
        self, model: Path | str | None, cfg: LandmarkConfig | None = None, threads: int = 1
    ) -> None:
        self.cfg = cfg or LandmarkConfig()
        try:
            from railseg.net.runtime import OnnxSegmenter
        except ImportError:
            raise RailsegError(
                "no scan model yet: railseg.net.runtime is not available; use --landmarks classical"
            ) from None
        if model is None:  # the shipped scan model (railseg/models/scan.json is its card)
            model = Path(__file__).resolve().parents[1] / "models" / "scan.onnx"
        self.segmenter = OnnxSegmenter(model, threads=threads, preset="scan")
        self.calls = 0

    def detect(self, scan: np.ndarray) -> Detections:
        """Poles in ``scan`` (N, 4), sensor frame; on every ``net_every_scans``-th call only
        (a pole stays in view for tens of scans, so the filter still sees each one often)."""
        self.calls += 1
        if len(scan) == 0 or (self.calls - 1) % self.cfg.net_every_scans:
            return no_detections()
        xyz = np.asarray(scan[:, :3], np.float64)
        idx, _ = self.segmenter.predict(xyz, intensity=scan[:, 3])
        inst = group_instances(xyz, idx == MAST, self.cfg.cluster_cell_m).astype(np.int64)
        inst = trunks(xyz, inst, self.cfg.trunk_radius_m)
        return check_instances(xyz, inst, self.cfg)


def make_detector(
    kind: str, model: Path | str | None, cfg: LandmarkConfig, threads: int = 1
) -> PoleDetector:
    """``classical`` or ``net`` detector; ``threads``: the network's onnxruntime threads
    (:func:`railseg.threads.onnx_threads`)."""
    if kind == "classical":
        return ClassicalPoles(cfg)
    if kind == "net":
        return NetPoles(model, cfg, threads)
    raise RailsegError(f"--landmarks must be classical or net (got {kind!r})")
