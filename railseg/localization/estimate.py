"""What :meth:`railseg.localization.localizer.Localizer.step` returns for each scan."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LocalizerEstimate:
    """The estimate for one scan, local frame of the map.

    ``xy`` (2,) m and ``heading`` (rad, counter-clockwise from +x, the direction of travel);
    ``z`` the altitude of the latest fix that carried one, else NaN. On the map: ``edge`` (an
    index into ``RailMap.edges``), ``frac`` (0..1 along it), ``along_m`` (``frac`` times its
    length) and ``direction`` (+1 towards ``frac`` 1, -1 back). Confidence: ``spread_m`` (the
    particles' weighted std), ``mass`` (the weight share on the estimate's track),
    ``degenerate`` (the filter moved by the assumed motion: ICP could not see along the
    track, or an empty scan), ``recovered`` (particles were drawn anew at a disagreeing fix),
    ``poles`` (pole detections of the scan) and ``forward_info`` (the odometry's information
    along the track, NaN for an empty scan). Before the first good fix ``started`` is False,
    the numbers are NaN, ``edge`` is -1 and ``direction`` 0.

    Example::

        est = loc.step(scan, t)
        x, y, yaw = est.pose
        print(f"{t:.1f} s: edge {est.edge} at {est.along_m:.1f} m, spread {est.spread_m:.1f} m")
    """

    t: float
    started: bool
    xy: np.ndarray
    z: float
    heading: float
    edge: int
    frac: float
    along_m: float
    direction: int
    spread_m: float
    mass: float
    degenerate: bool
    recovered: bool
    poles: int
    forward_info: float

    @property
    def pose(self) -> tuple[float, float, float]:
        """``(x, y, heading)``: the 2D pose in the local frame.

        Example::

            x, y, yaw = est.pose
        """
        return float(self.xy[0]), float(self.xy[1]), float(self.heading)

    def matrix(self) -> np.ndarray:
        """The pose as a 4x4 sensor-to-local transform (z 0 where unknown).

        Example::

            T = est.matrix()  # T @ [x, y, z, 1] of a point in the scan
        """
        c, s = math.cos(self.heading), math.sin(self.heading)
        z = self.z if math.isfinite(self.z) else 0.0
        out = np.eye(4)
        out[:2, :2] = [[c, -s], [s, c]]
        out[:3, 3] = (self.xy[0], self.xy[1], z)
        return out
