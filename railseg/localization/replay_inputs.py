"""What a replay runs on: the trip (with or without ``gnss.csv``), the GNSS fixes it gives the
filter, where the filter starts, and the truth it is scored against.

``railseg replay --gnss all`` (the default) gives the filter every good fix as it falls due;
``--gnss first`` gives it the first good fix only, as seed 001 does (the filter starts there and
localizes from the odometry and the map's poles after it). ``--start LAT,LON`` (WGS84 degrees)
is a start given by hand, projected into the trip's ``frame.json``, with the std
``measure.start_std_m``: for a trip without GNSS, or in place of the first fix. The truth is
``poses.txt``, else GNSS matched to the map (seed IV-A); with neither there is nothing to score
against. A problem is a one-line :class:`~railseg.errors.InputError`.

Without a second fix the start speed is the LiDAR's (:func:`lidar_speed`): a train that starts
at speed would otherwise give ICP a guess of zero, and ICP would stay there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError
from railseg.localization.config import LocalizationConfig
from railseg.localization.filterloop import due_fixes
from railseg.localization.fix_checks import check_fixes, check_fixes_inside, check_near
from railseg.localization.frame import read_frame
from railseg.localization.groundtruth import ground_truth_from_gnss
from railseg.localization.odometry import OdometryConfig, above_ground
from railseg.localization.plane_shift import PlaneCost, thin
from railseg.localization.railmap import RailMap
from railseg.localization.trajectory import poses_to_xyz_yaw
from railseg.localization.trip_io import (
    GnssFixes,
    Trip,
    read_trip,
    scan_files,
    scan_poses,
    scan_times,
)

#: the ``--gnss`` settings: every good fix, or the first good one only
GNSS_MODES = ("all", "first")

#: fixes as (t (F,), xy (F, 2), std (F,))
Fixes = tuple[np.ndarray, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class GnssUse:
    """Which fixes the filter is given (``mode``: all or first) and a start by hand (lat, lon
    in degrees) or None (the first good fix)."""

    mode: str = "all"
    start: tuple[float, float] | None = None


def parse_start(text: str) -> tuple[float, float]:
    """``LAT,LON`` in WGS84 degrees as (lat, lon); a one-line InputError otherwise."""
    parts = str(text).split(",")
    try:
        lat, lon = (float(v) for v in parts) if len(parts) == 2 else (math.nan, None)
    except ValueError:
        lat, lon = math.nan, None
    if lon is None or not (math.isfinite(lat) and math.isfinite(lon)):
        raise InputError("--start", f"give LAT,LON in degrees, e.g. 60.17,24.94 (got {text!r})")
    if abs(lat) > 90 or abs(lon) > 180:
        raise InputError("--start", f"latitude within ±90 and longitude within ±180 (got {text!r})")
    return lat, lon


def gnss_use(mode: str, start: tuple[float, float] | str | None) -> GnssUse:
    """A checked :class:`GnssUse` (``start`` as (lat, lon) or ``"LAT,LON"``)."""
    if mode not in GNSS_MODES:
        raise InputError("--gnss", f"unknown --gnss {mode!r}; use all or first")
    if start is not None:
        start = parse_start(start if isinstance(start, str) else ",".join(map(str, start)))
    return GnssUse(mode, start)


def read_replay_trip(root: Path, map_path: Path | None, use: GnssUse) -> Trip:
    """:func:`~railseg.localization.trip_io.read_trip`; a trip without ``gnss.csv`` only with
    ``--gnss first --start`` (then with no fixes)."""
    gnss = root / "gnss.csv"
    if not root.is_dir() or gnss.exists():
        return read_trip(root, map_path)
    if use.mode == "all":
        raise InputError(
            gnss,
            "GNSS file not found (--gnss all feeds every fix; a trip without "
            "GNSS needs --gnss first --start LAT,LON)",
        )
    if use.start is None:
        raise InputError(
            gnss, "GNSS file not found: --gnss first on a trip without GNSS needs --start LAT,LON"
        )
    scans = scan_files(root)
    times = scan_times(root / "times.txt", len(scans))
    poses = scan_poses(root / "poses.txt", len(scans))
    if not (root / "frame.json").is_file():
        raise InputError(
            root / "frame.json", "frame.json is missing (CRS and origin of the local frame)"
        )
    frame = read_frame(root / "frame.json")
    mp = Path(map_path) if map_path is not None else root / "map.osm"
    if not mp.is_file():
        raise InputError(mp, "map not found")
    if mp.stat().st_size == 0:
        raise InputError(mp, "map is empty")
    e = np.zeros(0)
    return Trip(
        root, scans, times, poses, GnssFixes(e, np.zeros((0, 2)), e, e, str(gnss)), frame, mp
    )


def hand_start(trip: Trip, cfg: LocalizationConfig, use: GnssUse) -> Fixes | None:
    """The start by hand as one fix at the first scan's time with ``measure.start_std_m``
    (the filter starts there, whatever ``measure.gnss_max_std_m``), or None."""
    if use.start is None:
        return None
    lat, lon = use.start
    xy = trip.frame.to_local(np.array([lon]), np.array([lat]))
    return np.array([trip.times[0]]), xy, np.array([cfg.measure.start_std_m])


def given_fixes(trip: Trip, rmap: RailMap, cfg: LocalizationConfig, use: GnssUse) -> Fixes:
    """The good fixes the filter is given (the first one for ``first``), or the start by hand
    for ``first`` with ``--start`` or where there is no good fix. The good fixes are checked
    against the map as for ``all`` (:func:`~railseg.localization.fix_checks.check_fixes`:
    none of the first ten inside it, or the first beyond ``railmap.near_m`` of every rail, is
    an InputError), and so is a start by hand."""
    g, hand = trip.gnss, hand_start(trip, cfg, use)
    good = g.std <= cfg.measure.gnss_max_std_m
    fixes: Fixes = g.t[good], g.xy[good], g.std[good]
    if hand is not None:
        check_start(rmap, hand[1])
        if use.mode == "first" or not len(fixes[0]):
            return hand
    elif not len(fixes[0]):
        hint = "; give --start LAT,LON" if use.mode == "first" else ""
        raise InputError(trip.root / "gnss.csv", f"no good GNSS fix to start from{hint}")
    check_fixes(rmap, fixes[1], g.source)
    return fixes if use.mode == "all" else (fixes[0][:1], fixes[1][:1], fixes[2][:1])


def check_start(rmap: RailMap, xy: np.ndarray) -> None:
    """A start by hand (1, 2) outside the map, or beyond ``railmap.near_m`` of every rail: a
    one-line InputError naming ``--start``."""
    x, y = xy[0]
    try:
        check_fixes_inside(rmap, xy, "--start")
    except InputError:
        raise InputError(
            "--start",
            f"({x:.1f}, {y:.1f}) local lies outside the map (latitude and longitude swapped?)",
        ) from None
    try:
        check_near(rmap, xy)
    except InputError as exc:
        raise InputError("--start", exc.problem) from None


def fed_rows(trip: Trip, max_std: float, use: GnssUse) -> tuple[np.ndarray, np.ndarray]:
    """(rows (F, 5) t, x, y, std, z of the fixes given to the filter, due (S,) per scan the end
    of those due by it; :func:`~railseg.localization.filterloop.due_fixes`): every fix for
    ``all``, the first good one for ``first`` (none with a start by hand)."""
    g = trip.gnss
    rows = np.column_stack([g.t, g.xy, g.std, g.z])
    good = g.std <= max_std
    if use.mode == "first":
        rows = rows[good][: 0 if use.start is not None else 1]
        good = good[good][: len(rows)]
    if not good.any():
        return rows, np.zeros(len(trip), np.int64)
    return rows, due_fixes(trip.times, rows[:, 0], good)


def altitude(times: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(S,) the estimate's altitude: the given fixes' interpolated (constant with one), 0 (the
    frame origin's) with none."""
    if not len(rows):
        return np.zeros(len(times))
    return np.interp(times, rows[:, 0], rows[:, 4])


