"""The overhead-line geometry of a survey, measured in one pass (the stages in order).

1. Tracks of the rail points, with their rail-plane frames (:mod:`railseg.ohl.frames`).
2. Contact wire and messenger, every metre (:mod:`railseg.ohl.wires`).
3. Masts (:mod:`railseg.ohl.masts`), the supports they give each track and the spans between
   them (:mod:`railseg.ohl.spans`).
4. Objects inside the clearance envelope (:mod:`railseg.ohl.clearance`), counted per span.
5. Exceedances of the profile's limits (:mod:`railseg.ohl.limits`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railseg import classes
from railseg.ohl.clearance import EnvelopeObject, envelope_objects
from railseg.ohl.config import MeasureConfig, OhlConfig
from railseg.ohl.frames import TrackFrame, assign, find_tracks
from railseg.ohl.limits import Exceedance, exceedances
from railseg.ohl.load import Survey
from railseg.ohl.masts import RING_M, Mast, find_masts
from railseg.ohl.spans import Span, supports, track_spans, wire_supports
from railseg.ohl.wires import WireProfile, track_wires

#: the messenger hangs this far above the contact wire at most (m)
MAX_SYSTEM_HEIGHT_M = 3.0
#: the messenger bends at its supports (its sag): its lowest wire is told about a quadratic
#: (:func:`railseg.ohl.wires.profile`; the contact wire's about a line)
MESSENGER_FIT_DEG = 2


@dataclass
class OhlResult:
    survey: Survey
    frames: list[TrackFrame]
    contact: list[WireProfile]
    messenger: list[WireProfile]
    masts: list[Mast]
    supports: list[np.ndarray]
    spans: list[Span]
    objects: list[EnvelopeObject]
    exceedances: list[Exceedance]
    design_heights: list[float] = field(default_factory=list)
    config: OhlConfig = field(default_factory=OhlConfig)


def _count_objects(spans: list[Span], objects: list[EnvelopeObject]) -> None:
    for o in objects:
        for sp in spans:
            if sp.track == o.track and sp.s0 <= o.station <= sp.s1:
                sp.objects += o.points
                if not sp.closest_object <= o.distance:  # NaN-safe minimum
                    sp.closest_object = o.distance
                break


def survey_masts(survey: Survey, frames: list[TrackFrame], cfg: MeasureConfig) -> list[Mast]:
    """The masts of the survey's mast points beside its ``frames``, on the ground near them."""
    mast_xyz = survey.of(classes.MAST)
    wires = np.concatenate([survey.of(classes.CONTACT_WIRE), survey.of(classes.CATENARY_WIRE)])
    ground = survey.ground_near(mast_xyz, RING_M[1] + 1.0)
    return find_masts(mast_xyz, ground, frames, cfg, wires)


def measure(survey: Survey, cfg: OhlConfig) -> OhlResult:
    """Measure everything the report holds (module docstring)."""
    m = cfg.measure
    frames = find_tracks(survey.of(classes.RAIL), m)
    lo, hi = m.contact_band_m
    contact = track_wires(
        frames, assign(survey.of(classes.CONTACT_WIRE), frames, m.max_lateral_m), (lo, hi), m
    )
    messenger = track_wires(
        frames,
        assign(survey.of(classes.CATENARY_WIRE), frames, m.max_lateral_m + 0.5),
        (lo, hi + MAX_SYSTEM_HEIGHT_M),
        m,
        deg=MESSENGER_FIT_DEG,
    )
    masts = survey_masts(survey, frames, m)
    longest = cfg.span.max_length_m
    stations = [
        wire_supports(f, contact[i], supports(f, masts), longest) for i, f in enumerate(frames)
    ]
    spans = [
        sp
        for i, f in enumerate(frames)
        for sp in track_spans(f, i, contact[i], messenger[i], stations[i])
    ]
    other = survey.other_mask()
    objects = envelope_objects(
        frames, contact, messenger, stations, survey.xyz[other], survey.code[other], cfg.clearance
    )
    _count_objects(spans, objects)
    found, designs = exceedances(frames, contact, masts, spans, objects, cfg)
    return OhlResult(
        survey, frames, contact, messenger, masts, stations, spans, objects, found, designs, cfg
    )
