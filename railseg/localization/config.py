"""Typed settings of train localization (the ``localization`` section; configs/localization.yaml).

Each section lives beside its stage, and each stage reads only its own; this class only
composes them. railseg's Settings nests :class:`LocalizationConfig`.
"""

from __future__ import annotations

from railseg.localization.bend import BendConfig
from railseg.localization.groundtruth import GroundTruthConfig
from railseg.localization.landmark_map import LandmarkMapConfig
from railseg.localization.landmarks import LandmarkConfig
from railseg.localization.mcl import FilterConfig
from railseg.localization.measure import MeasureConfig
from railseg.localization.odometry import OdometryConfig
from railseg.localization.railmap import RailMapConfig
from railseg.localization.tracks_seen import TracksSeenConfig
from railseg.localization.trajectory import EvaluationConfig
from railseg.section import Section


class LocalizationConfig(Section):
    railmap: RailMapConfig = RailMapConfig()
    landmark_map: LandmarkMapConfig = LandmarkMapConfig()
    groundtruth: GroundTruthConfig = GroundTruthConfig()
    landmarks: LandmarkConfig = LandmarkConfig()
    odometry: OdometryConfig = OdometryConfig()
    filter: FilterConfig = FilterConfig()
    measure: MeasureConfig = MeasureConfig()
    tracks_seen: TracksSeenConfig = TracksSeenConfig()
    bend: BendConfig = BendConfig()
    evaluation: EvaluationConfig = EvaluationConfig()
