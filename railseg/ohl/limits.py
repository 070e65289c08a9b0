"""Exceedances: every place where the measured geometry breaks a limit of the profile.

Height and stagger are checked every metre; a run of metres beyond a limit is one exceedance
when it lasts ``contact_wire.min_run_m`` or more (a lone metre is noise), reported at its worst
metre (unmeasured gaps of up to ``GAP_M`` metres inside a run bridged); the stagger not in
switches and crossings (:func:`railseg.ohl.frames.switch_zone`), where the track centre may
follow either branch and the wires of both tracks cross. The design height is
``contact_wire.design_height_m``, or else each track's median measured height. A mast leans
too far when its lean exceeds ``mast.max_lean_deg`` by twice its standard error; a span is
too long beyond ``span.max_length_m``; every object inside the clearance envelope is listed,
but a structure over the line only within the electrical clearance
``clearance.min_distance_m`` (:mod:`railseg.ohl.clearance`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railseg.ohl.clearance import EnvelopeObject
from railseg.ohl.config import OhlConfig
from railseg.ohl.frames import TrackFrame
from railseg.ohl.masts import Mast
from railseg.ohl.spans import Span
from railseg.ohl.wires import WireProfile

#: a mast leans too far when its lean less this many standard errors exceeds the limit
LEAN_SIGMAS = 2.0
#: unmeasured metres (at most this many) between two beyond a limit join them into one run
GAP_M = 2


@dataclass
class Exceedance:
    kind: (
        str  # low_wire | high_wire | height_deviation | stagger | mast_lean | span_length | object
    )
    track: int
    station: float  # m along the track (the worst metre of a run)
    xyz: np.ndarray  # (3,) local coordinates
    value: float
    limit: float
    extent_m: float = 0.0  # length of the run (m)
    detail: str = ""


def _runs(bad: np.ndarray, found: np.ndarray, min_run: float) -> list[tuple[int, int]]:
    """(first, end) of each run of measured metres beyond a limit lasting ``min_run`` or more,
    unmeasured gaps of up to ``GAP_M`` metres inside it bridged."""
    bad = bad & found
    fill = ~found & np.convolve(bad, np.ones(2 * GAP_M + 1), "same").astype(bool)
    joined = bad | fill
    edges = np.flatnonzero(np.diff(np.r_[0, joined.astype(np.int8), 0]))
    out = []
    for a, b in zip(edges[::2], edges[1::2], strict=True):
        k = a + np.flatnonzero(bad[a:b])
        if len(k) and k[-1] - k[0] + 1 >= min_run:
            out.append((int(k[0]), int(k[-1]) + 1))
    return out


def _wire_checks(
    i: int, f: TrackFrame, w: WireProfile, cfg: OhlConfig
) -> tuple[list[Exceedance], float]:
    lim = cfg.contact_wire
    h, st = w.height, w.stagger
    design = lim.design_height_m
    if design is None:
        design = float(np.nanmedian(h)) if w.found.any() else float("nan")
    checks = (
        ("low_wire", h < lim.min_height_m, h, lim.min_height_m, "below the lowest height"),
        ("high_wire", h > lim.max_height_m, h, lim.max_height_m, "above the highest height"),
        (
            "height_deviation",
            np.abs(h - design) > lim.height_tolerance_m,
            h - design,
            lim.height_tolerance_m,
            f"off the design height {design:.2f} m",
        ),
        (
            "stagger",
            (np.abs(st) > lim.max_stagger_m) & ~f.switch,
            st,
            lim.max_stagger_m,
            "stagger too large",
        ),
    )
    out = []
    with np.errstate(invalid="ignore"):
        for kind, bad, value, limit, text in checks:
            for a, b in _runs(np.nan_to_num(bad, nan=0).astype(bool), w.found, lim.min_run_m):
                k = a + int(np.nanargmax(np.abs(value[a:b])))
                xyz = f.a[k] + st[k] * f.c[k] + h[k] * f.u[k]
                ext = float(f.s[b - 1] - f.s[a]) + 1.0
                out.append(
                    Exceedance(kind, i, float(f.s[k]), xyz, float(value[k]), limit, ext, text)
                )
    return out, design


def exceedances(
    frames: list[TrackFrame],
    contact: list[WireProfile],
    masts: list[Mast],
    spans: list[Span],
    objects: list[EnvelopeObject],
    cfg: OhlConfig,
) -> tuple[list[Exceedance], list[float]]:
    """Every exceedance (module docstring), and the design height used on each track."""
    out: list[Exceedance] = []
    designs = []
    for i, f in enumerate(frames):
        found, design = _wire_checks(i, f, contact[i], cfg)
        out += found
        designs.append(design)
    for m in masts:
        if m.lean - LEAN_SIGMAS * m.lean_sigma > cfg.mast.max_lean_deg:
            text = f"along {m.lean_along:+.1f}, across {m.lean_across:+.1f} (+- {m.lean_sigma:.1f})"
            out.append(
                Exceedance(
                    "mast_lean",
                    m.track,
                    m.station,
                    m.xyz,
                    m.lean,
                    cfg.mast.max_lean_deg,
                    detail=text,
                )
            )
    for sp in spans:
        if sp.electrified and sp.length > cfg.span.max_length_m:
            f = frames[sp.track]
            k = int(np.argmin(np.abs(f.s - 0.5 * (sp.s0 + sp.s1))))
            out.append(
                Exceedance(
                    "span_length",
                    sp.track,
                    float(f.s[k]),
                    f.a[k],
                    sp.length,
                    cfg.span.max_length_m,
                    sp.length,
                )
            )
    for o in objects:
        if o.over_line and o.distance > cfg.clearance.min_distance_m:
            continue  # a bridge the line passes under, clear of the wires
        what = (
            "structure over the line" if o.over_line else "vegetation" if o.vegetation else "object"
        )
        out.append(
            Exceedance(
                "object",
                o.track,
                o.station,
                o.xyz,
                o.distance,
                cfg.clearance.envelope_m,
                detail=f"{what}, {o.points} points",
            )
        )
    return sorted(out, key=lambda e: (e.track, e.station)), designs