def start_metrics(use: GnssUse, hand: Fixes | None, fixes: Fixes) -> dict:
    """metrics.json's ``gnss`` (all or first) and ``start`` (from the first good fix or
    ``--start``, local xy and std)."""
    src, (_, xy, std) = ("--start", hand) if hand is not None else ("first good fix", fixes)
    start = {"from": src, "xy": [float(v) for v in xy[0]], "std_m": float(std[0])}
    return {"gnss": use.mode, "start": start}


def _cloud(scan: np.ndarray, cfg: OdometryConfig, voxel: float = 0.3) -> np.ndarray:
    """The points ICP uses (within range, above the ground), one per ``voxel`` (m)."""
    xyz = scan[:, :3].astype(np.float64)
    r = np.hypot(xyz[:, 0], xyz[:, 1])
    return thin(above_ground(xyz[(r >= cfg.min_range_m) & (r <= cfg.max_range_m)], cfg), voxel)


def lidar_speed(trip: Trip, cfg: OdometryConfig, period: float, most: float = 60.0) -> float:
    """The start speed (m/s, 0 to ``most``) from the first two scans (:func:`scan_speed`); 0
    for a trip of one scan."""
    if len(trip) < 2:
        return 0.0
    return scan_speed(trip.scan(0), trip.scan(1), cfg, period, most)


