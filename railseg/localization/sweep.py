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
"""

from __future__ import annotations

import json
import math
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
