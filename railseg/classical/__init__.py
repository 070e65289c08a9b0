"""Rule-based segmentation of ALS railway tiles: seed 000's method and the robust pipeline.

``classify(xyz_local, classification, cfg) -> (indices, probs)`` picks the variant from
``cfg.variant``. The robust pipeline (:mod:`railseg.classical.pipeline`) detects the tracks,
builds their :class:`~railseg.classical.corridor.Corridor` once and hands it to each stage
with that stage's config section. ``corridor`` here (track axis polylines, local coordinates)
is the seed variant's hand crop; the robust pipeline finds its tracks itself and ignores it.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from railseg.classical.config import ClassicalConfig
from railseg.classical.tracks import Track


def classify(
    xyz: np.ndarray,
    classification: np.ndarray,
    cfg: ClassicalConfig,
    corridor: Sequence[np.ndarray] | None = None,
    own: int | None = None,
    tracks: list[Track] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Per-point training indices (N,) uint8 and probabilities (N, K) float32; of the first
    ``own`` points only when given (the rest, a tile's neighbours, is context). ``tracks``
    receives the tracks the robust pipeline found (the seed variant finds none)."""
    if cfg.variant == "seed":
        from railseg.classical.seed import classify_seed

        indices, probs = classify_seed(
            xyz, classification, cfg.seed_method, cfg.rails.gauge, cfg.seed, corridor
        )
        return indices[:own], probs[:own]
    from railseg.classical.pipeline import classify_robust

    return classify_robust(xyz, cfg, own, tracks)
