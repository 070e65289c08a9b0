"""How far a replay's filter can be trusted: its consistency, and the odometry's drift.

A consistent filter's spread is its error's scale: the along-track error divided by the
particles' spread (``spread_m``) is about a standard normal, so its mean square (the
normalised estimation error squared, NEES, of the one along-track coordinate) is about 1 and
about 95 % of scans lie within two spreads. A mean NEES far above 1 is an overconfident
filter (it rejects GNSS fixes that disagree with it as outliers, the saw-tooth of a motion
noise that is too small); far below 1, an underconfident one. The odometry's drift is the
ICP's forward motion summed over the scans it constrains, against the distance the truth
travelled over the same scans.
"""

from __future__ import annotations

import numpy as np

from railseg.localization.trajectory import track_errors

#: share of a standard normal within two standard deviations
WITHIN_2_SIGMA = 0.9545


def consistency(
    est_xy: np.ndarray, gt_xy: np.ndarray, gt_yaw: np.ndarray, spread: np.ndarray
) -> dict[str, float]:
    """Mean NEES of the along-track error against ``spread`` (S,), the share of scans within
    two spreads (expected :data:`WITHIN_2_SIGMA`), and the median spread (m).

    Example::

        consistency(est[:, :2], gt[:, :2], gt_yaw, loop.spread)["nees_mean"]  # about 1
    """
    along = track_errors(est_xy, gt_xy, gt_yaw)[0]
    sigma = np.maximum(np.asarray(spread, np.float64), 1e-3)
    z = along / sigma
    ok = np.isfinite(z)
    if not ok.any():
        return {"nees_mean": float("nan"), "within_2_sigma": float("nan"), "spread_median_m": 0.0}
    return {
        "nees_mean": float(np.mean(z[ok] ** 2)),
        "within_2_sigma": float(np.mean(np.abs(z[ok]) <= 2.0)),
        "expected_within_2_sigma": WITHIN_2_SIGMA,
        "spread_median_m": float(np.median(sigma[ok])),
    }


def odometry_drift(dx: np.ndarray, gt_xy: np.ndarray) -> dict[str, float]:
    """The odometry's forward motion ``dx`` (S,; NaN where it constrained nothing) summed,
    against the truth's distance over the same scans: drift in % of the distance (signed: <
    0 is too little motion), the distance (m) and the share of scans the odometry held.

    Example::

        odometry_drift(loop.odom_dx, gt[:, :2])["drift_pct"]
    """
    dx = np.asarray(dx, np.float64)
    step = np.r_[np.nan, np.linalg.norm(np.diff(gt_xy, axis=0), axis=1)]
    ok = np.isfinite(dx) & np.isfinite(step)
    dist = float(step[ok].sum())
    drift = 100.0 * (float(dx[ok].sum()) - dist) / dist if dist > 0 else float("nan")
    held = float(ok[1:].mean()) if len(ok) > 1 else 0.0
    return {"drift_pct": drift, "distance_m": dist, "scans_held": held}
