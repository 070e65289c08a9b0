"""Tracks: the interface between rail detection and the wire and mast stages.

Stage signatures the robust pipeline (:mod:`railseg.classical.pipeline`) calls, all in local
coordinates (tile origin subtracted, never rotated):

``segment_wires(xyz, tracks, ground_z, cfg) -> (contact_mask, catenary_mask, confidence)``
    ``xyz`` (N, 3) float32/float64 local; ``tracks`` a list of :class:`Track`; ``ground_z`` a
    callable mapping (K, 2) local xy to (K,) track-bed level (local z of the ballast/terrain the
    coarse stage estimated); ``cfg`` the whole :class:`~railseg.classical.config.ClassicalConfig`
    (read ``cfg.contact`` / ``cfg.catenary``). Returns two bool (N,) masks and a float32 (N,)
    confidence in [0, 1] for the points in either mask (0 elsewhere).
``segment_masts(xyz, tracks, labels_so_far, cfg) -> (mast_mask, confidence)``
    ``labels_so_far`` uint8 (N,) training indices assigned so far (rail, wires); returns a bool
    (N,) mask and a float32 (N,) confidence.

Both take an optional ``corridor=`` :class:`Corridor`, which the pipeline samples once per tile
(heights above and distances to the axes) so that no stage passes over every point again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from railseg.features import corridor_grid, xy_bounds

#: Rail head centre to track centre: (gauge 1.435 m + head width 0.072 m) / 2.
HALF_SPAN = 0.5 * (1.435 + 0.072)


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
    gauge: float = 1.435  # measured inner-face gauge, m
    confidence: float = 1.0  # fit quality in [0, 1]
    tangent: np.ndarray = field(default=None)  # float64 (M, 2) unit horizontal tangents

    def __post_init__(self) -> None:
        if self.tangent is None:
            n = _left_normals(self.axis)
            self.tangent = np.column_stack([n[:, 1], -n[:, 0]])

    @classmethod
    def from_axis(cls, axis: np.ndarray, half_span: float = HALF_SPAN, **kw) -> Track:
        """A track whose rails lie ``half_span`` left and right of ``axis`` (no cant)."""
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
    """Tracks from a synthetic tile's json (``axes_local``), for developing the wire stages.

    The json's local frame is world - ``meta_json["origin"]``; pass the tile origin the points
    were made local with (``Tile.origin``) to get the tracks in that frame.
    """
    shift = np.zeros(3)
    if origin is not None:
        shift = np.asarray(meta_json["origin"], float) - np.asarray(origin, float)
    axes = [resample(np.asarray(a, float) + shift, step) for a in meta_json["axes_local"]]
    return [Track.from_axis(a) for a in axes]


def nearest_track(
    tracks: list[Track], xy: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each (K, 2) point: track id, vertex id, signed lateral offset (left +), axis z.

    With no tracks, ids are -1 and offsets/z are +inf/NaN.
    """
    xy = np.asarray(xy, dtype=np.float64)[:, :2]
    k = len(xy)
    if not tracks:
        return (np.full(k, -1), np.full(k, -1), np.full(k, np.inf), np.full(k, np.nan))
    verts = np.concatenate([t.axis for t in tracks])
    tan = np.concatenate([t.tangent for t in tracks])
    owner = np.concatenate([np.full(len(t.axis), i) for i, t in enumerate(tracks)])
    start = np.cumsum([0] + [len(t.axis) for t in tracks])[:-1]
    _, j = cKDTree(verts[:, :2]).query(xy)
    d = xy - verts[j, :2]
    lateral = tan[j, 0] * d[:, 1] - tan[j, 1] * d[:, 0]
    return owner[j], j - start[owner[j]], lateral, verts[j, 2]


@dataclass
class Corridor:
    """Per point, the approximate height above and distance to the nearest track axis.

    Sampled once per tile from a 2 m :func:`~railseg.features.corridor_grid` over the tile's
    bounds, and shared by the rail labels and the wire and mast stages. A 2 m cell adds at most
    1.42 m of distance and ~0.05 m of height (2.5 % grade).
    """

    mins: np.ndarray  # (2,) xy minimum of all points
    h: np.ndarray  # float32 (N,)
    dist: np.ndarray  # float32 (N,)

    @classmethod
    def of(cls, xyz: np.ndarray, tracks: list[Track]) -> Corridor:
        mins, maxs = xy_bounds(xyz)
        grid = corridor_grid([t.axis for t in tracks], (*mins, *(maxs + 1e-6)), cell=2.0)
        return cls(mins, *grid.sample(xyz))

    def near(self, reach: float, lo: float = -np.inf, hi: float = np.inf) -> np.ndarray:
        """Indices of points maybe within ``reach`` m of an axis and ``lo``..``hi`` m above."""
        ok = self.dist < reach + 1.5
        if np.isfinite(lo):
            ok &= self.h > lo - 0.1
        if np.isfinite(hi):
            ok &= self.h < hi + 0.1
        return np.flatnonzero(ok)
