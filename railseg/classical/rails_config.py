"""Typed settings of the rails stage (``classical.rails``): read by rails.py and tracker.py.

The section has its own module because both modules of the stage read it and rails.py imports
tracker.py.
"""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class RailsConfig(Section):
    cell: float = Field(1.0, gt=0, description="2D cell (m) for the local bed level")
    bed_quantile: float = Field(0.25, ge=0, le=1, description="bed level quantile per cell")
    head_min: float = Field(0.10, description="min rail-head height above the bed level (m)")
    head_max: float = Field(0.32, description="max rail-head height above the bed level (m)")
    max_cell_spread: float = Field(0.55, gt=0, description="cells steeper than this are skipped")
    gauge: float = Field(
        1.435, gt=0, description="track gauge, inner faces (m), used by every stage and variant"
    )
    head_width: float = Field(0.072, gt=0, description="rail head width (m)")
    gauge_warn: float = Field(
        0.03, gt=0, description="warn when the measured gauge is off by more than this (m)"
    )
    gauge_warn_length: float = Field(
        40.0, ge=0, description="track length (m) the gauge warning needs (short cuts are noisy)"
    )
    max_cant: float = Field(0.17, gt=0, description="largest rail-top height difference (m)")
    min_spacing: float = Field(2.5, gt=0, description="closest two track axes may come (m)")
    seed_min_score: float = Field(15.0, gt=0, description="points a seed's weaker rail needs")
    ref_density: float = Field(
        25.0,
        gt=0,
        description="tile density (points per m2 of occupied cells) that seed_min_score and "
        "min_support are set for; sparser tiles scale both down (never up)",
    )
    min_density_scale: float = Field(0.4, gt=0, le=1, description="floor of that scaling")
    block: float = Field(24.0, gt=0, description="seed search block edge (m)")
    step: float = Field(2.0, gt=0, description="tracker step along track (m)")
    window: float = Field(8.0, gt=0, description="tracker fit window ahead (m)")
    search_tol: float = Field(0.12, gt=0, description="gauge/lateral tolerance of each rail (m)")
    fit_tol: float = Field(0.04, gt=0, description="lateral gate of the final refit (m)")
    min_contrast: float = Field(3.0, gt=0, description="rail gate vs beside-rail density ratio")
    min_support: int = Field(4, ge=1, description="rail points a window needs to continue")
    max_gap: float = Field(16.0, gt=0, description="m the tracker coasts without support")
    min_length: float = Field(20.0, gt=0, description="shortest track kept (m)")
    min_confidence: float = Field(
        0.45,
        ge=0,
        le=1,
        description="a track whose rails the tracker found on under this share of its steps "
        "is dropped (ground edges, kerbs)",
    )
    top_offset: float = Field(0.01, description="rail top above the mean of head points (m)")
    label_profile: list[tuple[float, float]] = Field(
        [(0.06, 0.22), (0.075, 0.20), (0.09, 0.175)],
        description="labelled cross-section: (half width, depth below rail top) steps (m)",
    )
    label_above: float = Field(0.06, gt=0, description="labelled height above rail top (m)")

    @property
    def half_span(self) -> float:
        """Rail head centre to track axis (m): (gauge + head width) / 2."""
        return 0.5 * (self.gauge + self.head_width)
