"""The robust classical pipeline: tracks and rails → corridor → wires → masts → labels.

Tracks are detected once (:func:`~railseg.classical.rails.detect_tracks`), their
:class:`~railseg.classical.corridor.Corridor` is built once, and each stage gets it with its own
config section. A later stage never relabels an earlier stage's points.

With ``own`` (a tile followed by its neighbours' points as context), every stage still sees
all points, but the rails are labelled, and probabilities made, for the first ``own`` only:
the context's labels are never written, and no later stage reads a rail label (masts start
``mast.min_height`` above the rails, wires higher still).
"""

from __future__ import annotations

import numpy as np

from railseg import classes
from railseg.classical.config import ClassicalConfig
from railseg.classical.corridor import Corridor
from railseg.classical.gauge import check_gauge
from railseg.classical.labels import assign, to_probs
from railseg.classical.masts import segment_masts
from railseg.classical.rails import detect_tracks, label_rails
from railseg.classical.tracks import Track
from railseg.classical.wires import segment_wires


def run_stages(
    xyz: np.ndarray, cfg: ClassicalConfig, own: int | None = None
) -> tuple[np.ndarray, np.ndarray, list[Track]]:
    """Indices (N,) uint8, confidence (N,) float32 and the tracks found (no rail labels past
    the first ``own`` points, when given)."""
    n = len(xyz)
    indices = np.zeros(n, np.uint8)
    conf = np.ones(n, np.float32)
    tracks = detect_tracks(xyz, cfg.rails)
    if not tracks:
        return indices, conf, tracks
    check_gauge(tracks, cfg.rails)
    corridor = Corridor.build(xyz, tracks)
    rail, rail_conf = label_rails(xyz, corridor, cfg.rails, own)
    assign(indices, conf, rail, classes.RAIL, rail_conf)
    contact, catenary, wconf = segment_wires(xyz, corridor, cfg.contact, cfg.catenary)
    assign(indices, conf, contact, classes.CONTACT_WIRE, wconf)
    assign(indices, conf, catenary, classes.CATENARY_WIRE, wconf)
    mast, mconf, _ = segment_masts(xyz, corridor, indices.copy(), cfg.mast)
    assign(indices, conf, mast, classes.MAST, mconf)
    return indices, conf, tracks


def classify_robust(
    xyz: np.ndarray,
    cfg: ClassicalConfig,
    own: int | None = None,
    tracks: list[Track] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point training indices and (N, K) probabilities (the pseudo-labels); of the first
    ``own`` points only, when given (the rest is context). ``tracks`` receives the tracks."""
    indices, conf, found = run_stages(np.asarray(xyz), cfg, own)
    if tracks is not None:
        tracks.extend(found)
    return indices[:own], to_probs(indices[:own], conf[:own])
