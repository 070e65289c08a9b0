"""Tracks: the detected (or truth) track geometry that the corridor and every stage share."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _left_normals(axis: np.ndarray) -> np.ndarray:
    t = np.gradient(axis[:, :2], axis=0)
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    return np.column_stack([-t[:, 1], t[:, 0]])


@dataclass
class Track:
    """One track, sampled about every metre along it, local coordinates at rail-top level."""

    axis: np.ndarray  # float64 (M, 3) centre line at rail-top level
    left: np.ndarray  # float64 (M, 3) left rail head centre line
    right: np.ndarray  # float64 (M, 3) right rail head centre line
    confidence: float = 1.0  # fit quality in [0, 1]
    tangent: np.ndarray = field(default=None)  # float64 (M, 2) unit horizontal tangents
    gauge: float = float("nan")  # measured inner-face gauge (m); NaN if not measured

    def __post_init__(self) -> None:
        if self.tangent is None:
            n = _left_normals(self.axis)
            self.tangent = np.column_stack([n[:, 1], -n[:, 0]])

    @classmethod
    def from_axis(cls, axis: np.ndarray, half_span: float, **kw: float) -> Track:
        """A track whose rail heads lie ``half_span`` m left and right of ``axis`` (no cant)."""
        axis = np.asarray(axis, dtype=np.float64)
        n = np.column_stack([_left_normals(axis), np.zeros(len(axis))])
        return cls(axis, axis + half_span * n, axis - half_span * n, **kw)

    @property
    def length(self) -> float:
        return float(np.linalg.norm(np.diff(self.axis[:, :2], axis=0), axis=1).sum())


def resample(poly: np.ndarray, step: float = 1.0) -> np.ndarray:
    """A polyline resampled every ``step`` m of 2D arc length (Catmull-Rom through vertices)."""
    poly = np.asarray(poly, dtype=np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(poly[:, :2], axis=0), axis=1))])
    keep = np.concatenate([[True], np.diff(s) > 1e-9])
    poly, s = poly[keep], s[keep]
    if len(poly) < 2:
        return poly
    n = max(int(np.ceil(s[-1] / step)), 1) + 1
    t = np.linspace(0.0, s[-1], n)
    i = np.clip(np.searchsorted(s, t, side="right") - 1, 0, len(s) - 2)
    h = s[i + 1] - s[i]
    u = ((t - s[i]) / h)[:, None]
    m = np.gradient(poly, s, axis=0)  # tangents per unit arc length
    h = h[:, None]
    return (
        (2 * u**3 - 3 * u**2 + 1) * poly[i]
        + (u**3 - 2 * u**2 + u) * h * m[i]
        + (-2 * u**3 + 3 * u**2) * poly[i + 1]
        + (u**3 - u**2) * h * m[i + 1]
    )


def tracks_from_truth(
    meta_json: dict, origin: np.ndarray | None = None, step: float = 1.0
) -> list[Track]:
    """Tracks from a synthetic tile's json (``axes_local``), for developing the stages.

    The json's local frame is world - ``meta_json["origin"]``; pass the tile origin the points
    were made local with (``Tile.origin``) to get the tracks in that frame. The rails lie at
    the tile's drawn gauge and head width (``scene.params``).
    """
    shift = np.zeros(3)
    if origin is not None:
        shift = np.asarray(meta_json["origin"], float) - np.asarray(origin, float)
    params = meta_json["scene"]["params"]
    gauge, head = float(params["gauge"]), float(params["rail_head_width"])
    axes = [resample(np.asarray(a, float) + shift, step) for a in meta_json["axes_local"]]
    return [Track.from_axis(a, 0.5 * (gauge + head), gauge=gauge) for a in axes]
