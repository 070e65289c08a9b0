"""Typed settings of train localization (the ``localization`` section; configs/localization.yaml).

One section per stage; each stage reads only its own. The lead nests :class:`LocalizationConfig`
into railseg's Settings.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from railseg.localization.bend import BendConfig
from railseg.localization.landmarks import LandmarkConfig
from railseg.localization.mcl import FilterConfig
from railseg.localization.measure import MeasureConfig
from railseg.localization.odometry import OdometryConfig
from railseg.localization.tracks_seen import TracksSeenConfig
from railseg.localization.trajectory import EvaluationConfig
from railseg.section import Section


class RailMapConfig(Section):
    railway: list[str] = Field(
        ["rail"], description="railway=* way values read (add tram, light_rail, subway)"
    )
    exclude_service: list[str] = Field(
        [], description="service=* values left out (e.g. yard, spur, siding)"
    )
    epsg: int | None = Field(None, description="EPSG code used when the trip has no frame.json")
    densify_m: float = Field(1.0, gt=0, description="longest polyline segment after densifying")
    max_turn_deg: float = Field(
        30.0, gt=0, lt=180, description="largest heading change of an allowed move at a node"
    )
    tangent_m: float = Field(
        4.0, gt=0, description="length over which an edge's end heading is measured (m)"
    )
    branch: Literal["uniform", "straight"] = Field(
        "uniform",
        description="successor at a switch: uniform at random, or the smallest heading change",
    )
    near_m: float = Field(50.0, gt=0, description="a fix farther than this from rail: no rail")


class LandmarkMapConfig(Section):
    cluster_m: float = Field(0.8, gt=0, description="detections closer than this are one pole")
    min_hits: int = Field(3, ge=1, description="detections (scans) a mapped pole needs")
    max_range_m: float = Field(40.0, gt=0, description="detections farther from the sensor unused")
    compare_m: float = Field(1.5, gt=0, description="radius matching map poles to truth (m)")
    deskew: bool = Field(
        True, description="move each detection to the sweep end with the scan's motion"
    )
    sweep_start_deg: float | None = Field(
        None, description="azimuth of a sweep's first column (deg, +y left); null: the trip's"
    )
    sweep_deg: float | None = Field(
        None, gt=0, le=360, description="azimuth swept clockwise per sweep; null: the trip's"
    )


class GroundTruthConfig(Section):
    lookahead_m: float = Field(7.0, gt=0, description="distance to the look-ahead fix (m)")
    max_std_m: float = Field(10.0, gt=0, description="fixes with a larger std_m are dropped")
    max_offset_m: float = Field(
        15.0, gt=0, description="fixes farther than this from the matched path are dropped (m)"
    )
    target_slack_m: float = Field(
        1.5, ge=0, description="look-ahead targets: edges this much farther than the nearest"
    )
    rewind_offset_m: float = Field(
        3.0, gt=0, description="rms offset of the fixes a rewound path must keep (m)"
    )
    rewind_fixes: int = Field(
        30, ge=1, description="anchors the matching may rewind when a fix is unreachable"
    )
    max_path_factor: float = Field(
        3.0, gt=1, description="longest path searched, times the straight distance, plus 100 m"
    )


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
