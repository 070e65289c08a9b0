"""LiDAR odometry: KISS-ICP with rail settings, plus how well each scan pins the forward motion.

KISS-ICP loses forward motion on open straight corridors (docs/architecture.md, "Traps"):
ground, rails and wires all run along the track, so point-to-point ICP has nothing that fixes
the position along it and returns its initial guess. Per scan we therefore report the
information along the track direction: the point-to-plane normal-equation estimate
``sum_i (n_i . x)^2`` over the scan voxelised as the local map keeps it (normals from 10
nearest neighbours), divided by ``sum_i 1`` (0: nothing fixes x; 1: every point faces forward).
Below ``min_forward_info`` the scan is *degenerate* and the filter inflates its along-track
noise. The caller may seed ICP's constant-velocity guess (``prior``) with a better motion, for
example the filter's, so that a degenerate scan keeps that motion instead of drifting to zero.

ICP runs on the scan less its ground (:func:`above_ground`): a spinning sensor draws the ground
as rings about itself, the local map keeps a standstill's rings where they were drawn, and
leaving a stop ICP matched the new rings to the old ones and reported 50-70 % of the motion
without any sign of degeneracy (docs/architecture.md, "Traps"). The forward information is
measured on what ICP used, so it is higher without the ground's upward normals (0.18-0.29 per
keypoint on the dev trips of bench/results/localization.md, against 0.08-0.12 with them).
Below ``slow_refine_m`` of forward motion per scan, point-to-point ICP still sees too little
(a beam pattern samples the same sensor-relative places every scan):
:class:`~railseg.localization.plane_shift.SlowShift` measures that motion point to plane
against a keyframe instead; above it (``fine_refine``),
:class:`~railseg.localization.plane_shift.FineShift` refines ICP's forward motion point to plane
against the scan before (ICP ran 0.1-0.15 % short at speed: docs/localization.md).

:func:`deskew` undoes the sweep's motion before anything else uses a scan: column time comes
from the azimuth (``sweep_start_deg``, sweeping clockwise over ``sweep_deg`` in one period) and
the pose of the sweep end is the scan's pose (times.txt holds sweep ends). Left at ``null``, the
replay takes the sweep the trip declares (:mod:`railseg.localization.sweep`), else a
360-degree unit whose frames start behind the sensor (Ouster; the synthetic CLI's os1-128); a
120-degree window swept from its left edge is ``sweep_start_deg: 60, sweep_deg: 120``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from railseg.localization.plane_shift import FineShift, SlowShift, thin
from railseg.localization.sweep import column_fraction, resolve_sweep
from railseg.net.inputs import ground_height
from railseg.section import Section

#: thinning of the cloud that :class:`~railseg.localization.plane_shift.FineShift` refines (m)
FINE_VOXEL_M = 0.5


class OdometryConfig(Section):
    voxel_size_m: float = Field(2.0, gt=0, description="KISS-ICP voxel size (m)")
    max_range_m: float = Field(60.0, gt=0, description="points farther from the sensor unused (m)")
    min_range_m: float = Field(3.0, ge=0, description="points nearer unused (m; the own train)")
    max_iterations: int = Field(8, ge=1, description="ICP iterations per scan")
    convergence: float = Field(1e-3, gt=0, description="ICP convergence criterion")
    threads: int = Field(1, ge=0, description="ICP threads (0: all cores; 2 were no faster)")
    min_forward_info: float = Field(
        0.02, ge=0, description="forward information per keypoint below which a scan is degenerate"
    )
    ground_clearance_m: float = Field(
        0.4, ge=0, description="points this close above the local ground left out of ICP (0: off)"
    )
    min_above_ground: int = Field(
        200, ge=0, description="fewer points above the ground: ICP keeps the whole scan"
    )
    slow_refine_m: float = Field(
        1.0, ge=0, description="forward motion per scan below which it is measured point to plane"
    )
    keyframe_m: float = Field(3.0, gt=0, description="the slow refinement's keyframe renewal (m)")
    slow_max_drop: float = Field(
        0.1,
        ge=0,
        description="the slow refinement takes at most this share of ICP's forward motion off it",
    )
    fine_refine: bool = Field(
        True, description="refine each faster scan's forward motion point to plane (FineShift)"
    )
    deskew: bool = Field(True, description="undo the sweep's motion (constant velocity)")
    sweep_start_deg: float | None = Field(
        None, description="azimuth of the first column (deg, +left); null: the trip's sensor"
    )
    sweep_deg: float | None = Field(
        None, gt=0, le=360, description="azimuth swept clockwise per period; null: the trip's"
    )


@dataclass
class OdomStep:
    """Relative motion of one scan, in the previous scan's sensor frame."""

    dx: float  # forward (m)
    dy: float  # left (m)
    dyaw: float  # rad
    forward_info: float  # information along x per keypoint (module docstring)
    degenerate: bool


def yaw_of(t: np.ndarray) -> float:
    """Rotation about z of a 4x4 transform."""
    return float(np.arctan2(t[1, 0], t[0, 0]))


def se2(dx: float, dy: float, dyaw: float) -> np.ndarray:
    """A 4x4 transform of a planar motion."""
    c, s = np.cos(dyaw), np.sin(dyaw)
    out = np.eye(4)
    out[:2, :2] = [[c, -s], [s, c]]
    out[:2, 3] = dx, dy
    return out


