"""One scan's view of the scene, and how much of it is new.

The scene terms of the rail filter (:mod:`railseg.localization.mcl`) are what a scan saw
around the train: the poles (:func:`~railseg.localization.measure.landmark_loglik`), the
neighbour tracks beside it (:mod:`railseg.localization.tracks_seen`) and the way the own track
bends ahead (:mod:`railseg.localization.bend`). A standing train sees the same scene scan
after scan, with the same errors (a map pole placed 1.6 m off stays 1.6 m off): counted in
full every scan, one view of it decides among hypotheses as if it were hundreds.
:func:`scene_weight` counts a scan's view in proportion to the motion since the last one, in
full from ``MeasureConfig.scene_full_m`` (0, the default: every scan in full; docs/localization.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.localization.bend import Bend, BendConfig, bend_loglik
from railseg.localization.hop import RailGraph
from railseg.localization.measure import MeasureConfig, landmark_loglik
from railseg.localization.tracks_seen import TracksSeenConfig, seen_loglik


@dataclass
class SceneView:
    """What one scan saw: pole feet (P, 2) with their sigma (P,), the neighbour tracks held
    (:class:`~railseg.localization.tracks_seen.SeenHold`, or None), the bend ahead, and the
    particle spread of the estimate before it (m)."""

    feet: np.ndarray
    sigma: np.ndarray
    held: np.ndarray | None
    bend: Bend | None
    spread: float

    def loglik(
        self,
        rmap: RailGraph,
        edge: np.ndarray,
        frac: np.ndarray,
        dirn: np.ndarray,
        xy: np.ndarray,
        h: np.ndarray,
        cfgs: tuple[MeasureConfig, TracksSeenConfig, BendConfig],
    ) -> np.ndarray:
        """The scene terms (N,) at these poses: ``(edge, frac, dirn)`` on ``rmap`` with their
        sensor ``xy`` (N, 2) and heading ``h`` (N,)."""
        mcfg, tcfg, bcfg = cfgs
        ll = landmark_loglik(xy, h, self.feet, self.sigma, rmap.poles, mcfg, self.spread)
        if self.held is not None:
            ll += seen_loglik(rmap, xy, h, self.held, tcfg)
        return ll + bend_loglik(rmap, edge, frac, dirn, h, self.bend, bcfg)


def scene_weight(dx: float, full_m: float, first: bool) -> float:
    """The share of a scan's scene terms that is new: 1 from ``full_m`` of motion ``dx`` (m)
    and on the first scan (nothing seen before), in proportion below it; 1 always when
    ``full_m`` is 0 (every scan counted in full)."""
    if full_m <= 0 or first:
        return 1.0
    return min(1.0, abs(dx) / full_m)
