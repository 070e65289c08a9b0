"""The sweep of a trip's sensor: the azimuth of a frame's first column and the azimuth swept.

Deskewing (:func:`railseg.localization.odometry.deskew`, the landmark map's placing of
detections) needs the time of each column within a frame. A column at azimuth ``az`` (deg, +y
left) is seen at the fraction ``((start - az) mod 360) / sweep`` of the period (clockwise seen
from above). A trip folder may declare its sensor in ``trip.json`` under ``lidar``: either
``sweep_start_deg`` and ``sweep_deg`` themselves, or the synthetic generator's fields
``columns_per_rev`` and ``hfov_deg`` (a unit that counts columns per revolution starts each
frame behind and sweeps 360 degrees, whatever window it keeps; one that spreads its columns over
a window sweeps it from its left edge: start ``hfov / 2``, sweep ``hfov``). A setting left at
``null`` takes what the trip declares, else :data:`DEFAULT_SWEEP`, a 360-degree unit whose
frames start behind (Ouster OS1/OS2, the synthetic CLI's default os1-128).

A replay deskews only with a sweep it knows (:func:`choose_sweep`): the settings', the trip's,
or one measured from the scans (:func:`measure_sweep`: points following each other clockwise
over the full circle, the raw frames of a spinning unit). A scan covering
less of the circle, or stored in another order, cannot say when each point was taken (a
window swept in time, a spinning unit half hidden by the train, a raster, frames already
deskewed), so it is not deskewed, and the run summary says so.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg.errors import InputError

#: (first column azimuth, azimuth swept) in degrees when neither the settings nor the trip say
DEFAULT_SWEEP = (180.0, 360.0)


def column_fraction(xy: np.ndarray, start_deg: float, sweep_deg: float) -> np.ndarray:
    """Time of each point (N, >=2) as a fraction of the frame (0 first column, 1 its end)."""
    az = np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))
    return np.clip(((start_deg - az) % 360.0) / sweep_deg, 0.0, 1.0)


def _number(path: Path, lidar: dict, key: str) -> float:
    if key not in lidar:
        raise InputError(path, f"lidar.{key} is missing")
    try:
        v = float(lidar[key])
    except (TypeError, ValueError):
        raise InputError(path, f"lidar.{key} is not a number") from None
    if not math.isfinite(v):
        raise InputError(path, f"lidar.{key} is not finite")
    return v


def declared_sweep(trip_dir: Path | str) -> tuple[float, float] | None:
    """The sweep ``trip.json`` declares (module docstring), or None where it says nothing."""
    path = Path(trip_dir) / "trip.json"
    if not path.is_file():
        return None
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError(path, f"cannot read the trip's metadata ({type(exc).__name__})") from None
    lidar = meta.get("lidar") if isinstance(meta, dict) else None
    if not isinstance(lidar, dict):
        return None
    if "sweep_start_deg" in lidar or "sweep_deg" in lidar:
        start, sweep = _number(path, lidar, "sweep_start_deg"), _number(path, lidar, "sweep_deg")
    elif lidar.get("columns_per_rev") is True:
        return DEFAULT_SWEEP
    elif "hfov_deg" in lidar:
        sweep = _number(path, lidar, "hfov_deg")
        start = sweep / 2.0
    else:
        return None
    if not 0.0 < sweep <= 360.0:
        raise InputError(path, f"the lidar's sweep must be in (0, 360] degrees (got {sweep:g})")
    return start, sweep


def resolve_sweep(
    start_deg: float | None, sweep_deg: float | None, trip_dir: Path | str | None
) -> tuple[float, float]:
    """(start, sweep) in degrees: the settings where given, else the trip's, else the default."""
    declared = None
    if trip_dir is not None and (start_deg is None or sweep_deg is None):
        declared = declared_sweep(trip_dir)
    base = declared or DEFAULT_SWEEP
    return (
        base[0] if start_deg is None else float(start_deg),
        base[1] if sweep_deg is None else float(sweep_deg),
    )


#: measured coverage (deg) from which a frame is taken for a full circle
FULL_CIRCLE_DEG = 330.0
#: share of the small steps from point to point, in file order, that go clockwise
COLUMN_ORDER = 0.8
#: steps (deg) counted: from one point to the next of the same column or ring
NEAR_STEP_DEG = 30.0
#: degrees by which the scans may cover less than a declared sweep before the summary says so
SHORT_COVER_DEG = 30.0
#: points of a run of the file (a column of up to 128 beams, or a stretch of a ring)
RUN_POINTS = 128


