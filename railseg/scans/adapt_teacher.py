"""The teacher of ``railseg adapt-scans``: a trip's scans labelled by its own map, no truth.

Each scan gives pole *candidates* from two sources: the classical detector's instances
(:func:`railseg.classical.poles.detect_poles`, recall 0.92-0.98) and the network's (its mast
points, widened to a mast probability of ``pole_verify.MAST_FLOOR`` as the verifier sees them,
grouped by :func:`railseg.scans.labels.group_instances`). A candidate of either source
*agrees* when at least ``agree_share`` of its points lie in an instance of the other.

Each candidate is *plausible* when the base pole verifier gives it at least
``verifier_min`` (:mod:`railseg.scans.pole_verify`: wires near its top, by a track, tall and
narrow), it lies within the ``widths`` (:mod:`railseg.scans.pole_width`: no thin post and
no building, as ``segment-scans`` judges it), and its trunk
stands no farther from the map's nearest rail than the mapped masts do (their 95th
percentile, plus ``lateral_margin_m``: lamp posts stand farther out). Its
trunk (:func:`railseg.scans.pole_verify.trunk_axis`) is placed in the map frame by the
scan's pose (x, y, heading; the sensor frame is x forward, y left) and judged by the mapped
masts (``power=catenary_mast``, incomplete and a few metres off):

- within ``radius_m`` of a mapped mast: a mast (*positive*) when plausible, else left out
  (*unsure*: wire and cantilever pieces beside a mast);
- farther: a mast when plausible and both sources agree (the map misses masts: on the
  held-out trip 8801 the agreed plausible candidates far from every mapped mast were 147 real
  masts and 10 others), left out when plausible and only one source finds it; when not
  plausible, not a mast (*negative*) beyond ``far_factor`` x ``radius_m``, left out between;
- where the map has no mast within ``coverage_m``: a mast when plausible and agreed, left
  out when plausible only, else not a mast.

A negative's points take their most probable class other than mast. The rest of the scan:
the points of unsure candidates and those within ``margin_m`` of any candidate are left out
(``IGNORE_INDEX``); points the network gives a mast probability of at least the floor outside
the candidates are left out; elsewhere the network's own label is kept where it gives it
``context_confidence`` or more (rails and wires: context; the ground and the rest: "other"),
and left out where it is less sure. Masts are what matter; the rails and wires only keep
the network from forgetting them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from railseg.classes import IGNORE_INDEX, MAST
from railseg.scans.labels import group_instances
from railseg.scans.pole_verify import (
    MAST_FLOOR,
    MIN_POINTS,
    Verifier,
    instance_features,
    instance_groups,
    reach,
    trunk_axis,
    widen,
)
from railseg.scans.pole_width import WidthBounds

POSITIVE, NEGATIVE, UNSURE = 1, 0, -1


@dataclass(frozen=True)
class TeacherConfig:
    """How candidates become labels (module docstring)."""

    radius_m: float = 4.0  # GNSS error + the map's offset
    far_factor: float = 2.0
    coverage_m: float = 80.0
    agree_share: float = 0.3
    margin_m: float = 1.0
    context_confidence: float = 0.9
    min_points: int = MIN_POINTS
    verifier_min: float = 0.5
    lateral_margin_m: float = 0.5
    widths: WidthBounds = WidthBounds()  # candidates outside are not plausible


@dataclass
class Candidate:
    """One pole candidate of a scan: its points, trunk (sensor frame), source and agreement."""

    points: np.ndarray  # int64 point indices
    foot: np.ndarray  # (2,) sensor-frame xy of the trunk
    source: str  # "classical" or "net"
    agree: bool
    mast_p: float = 1.0  # the base verifier's probability (1 without a verifier)


@dataclass
class ScanCandidates:
    """What the teacher keeps of one scan between placements: candidates and context labels."""

    candidates: list[Candidate]
    context: np.ndarray  # uint8 (N,): the network's confident labels, IGNORE_INDEX elsewhere
    other_class: np.ndarray  # uint8 (N,): each point's most probable class other than mast


@dataclass
class Verdicts:
    """Counts of one scan's (or a trip's) candidates by what the map made of them."""

    positive: int = 0
    negative: int = 0
    unsure: int = 0
    agreed: int = 0
    candidates: int = 0
    sources: dict[str, int] = field(default_factory=dict)

    def __iadd__(self, o: Verdicts) -> Verdicts:
        self.positive += o.positive
        self.negative += o.negative
        self.unsure += o.unsure
        self.agreed += o.agreed
        self.candidates += o.candidates
        for k, v in o.sources.items():
            self.sources[k] = self.sources.get(k, 0) + v
        return self


def _groups(
    inst: np.ndarray,
    xyz: np.ndarray,
    source: str,
    least: int,
    wide: np.ndarray,
    probs: np.ndarray,
    verifier: Verifier | None,
    widths: WidthBounds,
) -> list[Candidate]:
    inst = np.asarray(inst, np.int64)
    ids, members = instance_groups(inst, least)
    p = np.ones(len(ids))
    if verifier is not None and len(ids):
        got, feats = instance_features(xyz, wide, probs, inst, least)
        p = verifier.probability(feats[np.searchsorted(got, ids)])
    if len(ids):  # a thin post or a building: no mast
        far = np.array([reach(xyz[m]) for m in members])
        p = np.where(widths.outside(xyz, members, far), 0.0, p)
    return [
        Candidate(m, trunk_axis(xyz[m]), source, False, float(q))
        for m, q in zip(members, p, strict=True)
    ]


def candidates(
    xyz: np.ndarray,
    net_idx: np.ndarray,
    net_probs: np.ndarray,
    classical_inst: np.ndarray,
    cfg: TeacherConfig,
    verifier: Verifier | None = None,
) -> ScanCandidates:
    """The candidates of one scan (module docstring; ``verifier``: the base's, for their
    plausibility) and its context labels."""
    xyz = np.asarray(xyz, np.float64)
    wide = widen(net_idx, net_probs, MAST_FLOOR)
    net_inst = group_instances(xyz, wide == MAST).astype(np.int64)
    cls_inst = np.asarray(classical_inst, np.int64)
    least, w = cfg.min_points, cfg.widths
    out = _groups(cls_inst, xyz, "classical", least, wide, net_probs, verifier, w)
    out += _groups(net_inst, xyz, "net", least, wide, net_probs, verifier, w)
    for c in out:
        other = net_inst if c.source == "classical" else cls_inst
        c.agree = bool((other[c.points] > 0).mean() >= cfg.agree_share)
    conf = net_probs[np.arange(len(net_idx)), net_idx]
    sure = (conf >= cfg.context_confidence) & (net_probs[:, MAST] < MAST_FLOOR)
    context = np.where(sure, net_idx, IGNORE_INDEX).astype(np.uint8)
    p = np.asarray(net_probs, np.float32).copy()
    p[:, MAST] = -1.0
    return ScanCandidates(out, context, p.argmax(axis=1).astype(np.uint8))


def place(feet: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Sensor-frame xy (K, 2) in the map frame of a pose (x, y, heading)."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    f = np.asarray(feet, np.float64).reshape(-1, 2)
    return np.column_stack(
        [pose[0] + c * f[:, 0] - s * f[:, 1], pose[1] + s * f[:, 0] + c * f[:, 1]]
    )


def lateral_limit(mast_lateral: np.ndarray, cfg: TeacherConfig) -> float:
    """How far from the nearest mapped rail a mast may stand: the mapped masts' own 95th
    percentile (``mast_lateral``: each mapped mast's distance to the map's nearest rail) plus
    ``lateral_margin_m``; no limit without mapped masts."""
    if not len(mast_lateral):
        return float("inf")
    return float(np.percentile(mast_lateral, 95)) + cfg.lateral_margin_m


def verdicts(
    sc: ScanCandidates,
    pose: np.ndarray,
    masts: cKDTree | None,
    cfg: TeacherConfig,
    lateral: np.ndarray | None = None,
    lateral_max: float = float("inf"),
) -> np.ndarray:
    """POSITIVE, NEGATIVE or UNSURE per candidate of a scan placed at ``pose`` (``lateral``:
    each placed trunk's distance to the map's nearest rail; module docstring)."""
    n = len(sc.candidates)
    if not n:
        return np.zeros(0, np.int64)
    agree = np.array([c.agree for c in sc.candidates])
    ok = np.array([c.mast_p >= cfg.verifier_min for c in sc.candidates])
    if lateral is not None:
        ok &= np.asarray(lateral) <= lateral_max
    out = np.full(n, UNSURE)
    if masts is None:
        d = np.full(n, np.inf)
    else:
        world = place(np.array([c.foot for c in sc.candidates]), pose)
        d, _ = masts.query(world, distance_upper_bound=cfg.coverage_m)
    near, covered = d <= cfg.radius_m, np.isfinite(d)
    out[ok & (near | agree)] = POSITIVE
    out[~ok & ~covered] = NEGATIVE
    out[~ok & covered & (d > cfg.far_factor * cfg.radius_m)] = NEGATIVE
    return out


def scan_labels(
    xyz: np.ndarray, sc: ScanCandidates, verdict: np.ndarray, cfg: TeacherConfig
) -> tuple[np.ndarray, np.ndarray, Verdicts]:
    """Training labels (N,) uint8, weights (N,) float32 and the counts of one scan."""
    labels = sc.context.copy()
    n = len(labels)
    cand = np.zeros(n, bool)
    for c in sc.candidates:
        cand[c.points] = True
    if cand.any():  # the margin around every candidate: left out
        near = cKDTree(np.asarray(xyz[cand, :2], np.float64))
        d, _ = near.query(np.asarray(xyz[:, :2], np.float64), distance_upper_bound=cfg.margin_m)
        labels[np.isfinite(d)] = IGNORE_INDEX
    pos = np.zeros(n, bool)
    for c, v in zip(sc.candidates, verdict, strict=True):
        if v == NEGATIVE:
            labels[c.points] = sc.other_class[c.points]
    for c, v in zip(sc.candidates, verdict, strict=True):
        if v == UNSURE:
            labels[c.points] = IGNORE_INDEX
        elif v == POSITIVE:
            pos[c.points] = True
    labels[pos] = MAST  # a positive wins where candidates overlap
    src: dict[str, int] = {}
    for c in sc.candidates:
        src[c.source] = src.get(c.source, 0) + 1
    counts = Verdicts(
        int((verdict == POSITIVE).sum()),
        int((verdict == NEGATIVE).sum()),
        int((verdict == UNSURE).sum()),
        int(sum(c.agree for c in sc.candidates)),
        len(sc.candidates),
        src,
    )
    weights = (labels != IGNORE_INDEX).astype(np.float32)
    return labels, weights, counts


def instance_truth(
    inst: np.ndarray, ids: np.ndarray, teacher_labels: np.ndarray, positive: np.ndarray
) -> np.ndarray:
    """Per instance ``ids`` of a model's grouping ``inst``: 1 where at least half of its points
    are the teacher's positives (``positive``), 0 where at least half are labelled and not
    mast by the teacher (a negative or the background), -1 otherwise (the verifier's fit)."""
    out = np.full(len(ids), -1, np.int64)
    for k, i in enumerate(ids):
        m = inst == i
        if positive[m].mean() >= 0.5:
            out[k] = 1
        elif ((teacher_labels[m] != IGNORE_INDEX) & (teacher_labels[m] != MAST)).mean() >= 0.5:
            out[k] = 0
    return out
