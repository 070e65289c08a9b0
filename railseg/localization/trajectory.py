"""TUM trajectories (``t x y z qx qy qz qw``) and trajectory errors along the track.

ATE at scan k is the estimate minus the truth, split into the component along the truth's
heading (along-track) and across it (cross-track). RTE at scan k compares the displacements
from scan k-1 to k, along the truth's heading, as in the seed's Table I
(docs/architecture.md). ``ate_3d`` is the plain translation error (what evo's APE reports
without alignment).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field
from scipy.spatial.transform import Rotation

from railseg.errors import InputError
from railseg.section import Section


class EvaluationConfig(Section):
    track_tolerance_m: float = Field(
        1.5, gt=0, description="truth this near the estimate's edge counts as on that track (m)"
    )


def write_tum(path: Path | str, t: np.ndarray, xyz: np.ndarray, yaw: np.ndarray) -> None:
    """Write a TUM file: one line per time, orientation a rotation about z by ``yaw``."""
    q = Rotation.from_euler("z", np.asarray(yaw, np.float64).reshape(-1, 1)).as_quat()  # x, y, z, w
    rows = np.column_stack([t, xyz, q])
    lines = [f"{r[0]:.6f} " + " ".join(f"{v:.6f}" for v in r[1:]) for r in rows]
    Path(path).write_text("\n".join(lines) + ("\n" if lines else ""))


def read_tum(path: Path | str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (K,), xyz (K, 3), yaw (K,)) of a TUM file."""
    path = Path(path)
    try:
        arr = np.loadtxt(path, comments="#", ndmin=2)
    except (OSError, ValueError) as exc:
        raise InputError(path, f"not a TUM trajectory ({exc})") from None
    if arr.shape[1] != 8:
        raise InputError(path, "a TUM line needs 8 numbers: t x y z qx qy qz qw")
    yaw = Rotation.from_quat(arr[:, 4:8]).as_euler("zyx")[:, 0]
    return arr[:, 0], arr[:, 1:4], yaw


def poses_to_xyz_yaw(poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (K, 3) and headings (K,) of 4x4 sensor-to-local poses (heading of sensor x)."""
    fwd = poses[:, :3, 0]
    return poses[:, :3, 3].copy(), np.arctan2(fwd[:, 1], fwd[:, 0])


def _stats(e: np.ndarray) -> dict[str, float]:
    a = np.abs(e[np.isfinite(e)])
    if len(a) == 0:
        return {
            "rmse": float("nan"),
            "mean": float("nan"),
            "median": float("nan"),
            "std": float("nan"),
        }
    return {
        "rmse": float(np.sqrt(np.mean(a**2))),
        "mean": float(a.mean()),
        "median": float(np.median(a)),
        "std": float(a.std()),
    }


def track_errors(
    est_xy: np.ndarray, gt_xy: np.ndarray, gt_yaw: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per scan: along-track ATE (signed), cross-track ATE (signed), along-track RTE (signed;
    NaN at scan 0)."""
    fwd = np.column_stack([np.cos(gt_yaw), np.sin(gt_yaw)])
    left = np.column_stack([-fwd[:, 1], fwd[:, 0]])
    d = est_xy - gt_xy
    along, cross = (d * fwd).sum(1), (d * left).sum(1)
    rte = np.full(len(d), np.nan)
    if len(d) > 1:
        rel = np.diff(est_xy, axis=0) - np.diff(gt_xy, axis=0)
        rte[1:] = (rel * fwd[1:]).sum(1)
    return along, cross, rte


def trajectory_metrics(
    est_xyz: np.ndarray, gt_xyz: np.ndarray, gt_yaw: np.ndarray
) -> dict[str, dict[str, float]]:
    """ATE and RTE along the track, cross-track error and 3D ATE: RMSE, mean, median, std."""
    along, cross, rte = track_errors(est_xyz[:, :2], gt_xyz[:, :2], gt_yaw)
    ate3 = np.linalg.norm(est_xyz - gt_xyz, axis=1)
    return {
        "ate_along": _stats(along),
        "rte_along": _stats(rte),
        "cross_track": _stats(cross),
        "ate_3d": _stats(ate3),
    }