def measure_sweep(scan: np.ndarray, min_points: int = 200) -> tuple[float, float] | None:
    """:data:`DEFAULT_SWEEP` for a frame (N, >=2) whose points cover the full circle and
    follow each other clockwise (column by column or ring by ring, as a spinning unit
    stores a raw frame); None where the points do not show that (fewer than ``min_points``
    beyond 1 m, less than :data:`FULL_CIRCLE_DEG` covered, or another order). Where a full
    circle's frame starts cannot be seen in the points (its end meets its start), so it is
    taken to start behind, as :data:`DEFAULT_SWEEP` does."""
    az = _azimuths(scan)
    if len(az) < min_points:
        return None
    bins = np.floor(az + 180.0).astype(np.int64) % 360
    if len(np.unique(bins)) < FULL_CIRCLE_DEG:
        return None
    # point to point (a ring's order), and run to run (a column's points share an azimuth, a
    # unit's beams may sit a little left and right of it): the runs' commonest 1-degree bin
    runs = np.array_split(bins, max(len(bins) // RUN_POINTS, 2))
    modes = np.array([np.bincount(r, minlength=360).argmax() for r in runs], np.float64)
    if not (_clockwise(az) or _clockwise(modes)):
        return None
    return DEFAULT_SWEEP


def coverage(scan: np.ndarray) -> int:
    """Degrees of azimuth (1-degree bins) that hold a point of ``scan`` (N, >=2) beyond 1 m.

    Example::

        coverage(trip.scan(0))  # 360 for a spinning unit, about 120 for a 120-degree window
    """
    bins = np.floor(_azimuths(scan) + 180.0).astype(np.int64) % 360
    return len(np.unique(bins))


def _azimuths(scan: np.ndarray) -> np.ndarray:
    """Azimuth (deg, +y left) of each point of ``scan`` (N, >=2) beyond 1 m, in file order."""
    xy = np.asarray(scan[:, :2], np.float64)
    xy = xy[np.hypot(xy[:, 0], xy[:, 1]) > 1.0]
    return np.degrees(np.arctan2(xy[:, 1], xy[:, 0]))


def _clockwise(az: np.ndarray) -> bool:
    """Whether most of the azimuth travelled between neighbours in ``az`` (deg) is clockwise."""
    step = (np.diff(az) + 180.0) % 360.0 - 180.0  # the shorter way round, + counter-clockwise
    step = step[np.abs(step) < NEAR_STEP_DEG]
    moved = np.abs(step).sum()
    return bool(moved > 0 and -step[step < 0].sum() >= COLUMN_ORDER * moved)


@dataclass(frozen=True)
class SweepChoice:
    """The sweep a replay deskews with, where it came from, and whether it deskews at all."""

    start_deg: float
    sweep_deg: float
    deskew: bool
    source: str  # "settings", "trip.json", "measured from the scans", or why not deskewed


def choose_sweep(
    start_deg: float | None,
    sweep_deg: float | None,
    trip_dir: Path | str | None,
    scans: Iterable[np.ndarray],
    deskew: bool = True,
) -> SweepChoice:
    """The settings' sweep where both are given, else the trip's (``trip.json``), else one
    measured on the first of ``scans`` that shows one (:func:`measure_sweep`), else none: no
    deskew (module docstring). ``deskew`` False (the setting) stays False.

    Example::

        choose_sweep(None, None, "trip/", [trip.scan(0), trip.scan(1)]).source
    """
    if not deskew:
        start, sweep = resolve_sweep(start_deg, sweep_deg, trip_dir)
        return SweepChoice(start, sweep, False, "deskew off in the settings")
    if start_deg is not None and sweep_deg is not None:
        return SweepChoice(float(start_deg), float(sweep_deg), True, "settings")
    declared = declared_sweep(trip_dir) if trip_dir is not None else None
    if declared is not None:
        start, sweep = resolve_sweep(start_deg, sweep_deg, trip_dir)
        seen = next((coverage(s) for s in scans if len(s)), sweep)
        short = f" (the scans cover {seen:g}° of it)" if seen < sweep - SHORT_COVER_DEG else ""
        return SweepChoice(start, sweep, True, "trip.json" + short)
    for scan in scans:
        if (got := measure_sweep(scan)) is not None:
            start = got[0] if start_deg is None else float(start_deg)
            return SweepChoice(
                start,
                got[1] if sweep_deg is None else float(sweep_deg),
                True,
                "measured from the scans",
            )
    start, sweep = resolve_sweep(start_deg, sweep_deg, None)
    why = "not declared, and the scans show no full clockwise sweep: not deskewed"
    return SweepChoice(start, sweep, False, why)
