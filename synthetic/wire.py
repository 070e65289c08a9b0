"""The one thin-wire record shared by the scene model and both ray casters (ALS, train LiDAR)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Wire:
    """A thin wire: polyline (K, 3), LAS code, diameter (m), kind, serving axis, instance id.

    ``kind`` is contact | messenger | dropper | feeder | hv for wires of a scene (empty for a
    hand-made one); ``axis`` is the track it serves (-1: none).
    """

    points: np.ndarray
    code: int
    diameter: float
    kind: str = ""
    axis: int = -1
    instance: int = 0
