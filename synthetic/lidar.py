"""The train-LiDAR sensor model: its settings and the beam pattern (elevations, column azimuths).

Presets fill :class:`LidarConfig` from datasheets (:mod:`synthetic.sensors`); the scene is cast
with these rays by :class:`synthetic.lidar_scene.LidarScene`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel


class LidarConfig(BaseModel):
    """Sensor model; the defaults are the ``generic`` sensor (seed 001's: 64 even beams over
    -25..+15 deg, 1024 columns over a 120 deg window); presets come from
    :func:`synthetic.sensors.preset_fields`."""

    sensor: str = "generic"
    channels: int = 64
    columns: int = 1024  # over the window, or per revolution if columns_per_rev
    columns_per_rev: bool = False
    hfov_deg: float = 120.0  # azimuth window centred ahead
    vfov_deg: tuple[float, float] = (-25.0, 15.0)
    elevations_deg: tuple[float, ...] | None = None  # beam table (top first); None: even
    rate_hz: float = 10.0
    min_range_m: float = 1.0
    max_range_m: float = 200.0
    range_10pct_m: float = 120.0  # 10 % target detected with probability 0.9
    range_noise_m: float = 0.02  # 1 sigma, strong echo
    noise_weak_m: float = 0.02  # 1 sigma at the detection limit
    dropout: float = 0.002  # extra random missing returns
    beam_gain_sigma: float = 0.1  # per-beam sensitivity spread
    beam_seed: int = 0
    divergence_mrad: float = 3.0
    wire_radius_m: float = 0.1
    dual: str = ""  # what the unit's dual mode reports: "", "second" or "last"
    dual_returns: bool = False
    motion_distortion: bool = True
    deskewed: bool = False
    ego: Literal["label", "mask", "none"] = "label"
    ego_ahead_m: float = 0.3  # own train's roof reaches this far ahead of the sensor
    ego_mount_m: float = 0.4  # sensor above the roof
    ego_half_width_m: float = 1.45
    ego_length_m: float = 20.0
    height_m: float = 3.8  # sensor above rail top
    # written to trip.json only where they differ from these defaults (record()):
    pattern: Literal["grid", "rosette"] = "grid"  # rosette: synthetic.sensor_patterns
    mount: Literal["roof", "front"] = "roof"  # what of the own train it sees (ego_boxes)
    ego_behind_m: float = 1.0  # front mount: the cab face this far behind the sensor
    pitch_deg: float = 0.0  # nose up positive; the scan is written in the tilted frame
    intensity_convention: Literal["float", "uint8", "uint16", "reflectivity", "raw"] = "float"


#: Fields trip.json records only where they are not the default (older trips stay the same).
OPTIONAL_FIELDS = ("pattern", "mount", "ego_behind_m", "pitch_deg", "intensity_convention")


def record(cfg: LidarConfig) -> dict:
    """The sensor as trip.json records it: every field, those of :data:`OPTIONAL_FIELDS` only
    where they differ from the default (absent: a level roof unit, a grid, 0-1 intensity)."""
    out = cfg.model_dump()
    for k in OPTIONAL_FIELDS:
        if out[k] == LidarConfig.model_fields[k].default:
            del out[k]
    return out


def elevations(cfg: LidarConfig) -> np.ndarray:
    """Beam elevations (degrees), top beam first."""
    if cfg.elevations_deg is not None:
        return np.asarray(cfg.elevations_deg, np.float64)
    return np.linspace(cfg.vfov_deg[1], cfg.vfov_deg[0], cfg.channels)


def column_azimuths(cfg: LidarConfig) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth (radians, +y left) of each cast column and its time as a fraction of the sweep.

    Per revolution, columns run clockwise seen from above, from behind over the left and the
    front to the right; the window keeps those within ``hfov_deg / 2`` of straight ahead.
    A rosette's columns are its time steps: their times are those of the window's columns.
    """
    n = cfg.columns
    if not cfg.columns_per_rev:
        return np.radians(np.linspace(cfg.hfov_deg / 2, -cfg.hfov_deg / 2, n)), np.arange(n) / n
    j = np.arange(n)
    az = np.pi - 2 * np.pi * (j + 0.5) / n
    keep = np.abs(az) <= np.radians(cfg.hfov_deg) / 2 + 1e-12
    keep[np.argmin(np.abs(az))] = True  # a window narrower than a column keeps one
    return az[keep], j[keep] / n


def ray_directions(cfg: LidarConfig, index: int = 0) -> np.ndarray:
    """Unit ray directions (channels * columns, 3) in the sensor frame, row-major, top row first;
    a rosette's differ from scan to scan (``index``, :mod:`synthetic.sensor_patterns`)."""
    if cfg.pattern == "rosette":
        from synthetic.sensor_patterns import rosette_directions

        return rosette_directions(cfg, index)
    el = np.radians(elevations(cfg))
    az = column_azimuths(cfg)[0]
    e, a = np.meshgrid(el, az, indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1).reshape(-1, 3)