def sweep_fraction(xy: np.ndarray, cfg: OdometryConfig) -> np.ndarray:
    """Time of each point as a fraction of the sweep (0 first column, 1 sweep end); a sweep
    setting left at null is the default 360-degree one here (the replay resolves it first)."""
    return column_fraction(xy, *resolve_sweep(cfg.sweep_start_deg, cfg.sweep_deg, None))


def deskew(xyz: np.ndarray, motion: tuple[float, float, float], cfg: OdometryConfig) -> np.ndarray:
    """Points (N, >=3) moved to the sweep end, for a constant motion ``(dx, dy, dyaw)`` per sweep
    (first order: the rotation about z and the translation both scale with the time left)."""
    if not cfg.deskew or len(xyz) == 0:
        return xyz
    left = 1.0 - sweep_fraction(xyz, cfg)
    a = -left * motion[2]
    c, s = np.cos(a), np.sin(a)
    out = xyz.copy()
    out[:, 0] = c * xyz[:, 0] - s * xyz[:, 1] - left * motion[0]
    out[:, 1] = s * xyz[:, 0] + c * xyz[:, 1] - left * motion[1]
    return out


def forward_information(points: np.ndarray, k: int = 10, most: int = 1000) -> float:
    """Mean of (n . x)^2 over points (an even subsample of at most ``most``), n the local
    plane normal (smallest covariance axis of the ``k`` nearest neighbours). On the trips of
    bench/quality/localization.py (values 0.07-0.18 against the 0.02 threshold) 1,000 samples differ
    from 3,000 by 0.007 on average and 0.026 at most, at a third of the time."""
    if len(points) < k + 1:
        return 0.0
    sub = points[:: max(1, -(-len(points) // most))]
    nb = points[cKDTree(points).query(sub, k)[1]]
    c = nb - nb.mean(1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", c, c)
    _, vec = np.linalg.eigh(cov)
    return float(np.mean(vec[:, 0, 0] ** 2))


def above_ground(xyz: np.ndarray, cfg: OdometryConfig) -> np.ndarray:
    """The points more than ``ground_clearance_m`` above the local ground
    (:func:`railseg.net.inputs.ground_height`), or all of them where fewer than
    ``min_above_ground`` are (module docstring: the ground's rings stall ICP at low speed)."""
    if cfg.ground_clearance_m <= 0 or len(xyz) == 0:
        return xyz
    keep = xyz[:, 2] > ground_height(xyz) + cfg.ground_clearance_m
    return xyz[keep] if keep.sum() >= cfg.min_above_ground else xyz


class Odometry:
    """KISS-ICP with rail settings; :meth:`step` registers one (deskewed) scan."""

    def __init__(self, cfg: OdometryConfig | None = None) -> None:
        from kiss_icp.config import load_config
        from kiss_icp.kiss_icp import KissICP

        self.cfg = cfg or OdometryConfig()
        kc = load_config(None)
        kc.data.deskew = False
        kc.data.max_range = self.cfg.max_range_m
        kc.data.min_range = self.cfg.min_range_m
        kc.mapping.voxel_size = self.cfg.voxel_size_m
        kc.registration.max_num_iterations = self.cfg.max_iterations
        kc.registration.convergence_criterion = self.cfg.convergence
        kc.registration.max_num_threads = self.cfg.threads
        self.icp = KissICP(kc)
        self.slow = SlowShift(self.cfg.keyframe_m, max_drop=self.cfg.slow_max_drop)
        self.forward = FineShift()
        self.started = False
        self._fine: np.ndarray | None = None
        voxelize = self.icp.voxelize

        def keep_fine(frame: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            source, fine = voxelize(frame)
            self._fine = fine  # the cloud at the local map's resolution, range-cropped
            return source, fine

        self.icp.voxelize = keep_fine

    def step(self, xyz: np.ndarray, prior: np.ndarray | None = None) -> OdomStep:
        """Register points (N, 3) of the next scan; ``prior`` (4x4) replaces ICP's guess."""
        if prior is not None and self.started:
            self.icp.last_delta = np.asarray(prior, np.float64)
        before = self.icp.last_pose.copy()
        pts = np.ascontiguousarray(above_ground(xyz, self.cfg), np.float64)
        self.icp.register_frame(pts, np.zeros(len(pts)))
        rel = np.linalg.inv(before) @ self.icp.last_pose
        info = forward_information(np.asarray(self._fine))  # what the local map keeps
        dx, dy, dyaw = float(rel[0, 3]), float(rel[1, 3]), yaw_of(rel)
        slow = abs(dx) < self.cfg.slow_refine_m
        fine = None
        if self.cfg.fine_refine:  # every scan: the next one is refined against this one
            cloud = thin(pts, FINE_VOXEL_M)
            if slow:
                self.forward.keep(cloud)
            else:
                fine = self.forward.refine(cloud, rel)
        first = not self.started
        self.started = True
        if first:
            return OdomStep(0.0, 0.0, 0.0, info, True)
        degenerate = info < self.cfg.min_forward_info
        if slow:  # point-to-point ICP sees too little motion
            dx = self.slow.refine(thin(pts), dx, dy, dyaw)
        else:
            self.slow.reset()
            dx = dx if fine is None else fine
        return OdomStep(dx, dy, dyaw, info, degenerate)