def scan_speed(
    first: np.ndarray, second: np.ndarray, cfg: OdometryConfig, period: float, most: float = 60.0
) -> float:
    """The speed (m/s, 0 to ``most``) between two consecutive scans: the shift forward that
    lays the second's points onto the first's surfaces best (mean point-to-plane distance to
    the nearest point, capped at 1 m, 1 m where none is within it; 0.1 m steps, then 0.01 m),
    over the period. 0 where either scan is empty. Point to plane: a surface that does not
    change along the track (ballast, a cutting wall) costs the same at every shift, where a
    point-to-point cost preferred no shift at all on a fixed beam pattern (0 m/s at 38 m/s on
    a 120-degree unit; 36.1 with this cost).

    Example::

        scan_speed(scan0, scan1, OdometryConfig(), 0.1)  # 36.5 for a train at 131 km/h
    """
    a, b = _cloud(first, cfg), _cloud(second, cfg)
    if not len(a) or not len(b):
        return 0.0
    plane = PlaneCost(a)

    def cost(d: float) -> float:
        return plane(b + (d, 0.0, 0.0))

    def best(shifts: np.ndarray) -> float:
        return float(shifts[int(np.argmin([cost(d) for d in shifts]))])

    d = best(np.arange(0.0, most * period + 1e-9, 0.1))
    return best(np.arange(max(d - 0.1, 0.0), d + 0.1 + 1e-9, 0.01)) / period


def truth_of(
    trip: Trip, rmap: RailMap, cfg: LocalizationConfig
) -> tuple[np.ndarray, np.ndarray, str]:
    """(xyz (S, 3), yaw (S,), source): poses.txt, else GNSS matched to the map (seed IV-A)."""
    if trip.poses is not None:
        xyz, yaw = poses_to_xyz_yaw(trip.poses)
        return xyz, yaw, "poses.txt"
    if not len(trip.gnss.t):
        raise InputError(
            trip.root, "nothing to score against: the trip has neither poses.txt nor gnss.csv"
        )
    gt = ground_truth_from_gnss(rmap, trip.gnss, trip.times, cfg.groundtruth)
    return np.column_stack([gt.xy, gt.z]), gt.heading, "gnss matched to the map"
