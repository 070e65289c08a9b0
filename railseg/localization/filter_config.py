"""Settings of the rail filter (the ``localization.filter`` section): the particles, their
motion noise, recovery (re-injection and reseeding, :mod:`railseg.localization.recovery`),
the estimate's pooling and the hops to a parallel track (:mod:`railseg.localization.mcl`)."""

from __future__ import annotations

from pydantic import Field

from railseg.section import Section


class FilterConfig(Section):
    particles: int = Field(800, ge=10, description="number of particles")
    a0_m: float = Field(0.02, ge=0, description="along-track noise std per scan (m)")
    a1: float = Field(0.02, ge=0, description="along-track noise per metre moved")
    degenerate_a0_m: float = Field(0.15, ge=0, description="a0 while odometry is degenerate (m)")
    degenerate_a1: float = Field(0.1, ge=0, description="a1 while odometry is degenerate")
    lat_std_m: float = Field(0.03, ge=0, description="lateral random walk per scan (m)")
    lat_max_m: float = Field(1.0, ge=0, description="largest lateral offset (m)")
    init_radius_m: float = Field(15.0, gt=0, description="least radius around the first fix")
    init_sigmas: float = Field(3.0, gt=0, description="radius in fix std when larger")
    start_weighed: bool = Field(
        True, description="weigh the particles drawn at the start by the fix they start at"
    )
    start_floor: float = Field(
        0.01, gt=0, le=1, description="least start weight, the best one's 1 (a fix may be off)"
    )
    resample_ratio: float = Field(0.5, gt=0, le=1, description="resample when N_eff/N is below")
    recover_after: int = Field(3, ge=1, description="disagreeing good fixes before re-injecting")
    recover_gate_m: float = Field(12.0, gt=0, description="a fix this far disagrees (m)")
    inject_fraction: float = Field(0.3, ge=0, le=1, description="particles re-drawn on recovery")
    reseed_fraction: float = Field(
        0.02, ge=0, le=1, description="particles moved along the track per scan with poles"
    )
    reseed_radius_m: float = Field(15.0, gt=0, description="as far ahead or behind (m)")
    reseed_weight: float = Field(1e-3, gt=0, le=1, description="their weight, the mean one's 1")
    reseed_max_spread_m: float = Field(
        100.0, gt=0, description="no reseeding while the particles spread wider (m)"
    )
    heading_window_m: float = Field(6.0, gt=0, description="half window of the smoothed heading")
    group_radius_m: float = Field(20.0, gt=0, description="particles pooled into the estimate")
    motion_smoothing: float = Field(10.0, ge=1, description="scans smoothing the speed (replay)")
    max_jump_m: float = Field(3.0, gt=0, description="a larger change per scan is a mode jump")
    hop_fraction: float = Field(0.01, ge=0, le=1, description="particles offered a hop per scan")
    hop_min_m: float = Field(2.5, gt=0, description="nearest parallel track offered (m)")
    hop_max_m: float = Field(8.0, gt=0, description="farthest parallel track offered (m)")
    hop_weight: float = Field(1.0, gt=0, le=1, description="weight factor of a hop to a track")
    hop_flip: float = Field(0.5, ge=0, le=1, description="share of hops that reverse direction")
    flip_below_m: float = Field(0.05, gt=0, description="hops reverse only below this motion (m)")
