"""The motion along the track by point-to-plane distance, where point-to-point ICP cannot see it.

A LiDAR whose beams keep their pattern (a raster, a forward window, a spinning unit's rings)
samples a surface that does not change along the track (ballast, a cutting wall, a parked
train's side) at the same sensor-relative places every scan. Point-to-point ICP matches each
new point to the last scan's sample of the same beam and so prefers no motion; at low speed,
when the train moves less than the samples' spacing between scans, KISS-ICP reported nothing
for the first 15 m after a stop on the at128 raster (98.8 % short over 22 m) and 13 % short on
16 beams. The point-to-plane distance of a point to its nearest neighbour's surface costs the
same at every shift along such a surface and is decided by what faces the track (poles,
sleeper ends, platform edges), so its best shift is the train's.

- :class:`PlaneCost`: the mean point-to-plane distance (capped at 1 m, 1 m with no neighbour
  within it) of points to a reference cloud.
- :func:`best_shift`: the forward shift of points that the cost prefers, coarse then fine.
- :class:`SlowShift`: below ``odometry.slow_refine_m`` of forward motion per scan, each scan's
  forward motion is measured against a keyframe (the scan where the slow phase began, renewed
  every ``odometry.keyframe_m``) with the lateral motion and yaw ICP found, and replaces ICP's
  where the cost prefers it clearly. ``replay_inputs.scan_speed`` (the LiDAR start speed) uses
  the same cost.
- :class:`FineShift`: above it (``odometry.fine_refine``), each scan's forward motion refined by
  Gauss-Newton on point-to-plane distances to the scan before it: the same pull towards no
  motion leaves ICP 0.1-0.15 % short at speed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.spatial import cKDTree

#: points of a scan the slow refinement weighs (every k-th of the thinned cloud)
MOST_POINTS = 1500


def thin(xyz: np.ndarray, voxel: float = 0.3) -> np.ndarray:
    """One point per ``voxel`` (m) cell, the first of each, in their order (deterministic)."""
    if not len(xyz):
        return xyz
    ijk = np.floor(xyz / voxel).astype(np.int64)
    ijk -= ijk.min(axis=0)
    key = (ijk[:, 0] << 42) + (ijk[:, 1] << 21) + ijk[:, 2]  # cells < 2^21 per axis
    return xyz[np.sort(np.unique(key, return_index=True)[1])]


def normals(xyz: np.ndarray, k: int = 10) -> np.ndarray:
    """Unit normals (N, 3) of points: the least-variance axis of each one's ``k`` nearest."""
    _, nb = cKDTree(xyz).query(xyz, k=min(k, len(xyz)))
    nb = nb.reshape(len(xyz), -1)
    q = xyz[nb] - xyz[nb].mean(axis=1, keepdims=True)
    return np.linalg.eigh(np.einsum("nki,nkj->nij", q, q))[1][:, :, 0]


class PlaneCost:
    """Point-to-plane distance of points to the surfaces of a reference cloud (N, 3)."""

    def __init__(self, ref: np.ndarray) -> None:
        self.ref, self.tree, self.normal = ref, cKDTree(ref), normals(ref)

    def __call__(self, pts: np.ndarray) -> float:
        """Mean over ``pts`` (M, 3) of min(|(p - q) . n_q|, 1), 1 with no q within 1 m."""
        dist, j = self.tree.query(pts, distance_upper_bound=1.0)
        near = np.isfinite(dist)
        off = np.abs(np.einsum("ij,ij->i", pts[near] - self.ref[j[near]], self.normal[j[near]]))
        return float((np.minimum(off, 1.0).sum() + (~near).sum()) / max(len(pts), 1))


def best_shift(
    cost: Callable[[float], float],
    centre: float,
    steps: tuple[tuple[float, float], ...] = ((0.05, 0.3), (0.01, 0.04)),
    at_centre: float | None = None,
) -> tuple[float, float]:
    """(shift, its cost): ``cost(shift)`` least on grids of (step, half width) about ``centre``,
    each grid about the last one's best; ``at_centre``: ``cost(centre)`` where known."""
    best, c_best = centre, cost(centre) if at_centre is None else at_centre
    for step, half in steps:
        offsets = np.arange(-half, half + 1e-9, step)
        grid = best + offsets[np.abs(offsets) > 1e-12]  # the best so far is known already
        cs = [cost(float(x)) for x in grid]
        k = int(np.argmin(cs))
        if cs[k] < c_best:
            best, c_best = float(grid[k]), cs[k]
    return best, c_best


