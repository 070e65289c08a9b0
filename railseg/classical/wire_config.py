"""Typed settings of the wire, mast and pole stages (sections of ``ClassicalConfig``).

Heights are searched in broad windows and the actual bands are estimated from each tile's data,
so no national standard height appears here.
"""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class ContactConfig(Section):
    min_height: float = Field(3.5, description="lowest contact wire height above rail top (m)")
    max_height: float = Field(9.0, description="highest contact wire height searched (m)")
    max_lateral: float = Field(1.0, gt=0, description="max |offset| of a wire from its track (m)")
    bin: float = Field(0.05, gt=0, description="height histogram bin (m)")
    s_cell: float = Field(5.0, gt=0, description="along-track cell counted for band coverage (m)")
    min_coverage: int = Field(5, ge=1, description="s-cells a band must cover to be a wire")
    band_tol: float = Field(0.12, gt=0, description="half width of the contact band (m)")
    max_gap: float = Field(12.0, gt=0, description="1D DBSCAN eps along the track (m)")
    min_points: int = Field(6, ge=1, description="min points of a contact cluster")
    min_length: float = Field(8.0, gt=0, description="min along-track length of a cluster (m)")
    window: float = Field(4.0, gt=0, description="along-track bin of the curve check (m)")
    height_tol: float = Field(0.08, gt=0, description="max height residual of the curve (m)")
    lateral_tol: float = Field(0.2, gt=0, description="max lateral residual (zig-zag) (m)")


class CatenaryConfig(Section):
    min_above: float = Field(0.3, description="lowest messenger height above contact (m)")
    max_above: float = Field(2.6, description="highest messenger height above contact (m)")
    lateral_tol: float = Field(0.35, gt=0, description="max |offset| from the contact wire (m)")
    grow_ds: float = Field(3.0, gt=0, description="region growing step along the track (m)")
    grow_dh: float = Field(0.15, gt=0, description="region growing height step (m)")
    grow_dl: float = Field(0.25, gt=0, description="region growing lateral step (m)")
    grow_gaps: float = Field(
        7.0, ge=0, description="min along-track step in mean seed gaps (sparse data; 0: off)"
    )
    max_grow_ds: float = Field(12.0, gt=0, description="cap of the density-scaled step (m)")
    min_points: int = Field(6, ge=1, description="min points of a grown region")
    min_length: float = Field(10.0, gt=0, description="min along-track length of a region (m)")
    window: float = Field(3.0, gt=0, description="along-track bin of the sag check (m)")
    height_tol: float = Field(0.12, gt=0, description="max residual to the local sag curve (m)")
    cross_reach: float = Field(2.5, gt=0, description="lateral reach of the cross-beam test (m)")
    cross_min: int = Field(3, ge=1, description="points off the wire that mark a cross beam")


class MastConfig(Section):
    cell: float = Field(0.5, gt=0, description="column grid cell (m)")
    min_lateral: float = Field(1.6, description="min mast offset from a track axis (m)")
    max_lateral: float = Field(6.5, description="max mast offset from a track axis (m)")
    # ge 0.3: the masts never take a rail point, so rails are labelled for own points only
    min_height: float = Field(
        0.6, ge=0.3, description="column points start this high above rail (m)"
    )
    max_footprint: float = Field(1.6, gt=0, description="max horizontal extent of a mast (m)")
    shaft_frac: float = Field(0.8, gt=0, description="footprint below this x contact height")
    min_top_frac: float = Field(0.85, gt=0, description="top must reach this x contact height")
    max_top_above: float = Field(3.5, description="top at most this far above the contact (m)")
    min_levels: int = Field(2, ge=1, description="distinct 1 m height levels a column spans")
    default_contact: float = Field(5.5, gt=0, description="contact height when none is found")
    ground_quantile: float = Field(0.5, ge=0, le=1, description="ring quantile = mast foot")
    ground_margin: float = Field(0.3, ge=0, description="labelled from this above the foot (m)")
    beam_below: float = Field(0.7, ge=0, description="portal beam band below the leg top (m)")
    beam_above: float = Field(0.3, ge=0, description="portal beam band above the leg top (m)")
    beam_halfwidth: float = Field(0.5, gt=0, description="portal beam half width (m)")
    min_beam_points: int = Field(4, ge=1, description="points between two legs for a portal")
    wire_radius: float = Field(15.0, gt=0, description="wire points searched around a mast (m)")
    min_wire_points: int = Field(
        5, ge=0, description="contact/catenary points within wire_radius a mast needs (0: off)"
    )


class PoleConfig(Section):
    cell: float = Field(0.4, gt=0, description="column grid cell in the sensor frame (m)")
    min_height: float = Field(2.5, gt=0, description="min vertical extent of a pole (m)")
    max_footprint: float = Field(1.3, gt=0, description="max horizontal extent of a pole (m)")
    min_points: int = Field(8, ge=1, description="min points per pole")
    max_range: float = Field(80.0, gt=0, description="max sensor range searched (m)")
    ground_cell: float = Field(1.0, gt=0, description="cell of the local ground estimate (m)")
    shaft: tuple[float, float] = Field((1.0, 3.5), description="heights of the shaft part (m)")
    min_lateral: float = Field(1.5, ge=0, description="min |y| in the sensor frame (m)")
    canopy_reach: float = Field(1.2, gt=0, description="ring searched for a tree crown (m)")
    max_canopy_cells: int = Field(10, ge=1, description="crown cells in the ring: a tree")
    mast_height: float = Field(6.0, gt=0, description="poles taller than this are masts (m)")
