"""Coarse height classification: ground / track-bed level and wire height bands from data.

The seed used the tile's median height and fixed national bands (6.0-6.7 m, > 6.7 m). Here
the bed level is local (a low quantile per cell, or pre-classified ground when present), and
heights are taken above the nearest track's rail top, so grades, embankments and cuttings do
not matter. The wire bands come from the height histogram of points above the tracks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.classical.config import CoarseConfig
from railseg.classical.tracks import Track, nearest_track
from railseg.features import GroundGrid, ground_grid

BED, BETWEEN, CONTACT, CATENARY, UNWANTED = range(5)


@dataclass
class Bands:
    """Height bands above rail top (m), estimated per tile."""

    contact: tuple[float, float]
    catenary: tuple[float, float]


def ground_level(xyz: np.ndarray, classification: np.ndarray, cfg: CoarseConfig) -> GroundGrid:
    """Local ground level; uses pre-classified ground (code 2) when a tile has enough of it."""
    ground = np.asarray(classification) == 2
    mask = ground if ground.mean() > 0.05 else None
    return ground_grid(xyz, cfg.cell, cfg.ground_quantile, cfg.max_ground_step, mask)


def heights_above_rails(xyz: np.ndarray, tracks: list[Track]) -> tuple[np.ndarray, np.ndarray]:
    """Height above the nearest track's rail top, and |lateral offset| from its axis."""
    _, _, lateral, z = nearest_track(tracks, xyz[:, :2])
    return xyz[:, 2] - z, np.abs(lateral)


def estimate_bands(xyz: np.ndarray, tracks: list[Track], cfg: CoarseConfig) -> Bands | None:
    """Contact and catenary bands from the histogram of heights above the tracks."""
    if not tracks:
        return None
    h, lat = heights_above_rails(xyz, tracks)
    sel = (lat < cfg.corridor) & (h > cfg.band_min) & (h < cfg.band_max)
    if sel.sum() < 20:
        return None
    edges = np.arange(cfg.band_min, cfg.band_max + 0.1, 0.1)
    hist = np.convolve(np.histogram(h[sel], edges)[0], np.ones(3), "same")
    peak = int(np.argmax(hist))
    lo_peak = peak
    for k in range(peak):  # the contact wire is the lowest strong peak
        local_max = hist[k] >= hist[max(k - 1, 0)] and hist[k] >= hist[k + 1]
        if local_max and hist[k] >= 0.5 * hist[peak]:
            lo_peak = k
            break
    c = edges[lo_peak] + 0.05
    return Bands(contact=(c - 0.35, c + 0.35), catenary=(c + 0.35, c + 2.5))


def coarse_classes(
    xyz: np.ndarray, tracks: list[Track], bands: Bands | None, cfg: CoarseConfig
) -> np.ndarray:
    """Per-point cluster (BED, BETWEEN, CONTACT, CATENARY, UNWANTED) relative to the tracks."""
    out = np.full(len(xyz), UNWANTED, np.uint8)
    if not tracks:
        return out
    h, lat = heights_above_rails(xyz, tracks)
    near = lat < cfg.corridor
    out[near & (h >= -0.5) & (h < 0.3)] = BED
    out[near & (h >= 0.3)] = BETWEEN
    if bands is not None:
        out[near & (h >= bands.contact[0]) & (h < bands.contact[1])] = CONTACT
        out[near & (h >= bands.catenary[0]) & (h < bands.catenary[1])] = CATENARY
    return out
