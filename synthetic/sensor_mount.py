"""How the sensor sits on the train: height above rail top and pitch.

The train frame is x ahead along the track, y left, z up (the roll and grade of the track
included, :class:`synthetic.route.Trajectory`). A pitched unit is turned about the train's y
axis by ``pitch_deg`` (positive: nose up, its x axis rises ahead); the scan is written in the
unit's own tilted frame, as a real unit reports it, and ``poses.txt`` is the pose of that
frame (:class:`MountedTrajectory`), so a level ground seen by a unit pitched down by p degrees
rises ahead by p degrees in its scans. The pitch turns about the sensor's origin: positions,
and the GNSS truth with them, do not change.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from synthetic.limits import Range, SettingError
from synthetic.route import Trajectory

#: Ranges of the mounting options (``--sensor-height-m``, ``--sensor-pitch-deg``).
MOUNT_RANGES: dict[str, Range] = {
    "sensor-height-m": Range(1.5, 5.0, "m"),
    "sensor-pitch-deg": Range(-20.0, 20.0, "°"),
}


def check_mount(name: str, value: float | None, label: str | None = None) -> None:
    """Raise :class:`synthetic.limits.SettingError` unless ``value`` lies in ``MOUNT_RANGES``."""
    if value is None:
        return
    r, label = MOUNT_RANGES[name], label or f"--{name}"
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SettingError(f"{label} must be a number {r.text()} (got {value!r})") from None
    if not (math.isfinite(v) and r.lo <= v <= r.hi):
        raise SettingError(f"{label} must be {r.text()} (got {value:g})")


def mount_rotation(pitch_deg: float) -> np.ndarray:
    """Sensor-to-train rotation (3, 3) of a unit pitched by ``pitch_deg`` (nose up positive)."""
    p = math.radians(pitch_deg)
    c, s = math.cos(p), math.sin(p)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def to_train(dirs: np.ndarray, pitch_deg: float) -> np.ndarray:
    """Sensor-frame vectors (N, 3) in the train frame (unchanged without pitch)."""
    if not pitch_deg:
        return dirs
    return dirs @ mount_rotation(pitch_deg).T


@dataclass
class MountedTrajectory(Trajectory):
    """:class:`synthetic.route.Trajectory` of a pitched unit: poses of its tilted frame."""

    pitch_deg: float = 0.0

    def poses(self, t: np.ndarray | float) -> np.ndarray:
        out = super().poses(t)
        if self.pitch_deg:
            out[:, :3, :3] = out[:, :3, :3] @ mount_rotation(self.pitch_deg)
        return out


def mounted(traj: Trajectory, pitch_deg: float) -> Trajectory:
    """``traj`` for a unit pitched by ``pitch_deg`` (``traj`` itself when level)."""
    if not pitch_deg:
        return traj
    base = {f.name: getattr(traj, f.name) for f in fields(traj) if f.name != "pitch_deg"}
    return MountedTrajectory(**base, pitch_deg=float(pitch_deg))