def _se2(x: float, y: float, yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


class SlowShift:
    """The forward motion of slow scans against a keyframe (module docstring)."""

    def __init__(
        self, keyframe_m: float = 3.0, min_gain: float = 0.01, max_drop: float = 0.1
    ) -> None:
        self.keyframe_m, self.min_gain, self.max_drop = keyframe_m, min_gain, max_drop
        self.key: PlaneCost | None = None
        self.pose = np.eye(3)  # the last scan's pose in the keyframe's frame (SE2)

    def reset(self) -> None:
        """Leave the slow phase: the next slow scan is a keyframe."""
        self.key, self.pose = None, np.eye(3)

    def refine(self, cloud: np.ndarray, dx: float, dy: float, dyaw: float) -> float:
        """This scan's forward motion (m), given its thinned above-ground ``cloud`` and ICP's
        motion since the last scan; ICP's ``dx`` where the cost does not clearly prefer
        another. It takes at most ``max_drop`` x max(|dx|, 5 cm) off ICP's motion: near 1 m a
        scan a lowered motion became ICP's next guess, and ICP followed it down to a standstill
        while the train sped on (docs/localization.md)."""
        if self.key is None:  # the slow phase begins: this scan is its keyframe
            if len(cloud) >= 10:
                self.key, self.pose = PlaneCost(cloud), np.eye(3)
            return dx
        pose = self.pose @ _se2(dx, dy, dyaw)
        pts = cloud[:: max(1, len(cloud) // MOST_POINTS)]
        flat = pts[:, :2] @ pose[:2, :2].T  # rotated into the keyframe; translation added below

        def cost(x: float) -> float:
            moved = flat + (x, pose[1, 2])
            return self.key(np.column_stack([moved, pts[:, 2]]))

        x0 = float(pose[0, 2])
        c0 = cost(x0)
        x, c = best_shift(cost, x0, at_centre=c0)
        if c > c0 - max(self.min_gain * c0, 1e-3):
            x = x0  # no clear preference: a surface the cost cannot see along either
        s = float(np.sign(dx))  # towards no motion is -s
        if s and s * (x - x0) < -(cut := self.max_drop * max(abs(dx), 0.05)):
            x = x0 - s * cut
        out = dx + (x - x0)
        pose[0, 2] = x
        self.pose = pose
        if np.hypot(pose[0, 2], pose[1, 2]) > self.keyframe_m:
            self.key, self.pose = PlaneCost(cloud), np.eye(3)  # renewed at this scan
        return out


class FineShift:
    """Each scan's forward motion refined point to plane against the scan before it.

    Point-to-point ICP is pulled a little towards no motion at any speed, for the reason of
    the module docstring: on os1-128 trips it reported 0.1-0.15 % too little forward motion,
    enough for metres over kilometres where no landmark corrects it. Here the forward shift
    ``x`` along the scan's own x axis is solved by Gauss-Newton on the point-to-plane distances
    of (at most ``most``) points of this scan's thinned cloud, moved by ICP's motion, to their
    nearest neighbours in the last scan's cloud, with this scan's normals (``k`` neighbours);
    residuals beyond ``gate`` (m) are left out. Surfaces along the track have normals across
    it and add nothing; what faces the track decides. None (keep ICP's) where the inliers'
    forward information ``sum (n . x)^2`` is under ``min_info``.
    """

    def __init__(
        self, most: int = 1000, k: int = 16, gate: float = 0.1, min_info: float = 5.0
    ) -> None:
        self.most, self.k, self.gate, self.min_info = most, k, gate, min_info
        self.last: tuple[np.ndarray, cKDTree | None] | None = None

    def keep(self, cloud: np.ndarray) -> None:
        """Keep this scan's thinned cloud as the next one's reference, unrefined (a slow scan:
        its k-d tree is built only if the next scan is refined against it)."""
        self.last = (cloud, None) if len(cloud) > self.k else None

    def refine(self, cloud: np.ndarray, rel: np.ndarray, iterations: int = 5) -> float | None:
        """The forward motion (m) of this scan's thinned above-ground ``cloud`` (N, 3), given
        ICP's motion ``rel`` (4x4, this scan's pose in the last one's frame), or None."""
        last = self.last
        self.keep(cloud)
        if last is None or self.last is None:
            return None
        tree = cKDTree(cloud)
        self.last = (cloud, tree)
        ref, ref_tree = last
        ref_tree = cKDTree(ref) if ref_tree is None else ref_tree
        pts = cloud[:: max(1, len(cloud) // self.most)]
        q = cloud[tree.query(pts, k=self.k)[1]]
        q = q - q.mean(axis=1, keepdims=True)
        nrm = np.linalg.eigh(np.matmul(q.transpose(0, 2, 1), q))[1][:, :, 0] @ rel[:3, :3].T
        ex = rel[:3, 0]
        x = float(rel[:3, 3] @ ex)
        base = pts @ rel[:3, :3].T + rel[:3, 3] - x * ex
        jac = nrm @ ex
        for _ in range(iterations):
            moved = base + x * ex
            dist, j = ref_tree.query(moved, distance_upper_bound=4 * self.gate)
            ok = np.flatnonzero(np.isfinite(dist))
            r = np.einsum("ij,ij->i", moved[ok] - ref[j[ok]], nrm[ok])
            inl = np.abs(r) < self.gate
            info = float((jac[ok][inl] ** 2).sum())
            if info < self.min_info:
                return None
            step = -float((jac[ok][inl] * r[inl]).sum()) / info
            x += step
            if abs(step) < 1e-4:
                break
        return x
