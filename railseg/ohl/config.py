"""Settings of ``railseg ohl``: the limits profile and how the geometry is measured.

The limits are a profile (``configs/ohl.yaml`` holds the default, with the source of each
value); ``railseg ohl --profile FILE.yaml`` reads another one of the same keys. The section is
also ``ohl`` in the one config of :mod:`railseg.config`.
"""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class ContactLimits(Section):
    min_height_m: float = Field(
        4.95, gt=0, description="lowest contact wire height above the top of rail (m)"
    )
    max_height_m: float = Field(
        6.20, gt=0, description="highest contact wire height above the top of rail (m)"
    )
    design_height_m: float | None = Field(
        None,
        description="the line's design contact wire height (m); null: the median height "
        "measured on each track",
    )
    height_tolerance_m: float = Field(
        0.10, gt=0, description="largest deviation from the design height (m)"
    )
    max_stagger_m: float = Field(
        0.40, gt=0, description="largest lateral offset from the track centre line (m)"
    )
    min_run_m: float = Field(
        3.0,
        ge=0,
        description="metres of track a height or stagger exceedance must last to be listed "
        "(a single noisy metre is no fault)",
    )


class MastLimits(Section):
    max_lean_deg: float = Field(
        1.0, gt=0, description="largest inclination of a mast from the vertical (degrees)"
    )


class SpanLimits(Section):
    max_length_m: float = Field(80.0, gt=0, description="longest span between supports (m)")


class ClearanceLimits(Section):
    envelope_m: float = Field(
        2.5, gt=0, description="objects this near a contact or catenary wire are reported (m)"
    )
    min_distance_m: float = Field(
        0.27,
        ge=0,
        description="electrical clearance: a structure over the line (a bridge, a canopy) is "
        "an exceedance only this near a wire (m)",
    )
    min_points: int = Field(
        5, ge=1, description="points an object needs (single points are noise, not objects)"
    )
    support_zone_m: float = Field(
        2.5,
        ge=0,
        description="along the track from a support: its cantilever and registration, "
        "never counted (m)",
    )
    vehicle_gauge_half_width_m: float = Field(
        1.8,
        ge=0,
        description="below the contact wire within this of the track centre lies the "
        "vehicle gauge: trains there are not objects in the envelope (m)",
    )


class MeasureConfig(Section):
    window_m: float = Field(
        4.0, gt=0, description="half window along the track of each metre's wire fit (m)"
    )
    min_points: int = Field(3, ge=2, description="wire points a metre's fit needs")
    max_lateral_m: float = Field(
        1.2, gt=0, description="wire points farther than this from a track are not its wires"
    )
    contact_band_m: tuple[float, float] = Field(
        (3.5, 8.0), description="heights above the rail where a track's contact wire may hang (m)"
    )
    mast_reach_m: tuple[float, float] = Field(
        (1.5, 5.0),
        description="a mast stands this far from the nearest track centre at least, and "
        "within this of a contact or catenary wire (m, in plan): its cantilever reaches the "
        "wire (masts stand 2.5-3.5 m from the track in common practice); a pole farther out "
        "is a lamp post or a signal",
    )
    leg_band_m: tuple[float, float] = Field(
        (-3.0, 4.5),
        description="heights above the rail of the mast points that seed a leg: below the "
        "cantilevers and a portal's beam, so that each leg of a portal is a mast of its own (m)",
    )


class OhlConfig(Section):
    contact_wire: ContactLimits = ContactLimits()
    mast: MastLimits = MastLimits()
    span: SpanLimits = SpanLimits()
    clearance: ClearanceLimits = ClearanceLimits()
    measure: MeasureConfig = MeasureConfig()
