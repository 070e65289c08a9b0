"""Draws of the railway-object fields of SceneParams: turnouts, parked trains, railway
bridges and catenary overlaps (with anchor masts and guy wires).

:data:`RANGES` is the documented range of each field (synthetic/README.md, Realism);
``randomise`` draws each uniformly across it, otherwise the frequencies below apply.
"""

from __future__ import annotations

import numpy as np

#: field -> (low, high) of what ``randomise`` draws (integers for counts, a chance for bools).
RANGES: dict[str, tuple[float, float]] = {
    "turnouts": (0, 3),  # crossovers or sidings added to a corridor
    "parked_trains": (0, 2),  # trains standing on the tracks
    "railway_bridge": (0.0, 1.0),  # chance of a railway bridge over a road or a stream
    "overlap_prob": (0.0, 1.0),  # chance per track of a catenary overlap (two anchor masts)
}


def draw_params(rng: np.random.Generator, randomise: bool = False) -> dict:
    """Turnouts (0-3), parked trains (0-2), a railway bridge and the overlap chance."""
    if randomise:
        return {
            "turnouts": int(rng.integers(0, 4)),
            "parked_trains": int(rng.integers(0, 3)),
            "railway_bridge": bool(rng.random() < 0.5),
            "overlap_prob": float(rng.uniform(0.0, 1.0)),
        }
    return {
        "turnouts": int(rng.choice([0, 1, 2], p=[0.55, 0.3, 0.15])),
        "parked_trains": int(rng.random() < 0.2),
        "railway_bridge": bool(rng.random() < 0.12),
        "overlap_prob": float(rng.uniform(0.2, 0.4)),
    }
