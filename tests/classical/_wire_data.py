"""Small synthetic ALS tiles (60 m) for the wire and mast tests, generated once per session."""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass

import numpy as np

from railseg.classical.corridor import Corridor
from railseg.classical.tracks import Track, tracks_from_truth

SIZE = 60.0
#: The stage tests run on a fixed-wing survey without sensor errors, so that a failure points at
#: the stage's logic; the realistic figures come from bench/quality/classical.py.
CLEAN = {"survey": "fixed-wing", "ideal": True}
#: ... and without turnouts, parked trains or catenary overlaps (tested in tests/synthetic).
PLAIN = {"turnouts": 0, "parked_trains": 0, "overlap_prob": 0.0, "railway_bridge": False}


@dataclass
class WireTile:
    xyz: np.ndarray  # local coordinates (json origin subtracted)
    codes: np.ndarray  # truth LAS codes
    instance: np.ndarray
    meta: dict
    tracks: list[Track]

    def corridor(self, xyz: np.ndarray | None = None) -> Corridor:
        """The corridor of the truth tracks over ``xyz`` (default: the tile's points)."""
        return Corridor.build(self.xyz if xyz is None else xyz, self.tracks)


@functools.lru_cache(maxsize=8)
def wire_tile(seed: int = 5, n_tracks: int = 2, **overrides) -> WireTile:
    """One truth tile from ``synthetic.tiles.make_tile`` (no file I/O)."""
    from synthetic.tiles import _json_default, make_tile

    scene = {"electrified": True, "electrified_fraction": 1.0, **PLAIN, **overrides}
    pts, _, meta = make_tile(seed, 0, size=SIZE, density=30, n_tracks=n_tracks,
                             scene_overrides=scene, **CLEAN)  # fmt: skip
    meta = json.loads(json.dumps(meta, default=_json_default))
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    return WireTile(xyz, np.asarray(pts["classification"]), np.asarray(pts["instance"]), meta,
                    tracks_from_truth(meta))  # fmt: skip


def iou(pred: np.ndarray, codes: np.ndarray, code: int) -> float:
    """IoU of a predicted mask against a truth code, truth code 0 ignored."""
    valid = codes != 0
    truth = codes == code
    inter = (pred & truth).sum()
    union = ((pred & valid) | truth).sum()
    return float(inter / union) if union else 1.0
