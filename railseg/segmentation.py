"""What segmenting one tile gives: the classes, LAS codes, probabilities, tracks, and a writer.

:func:`railseg.segment` (the Python API) and ``railseg segment`` (through
:func:`railseg.segment_tile.segment_file`) both make a :class:`Segmentation` with
:func:`railseg.segment_tile.segment_tile`, and both write it with :meth:`Segmentation.write`,
so the file the API writes is the file the command writes.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.classical.tracks import Track
from railseg.io.las import Tile, entropy, write_prediction


@dataclass(frozen=True)
class TrackLine:
    """One track the classical teacher found, in the tile's projected coordinates.

    ``axis``, ``left`` and ``right`` are (M, 3) float64 polylines about a metre apart: the
    centre line and the two rail-head centre lines at rail-top level. ``gauge`` is the
    measured inner-face gauge (m; NaN where it could not be measured), ``confidence`` the
    fit's quality in [0, 1].

    Example::

        for t in railseg.segment("tile.laz").tracks:
            print(f"{t.length:.0f} m of track, gauge {t.gauge:.3f} m")
    """

    axis: np.ndarray
    left: np.ndarray
    right: np.ndarray
    gauge: float
    confidence: float

    @classmethod
    def from_track(cls, track: Track, origin: np.ndarray) -> TrackLine:
        """A detected :class:`~railseg.classical.tracks.Track` (local coordinates) moved to
        projected coordinates by the tile's ``origin``.

        Example::

            TrackLine.from_track(track, tile.origin)
        """
        o = np.asarray(origin, np.float64)
        return cls(
            track.axis + o, track.left + o, track.right + o, float(track.gauge), track.confidence
        )

    @property
    def length(self) -> float:
        """The centre line's horizontal length (m).

        Example::

            sum(t.length for t in seg.tracks)
        """
        return float(np.linalg.norm(np.diff(self.axis[:, :2], axis=0), axis=1).sum())


@dataclass
class Segmentation:
    """The result of segmenting one tile (:func:`railseg.segment`), every point in input order.

    - ``classes``: (N,) uint8 training index per point (0 other, 1 rail, 2 contact wire,
      3 catenary wire, 4 mast: :mod:`railseg.classes`);
    - ``probs``: (N, 5) float32 class probabilities; ``entropy``: (N,) their entropy (nats);
    - ``las_codes``: (N,) uint8, the LAS code written per point (a railway class its code;
      "other" keeps the input's code, a stale railway code becoming 1);
    - ``tracks``: the tracks found (:class:`TrackLine`), ``notes``: the one-line warnings
      the command line prints, ``agreement`` and ``fallback``: the network against the
      classical teacher per class (``net`` and ``auto``; empty for ``classical``), and
      ``from_rules``: the share of points whose label ``auto`` took from the teacher (None
      for the other methods).

    Example::

        seg = railseg.segment("tile.laz")
        rail = seg.classes == 1
        seg.write("tile_classified.laz")
    """

    tile: Tile
    classes: np.ndarray
    probs: np.ndarray
    method: str
    tracks: list[TrackLine] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    agreement: dict[str, float | None] = field(default_factory=dict)
    fallback: list[str] = field(default_factory=list)
    write_probabilities: bool = True
    from_rules: float | None = None

    def __len__(self) -> int:
        return len(self.classes)

    @functools.cached_property
    def las_codes(self) -> np.ndarray:
        """(N,) uint8 LAS code per point, as :meth:`write` writes it.

        Example::

            np.bincount(seg.las_codes, minlength=65)[[10, 14, 64, 15]]
        """
        return classes.indices_to_codes(self.classes, self.tile.classification)

    @functools.cached_property
    def entropy(self) -> np.ndarray:
        """(N,) float32 entropy of the class probabilities (nats), as written.

        Example::

            unsure = seg.entropy > 0.5
        """
        return entropy(self.probs)

    @property
    def xyz(self) -> np.ndarray:
        """(N, 3) float64 projected coordinates of the points.

        Example::

            rails = seg.xyz[seg.classes == 1]
        """
        return self.tile.xyz

    @property
    def found_railway(self) -> bool:
        """Whether any point is a railway class.

        Example::

            if not seg.found_railway: print("no railway in this tile")
        """
        return bool(np.isin(self.classes, classes.RAILWAY_INDICES).any())

    def write(self, path: Path | str) -> Path:
        """Write the points to ``path`` (LAS 1.4; ``.laz`` compressed) as ``railseg segment``
        does: every point, in order, with every input dimension, the classes as LAS codes,
        and the ``prob_<class>`` and ``entropy`` extra dimensions (unless the settings turn
        them off). Atomic: a temporary file, then a rename. Returns ``path``.

        Example::

            seg.write("out/tile.laz")
        """
        probs = self.probs if self.write_probabilities else None
        write_prediction(self.tile, path, self.classes, probs)
        return Path(path)
