"""The figures of a replay: trajectory errors, correct track, timing; and a rich table.

A scan is *on the correct
track* when its estimate lies on an edge of the same OSM way as the truth's nearest edge, or
when the truth lies within ``track_tolerance_m`` of the estimate's edge (switch zones, where
legs of different ways run side by side).
"""

from __future__ import annotations

import numpy as np

from railseg.localization.consistency import consistency, odometry_drift
from railseg.localization.railmap import RailMap
from railseg.localization.trajectory import EvaluationConfig, trajectory_metrics
from railseg.localization.trip_io import Trip


def on_track(rmap: RailMap, est_edge: np.ndarray, gt_xy: np.ndarray, tol: float) -> np.ndarray:
    """Per scan: the estimate is on the truth's track (module docstring)."""
    te, _, _, _ = rmap.nearest(gt_xy)
    way = np.array([e.way_id for e in rmap.edges])
    ok = way[est_edge] == way[te]
    for k in np.flatnonzero(~ok):
        ok[k] = rmap.project_onto(gt_xy[k], int(est_edge[k]))[1] <= tol
    return ok


def score(
    trip: Trip,
    rmap: RailMap,
    xyz: np.ndarray,
    edges: np.ndarray,
    truth: tuple[np.ndarray, np.ndarray, str],
    timing: dict[str, float],
    clock: tuple[float, float],
    period: float,
    counts: dict[str, int],
    cfg: EvaluationConfig | None = None,
    spread: np.ndarray | None = None,
    odom_dx: np.ndarray | None = None,
) -> dict:
    """metrics.json: errors along the track, correct track, timing per scan (wall), real-time
    factor by wall clock and by CPU time (``clock`` = (wall, cpu) seconds of the loop); with
    the filter's ``spread`` and the odometry's ``odom_dx`` per scan, the filter's consistency
    and the odometry's drift (:mod:`railseg.localization.consistency`)."""
    cfg = cfg or EvaluationConfig()
    s = len(xyz)
    span = float(trip.times[-1] - trip.times[0]) + period
    out: dict = {
        "counts": counts,
        "duration_s": span,
        "time_per_scan_s": {k: v / max(s, 1) for k, v in timing.items()},
        "wall_s": clock[0],
        "cpu_s": clock[1],
        "real_time_factor": span / clock[0] if clock[0] > 0 else None,
        "real_time_factor_cpu": span / clock[1] if clock[1] > 0 else None,
    }
    gt_xyz, gt_yaw, source = truth
    out["truth"] = source
    out |= trajectory_metrics(xyz, gt_xyz, gt_yaw)
    ok = on_track(rmap, edges, gt_xyz[:, :2], cfg.track_tolerance_m)
    out["on_correct_track"] = float(ok.mean())
    out["length_m"] = float(np.linalg.norm(np.diff(gt_xyz[:, :2], axis=0), axis=1).sum())
    err = np.linalg.norm(xyz[:, :2] - gt_xyz[:, :2], axis=1)
    out["max_error_m"] = float(err.max())
    if spread is not None:
        out["consistency"] = consistency(xyz[:, :2], gt_xyz[:, :2], gt_yaw, spread)
    if odom_dx is not None:
        out["odometry"] = odometry_drift(odom_dx, gt_xyz[:, :2])
    return out


def summary_table(metrics: dict) -> object:
    """A rich Table of a replay's figures (Table I layout)."""
    from rich.table import Table

    t = Table(title="replay")
    t.add_column("figure")
    t.add_column("value", justify="right")
    for key, name in (
        ("ate_along", "ATE along"),
        ("rte_along", "RTE along"),
        ("cross_track", "cross-track"),
    ):
        m = metrics[key]
        t.add_row(
            f"{name} rmse/mean/median/std (m)",
            f"{m['rmse']:.2f} / {m['mean']:.2f} / {m['median']:.2f} / {m['std']:.2f}",
        )
    t.add_row("on the correct track", f"{100 * metrics['on_correct_track']:.1f} %")
    if sw := metrics.get("sweep"):
        start, sweep = metrics["sweep_deg"]
        said = f"{sweep:g}° from {start:g}°, {sw['source']}" if sw["deskew"] else sw["source"]
        t.add_row("deskew", said)
    t.add_row("length (m)", f"{metrics['length_m']:.0f}")
    if c := metrics.get("consistency"):
        t.add_row("NEES along (consistent: about 1)", f"{c['nees_mean']:.2f}")
        t.add_row("within 2 spreads (expected 95 %)", f"{100 * c['within_2_sigma']:.1f} %")
    if o := metrics.get("odometry"):
        t.add_row("odometry drift (% of distance)", f"{o['drift_pct']:+.2f} %")
    for k, v in metrics["time_per_scan_s"].items():
        t.add_row(f"{k} per scan (ms)", f"{1000 * v:.1f}")
    rtf = metrics["real_time_factor"]
    t.add_row("real-time factor (wall)", "-" if rtf is None else f"{rtf:.2f}")
    rtc = metrics.get("real_time_factor_cpu")
    t.add_row("real-time factor (CPU time)", "-" if rtc is None else f"{rtc:.2f}")
    for k, v in metrics["counts"].items():
        t.add_row(k.replace("_", " "), str(v))
    return t
