"""The robust classical pipeline: ground → tracks and rails → wires → masts → labels + confidence.

The wire and mast stages live in :mod:`railseg.classical.wires` and
:mod:`railseg.classical.masts` (signatures in :mod:`railseg.classical.tracks`).
"""

from __future__ import annotations

import numpy as np

from railseg import classes
from railseg.classical.coarse import ground_level
from railseg.classical.config import ClassicalConfig
from railseg.classical.masts import segment_masts
from railseg.classical.rails import detect_tracks, label_rails
from railseg.classical.tracks import Corridor, Track
from railseg.classical.wires import segment_wires


def to_probs(indices: np.ndarray, confidence: np.ndarray) -> np.ndarray:
    """(N, K) soft scores: the assigned class gets its confidence, the rest goes to "other"."""
    n = len(indices)
    probs = np.zeros((n, classes.NUM_CLASSES), np.float32)
    conf = np.where(indices == classes.OTHER, 1.0, np.clip(confidence, 0.0, 1.0))
    probs[np.arange(n), indices] = conf
    probs[:, classes.OTHER] += np.where(indices == classes.OTHER, 0.0, 1.0 - conf)
    return probs


class LazyGround:
    """The coarse ground level as the wire stage's ``ground_z``, computed on its first call."""

    def __init__(self, xyz: np.ndarray, classification: np.ndarray, cfg: ClassicalConfig):
        self._args, self._grid = (xyz, classification, cfg.coarse), None

    def __call__(self, xy: np.ndarray) -> np.ndarray:
        if self._grid is None:
            self._grid = ground_level(*self._args)
        return self._grid(xy)


#: Height band (m above rail top) and reach (m from the axis) that can hold rail points.
RAIL_BAND, RAIL_REACH = 3.0, 3.5


def run_stages(
    xyz: np.ndarray, classification: np.ndarray, cfg: ClassicalConfig
) -> tuple[np.ndarray, np.ndarray, list[Track]]:
    """Indices (N,) uint8, confidence (N,) float32 and the tracks found."""
    n = len(xyz)
    indices = np.zeros(n, np.uint8)
    conf = np.ones(n, np.float32)
    tracks = detect_tracks(xyz, cfg.rails)
    if not tracks:
        return indices, conf, tracks
    corridor = Corridor.of(xyz, tracks)  # shared by the rail, wire and mast stages
    pool = corridor.near(RAIL_REACH, -RAIL_BAND, RAIL_BAND)
    rail, rail_conf = label_rails(xyz, tracks, cfg.rails, pool)
    indices[rail], conf[rail] = classes.RAIL, rail_conf[rail]
    ground = LazyGround(xyz, classification, cfg)
    contact, catenary, wconf = segment_wires(xyz, tracks, ground, cfg, corridor=corridor)
    for mask, k in ((contact, classes.CONTACT_WIRE), (catenary, classes.CATENARY_WIRE)):
        m = np.asarray(mask, bool) & (indices == classes.OTHER)
        indices[m], conf[m] = k, np.asarray(wconf)[m]
    mast, mconf, _ = segment_masts(xyz, tracks, indices.copy(), cfg, corridor=corridor)
    m = np.asarray(mast, bool) & (indices == classes.OTHER)
    indices[m], conf[m] = classes.MAST, np.asarray(mconf)[m]
    return indices, conf, tracks


def classify_robust(
    xyz: np.ndarray, classification: np.ndarray, cfg: ClassicalConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point training indices and (N, K) probabilities (the pseudo-labels)."""
    indices, conf, _ = run_stages(np.asarray(xyz), classification, cfg)
    return indices, to_probs(indices, conf)
