"""Moves of particles onto a parallel track: how the rail filter leaves a wrong track.

Particles move only along the graph (:meth:`RailMap.move`), so a filter whose particles all sit
on the track beside the right one (a first fix on the adjacent track, a long stretch without
landmarks) could only come back through a crossover. Each scan, a small share of the particles
is therefore offered the same place on a parallel track: a point ``gap`` metres to a random side
(``gap`` uniform in ``[min_m, max_m]``) is snapped to the nearest rail, and the move is kept
where that rail runs parallel (within 15 degrees), lies at least ``min_m`` to the side and
within 2 m along. A moved particle keeps its weight, so the next landmarks and GNSS fix decide
between the tracks; on the right track the moved ones lose and are resampled away. A share
``flip`` of the moves also reverses the direction of travel: at a standstill the neighbour
track seen on one side (:mod:`railseg.localization.tracks_seen`) fits the right track heading
forwards and the other track heading backwards alike, so a filter that settled on the latter
must be offered the former, not the right track heading backwards.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

PARALLEL_COS = float(np.cos(np.radians(15.0)))  # rails this close in heading are parallel
ALONG_M = 2.0  # a snapped point farther along or behind than this is not beside the particle


class Rails(Protocol):
    """What a hop needs of a map (:class:`railseg.localization.railmap.RailMap`)."""

    def nearest(
        self,
        xy: np.ndarray,
        k: int = 4,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nearest rail point: (edge, frac, distance, heading)."""
        ...

    def pose(
        self, edge: np.ndarray, frac: np.ndarray, direction: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Position (K, 2) and heading (K,)."""
        ...


class Mover(Protocol):
    """A map that moves positions along its graph (:meth:`RailMap.move`)."""

    def move(
        self,
        edge: np.ndarray,
        frac: np.ndarray,
        direction: np.ndarray,
        distance: np.ndarray,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Move along the graph."""
        ...


class RailGraph(Rails, Mover, Protocol):
    """What the rail filter needs of a map (:mod:`railseg.localization.mcl`)."""

    poles: np.ndarray
    edges: list


def parallel_hops(
    rails: Rails,
    xy: np.ndarray,
    heading: np.ndarray,
    rng: np.random.Generator,
    min_m: float,
    max_m: float,
    flip: float = 0.0,
    allow_flip: bool = True,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For K positions (K, 2) travelling ``heading`` (K,): ``(ok, edge, frac, direction)`` of the
    same place on a parallel track (module docstring); ``ok`` is False where there is none.
    A share ``flip`` reverses while ``allow_flip``; its draw is made either way, so the random
    stream does not depend on ``allow_flip``."""
    k = len(xy)
    side = np.where(rng.random(k) < 0.5, -1.0, 1.0)
    gap = rng.uniform(min_m, max_m, k)
    c, s = np.cos(heading), np.sin(heading)
    target = xy + (side * gap)[:, None] * np.column_stack([-s, c])
    edge, frac, _, _ = rails.nearest(target)
    foot, h = rails.pose(edge, frac)
    rel = foot - xy
    along = c * rel[:, 0] + s * rel[:, 1]
    across = -s * rel[:, 0] + c * rel[:, 1]
    par = np.cos(h - heading)
    ok = (np.abs(across) >= min_m) & (np.abs(along) <= ALONG_M) & (np.abs(par) >= PARALLEL_COS)
    dirn = np.where(par > 0, 1, -1).astype(np.int64)
    if flip > 0:
        rev = rng.random(k) < flip
        if allow_flip:
            dirn = np.where(rev, -dirn, dirn)
    return ok, edge, frac, dirn
