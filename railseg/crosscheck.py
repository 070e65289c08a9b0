"""The geometry behind ``--method auto``'s checks (:mod:`railseg.agreement`).

Three facts that the labels alone do not show:

- **Where the teacher is not sure of "other".** The rules label nothing on a track they did
  not find, and there their "other" is silence, not evidence. :func:`excused` runs the rules'
  own track finder on the points the *network* calls rail (gauge-paired lines,
  :func:`railseg.classical.rails.detect_tracks`) and returns the points such a track explains:
  the network's rail points on its rail lines, and, around a track of the network's that the
  teacher did not find, every point nearer to it than to the teacher's tracks. Bright ground
  that a network calls rail forms no gauge-paired lines and stays unexcused.
- **Which masts the network misses.** :func:`missed_instances` splits the teacher's points of
  a class into objects (groups of touching :data:`LINK_M` cells in plan) and counts those of
  which the network labels under :data:`MIN_COVERAGE` of the points: a mast the network does
  not see at all, as on surveys whose masts look unlike any it trained on.
- **Where the teacher has no wires.** :func:`paired_wires`: over a turnout's branch or a track
  the rules did not follow, the teacher labels no wire, and there too its "other" is silence.
  A contact wire with a messenger above it (the pair a catenary system hangs as, 0.2-3 m
  apart) is what the network's wire points form there; a lone band of points does not. Such
  pairs are no spill, and the masts within :data:`REACH_M` of them are not masts that only
  the network sees (:func:`unseen_by_teacher`): they hold those wires.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from railseg import agreement as ag
from railseg import classes
from railseg.classical.rails import detect_tracks
from railseg.classical.rails_config import RailsConfig
from railseg.classical.tracks import Track, resample
from railseg.features import cell_components

#: A network rail point within this (m, in plan) of a rail line of its own tracks is explained
RAIL_TOL = 0.3
#: ... and within this of the line's height (m)
RAIL_DZ = 0.5
#: A track of the network's is one the teacher lacks where its axis lies this far (m) from
#: every axis of the teacher's, on most of its length
NEW_TRACK_M = 1.5
#: Around a track the teacher lacks, points this near its axis (m, in plan) are excused: its
#: wires, cantilevers and masts (masts stand 2.5-4.5 m beside the axis)
REACH_M = 5.0
#: Objects are groups of touching cells of this edge (m, in plan)
LINK_M = 0.8
#: The fewest points an object needs to count
MIN_OBJECT_POINTS = 10
#: An object of which the network labels under this share is missed
MIN_COVERAGE = 0.3
#: Wire points of the network's this far (m, in plan) from every wire point of the teacher's
#: are where the teacher has no wire
NO_TEACHER_WIRE_M = 1.5
#: A contact wire point and a messenger point this near in plan (m) are one pair ...
PAIR_M = 1.0
#: ... when the messenger lies this far above (m; system heights run 0.3-2 m)
SYSTEM_HEIGHT_M = (0.2, 3.0)
#: Neighbours looked at per point for its pair
PAIR_K = 8
#: A teacher that finds at least this many masts in a tile sees its survey's masts: a mast of
#: the network's of which it labels under :data:`MIN_COVERAGE` is taken as it labels it
MIN_TEACHER_OBJECTS = 3


def network_tracks(xyz: np.ndarray, net: np.ndarray, cfg: RailsConfig) -> list[Track]:
    """The tracks whose gauge-paired rail lines the network's rail points form."""
    rails = np.flatnonzero(np.asarray(net) == classes.RAIL)
    if len(rails) < 4 * cfg.min_support:
        return []
    return detect_tracks(np.asarray(xyz, np.float64), cfg, rails)


def _lines(tracks: list[Track], which: str) -> np.ndarray:
    if which == "rails":
        return np.concatenate([resample(r, 0.25) for t in tracks for r in (t.left, t.right)])
    return np.concatenate([resample(t.axis, 0.5) for t in tracks])


def excused(
    xyz: np.ndarray, net: np.ndarray, teacher_tracks: list[Track], cfg: RailsConfig
) -> np.ndarray:
    """(N,) bool: the points where the teacher's "other" is no evidence against the network
    (module docstring)."""
    xyz, net = np.asarray(xyz, np.float64), np.asarray(net)
    out = np.zeros(len(xyz), bool)
    own = network_tracks(xyz, net, cfg)
    if not own:
        return out
    rails = np.flatnonzero(net == classes.RAIL)
    lines = _lines(own, "rails")
    d, j = cKDTree(lines[:, :2]).query(xyz[rails, :2])
    out[rails[(d < RAIL_TOL) & (np.abs(xyz[rails, 2] - lines[j, 2]) < RAIL_DZ)]] = True
    if teacher_tracks:
        theirs = cKDTree(_lines(teacher_tracks, "axis")[:, :2])
        new = [t for t in own if np.median(theirs.query(t.axis[:, :2])[0]) > NEW_TRACK_M]
    else:
        theirs, new = None, own
    if not new:
        return out
    d_new = cKDTree(_lines(new, "axis")[:, :2]).query(xyz[:, :2])[0]
    near = d_new < REACH_M
    if theirs is not None:
        near &= d_new < theirs.query(xyz[:, :2])[0]
    return out | near


def _has_partner(xyz: np.ndarray, pts: np.ndarray, partners: np.ndarray, lo: float, hi: float):
    """(len(pts),) bool: whether one of a point's PAIR_K nearest ``partners`` (in plan, within
    PAIR_M) lies ``lo``..``hi`` m above it."""
    if not len(pts) or not len(partners):
        return np.zeros(len(pts), bool)
    k = min(PAIR_K, len(partners))
    d, j = cKDTree(xyz[partners, :2]).query(xyz[pts, :2], k=k, distance_upper_bound=PAIR_M)
    d, j = d.reshape(len(pts), k), j.reshape(len(pts), k)
    ok = np.isfinite(d)
    dz = np.where(ok, xyz[partners[np.minimum(j, len(partners) - 1)], 2] - xyz[pts, 2, None], 0)
    return (ok & (dz >= lo) & (dz <= hi)).any(axis=1)


def paired_wires(xyz: np.ndarray, net: np.ndarray, teacher: np.ndarray) -> np.ndarray:
    """(N,) bool: the network's contact and catenary wire points where the teacher has no wire
    (:data:`NO_TEACHER_WIRE_M`) that pair with a wire of the other kind (module docstring)."""
    xyz, net = np.asarray(xyz, np.float64), np.asarray(net)
    out = np.zeros(len(xyz), bool)
    contact = np.flatnonzero(net == classes.CONTACT_WIRE)
    messenger = np.flatnonzero(net == classes.CATENARY_WIRE)
    if not len(contact) or not len(messenger):
        return out
    theirs = np.flatnonzero(np.isin(teacher, (classes.CONTACT_WIRE, classes.CATENARY_WIRE)))
    tree = cKDTree(xyz[theirs, :2]) if len(theirs) else None

    def unseen(w: np.ndarray) -> np.ndarray:  # those of ``w`` far from every teacher wire
        if tree is None:
            return w
        return w[
            tree.query(xyz[w, :2], distance_upper_bound=NO_TEACHER_WIRE_M)[0] > NO_TEACHER_WIRE_M
        ]

    lo, hi = SYSTEM_HEIGHT_M
    c, m = unseen(contact), unseen(messenger)
    out[c] = _has_partner(xyz, c, messenger, lo, hi)
    out[m] = _has_partner(xyz, m, contact, -hi, -lo)
    return out


def objects(xy: np.ndarray) -> np.ndarray:
    """An object id per point: points in touching :data:`LINK_M` cells (in plan, the eight
    around a cell included) share one (:func:`railseg.features.cell_components`: linear in
    the points, so a dense mast of thousands of points is a handful of cells)."""
    xy = np.asarray(xy, np.float64)
    if len(xy) == 0:
        return np.zeros(0, np.int64)
    ij = np.floor((xy[:, :2] - xy[:, :2].min(axis=0)) / LINK_M).astype(np.int64)
    return cell_components(ij[:, 0], ij[:, 1])


def _objects_of(
    xyz: np.ndarray, labels: np.ndarray, other: np.ndarray, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The points ``labels`` puts in class ``k``, their object ids, each object's size and
    how many of its points ``other`` puts in ``k`` too."""
    pts = np.flatnonzero(np.asarray(labels) == k)
    ids = objects(np.asarray(xyz)[pts, :2])
    size = np.bincount(ids) if len(ids) else np.zeros(0, np.int64)
    hit = np.bincount(ids, weights=(np.asarray(other)[pts] == k).astype(float), minlength=len(size))
    return pts, ids, size, hit


def missed_instances(
    xyz: np.ndarray, net: np.ndarray, teacher: np.ndarray, k: int
) -> tuple[int, int]:
    """(missed, objects): how many of the teacher's objects of class ``k`` (of at least
    :data:`MIN_OBJECT_POINTS` points) the network labels under :data:`MIN_COVERAGE` of."""
    _, _, size, hit = _objects_of(xyz, teacher, net, k)
    big = size >= MIN_OBJECT_POINTS
    return int(np.count_nonzero(big & (hit < MIN_COVERAGE * size))), int(np.count_nonzero(big))


def seen_in_part(xyz: np.ndarray, net: np.ndarray, teacher: np.ndarray, k: int) -> np.ndarray:
    """(N,) bool: the teacher's points of class ``k`` that the network calls "other", on
    objects of which it labels at least :data:`MIN_COVERAGE` as ``k`` itself (a mast that both
    see, whose foot or top only the teacher labels)."""
    out = np.zeros(len(net), bool)
    pts, ids, size, hit = _objects_of(xyz, teacher, net, k)
    seen = (size >= MIN_OBJECT_POINTS) & (hit >= MIN_COVERAGE * size)
    out[pts[seen[ids] & (np.asarray(net)[pts] == classes.OTHER)]] = True
    return out


def unseen_by_teacher(
    xyz: np.ndarray, net: np.ndarray, teacher: np.ndarray, k: int, excuse: np.ndarray
) -> np.ndarray:
    """(N,) bool: the network's points of class ``k`` on objects of which the teacher labels
    under :data:`MIN_COVERAGE`, in a tile where the teacher finds :data:`MIN_TEACHER_OBJECTS`
    of its own; ``excuse`` points (beside a track the teacher missed) left out."""
    out = np.zeros(len(net), bool)
    if missed_instances(xyz, teacher, teacher, k)[1] < MIN_TEACHER_OBJECTS:
        return out
    pts, ids, size, hit = _objects_of(xyz, net, teacher, k)
    extra = (size >= MIN_OBJECT_POINTS) & (hit < MIN_COVERAGE * size)
    out[pts[extra[ids] & ~np.asarray(excuse)[pts]]] = True
    return out


def auto_checks(
    xyz: np.ndarray,
    net: np.ndarray,
    teacher: np.ndarray,
    teacher_probs: np.ndarray,
    teacher_tracks: list[Track],
    min_confidence: float,
    cfg: RailsConfig,
    net_probs: np.ndarray | None = None,
    min_probability: float = 0.0,
) -> tuple[dict[str, str], np.ndarray]:
    """What ``--method auto`` and ``railseg adapt``'s teacher (with ``--base``) do: the
    classes that fall back (:func:`railseg.agreement.fallback_reasons` with this module's
    checks, class name -> why) and, where masts do not, the points that take the teacher's
    label besides (``also`` of :func:`railseg.agreement.blend`): the masts the network sees
    in part (:func:`seen_in_part`) and those only it sees (:func:`unseen_by_teacher`), but
    for the masts beside the wire pairs the teacher lacks (:func:`paired_wires`); and, with
    ``net_probs``, the points the network puts in a railway class at a probability under
    ``min_probability`` (:func:`railseg.agreement.unsure`)."""
    xyz = np.asarray(xyz, np.float64)
    unsure = ag.unsure(net, net_probs, min_probability)
    pairs = paired_wires(xyz, net, teacher)
    excuse = excused(xyz, net, teacher_tracks, cfg) | pairs
    missed = {classes.MAST: missed_instances(xyz, net, teacher, classes.MAST)}
    why = ag.fallback_reasons(net, teacher, teacher_probs, min_confidence, excuse, missed)
    if classes.NAMES[classes.MAST] in why:
        return why, unsure
    also = seen_in_part(xyz, net, teacher, classes.MAST)
    masts = np.flatnonzero(np.asarray(net) == classes.MAST)
    if pairs.any() and len(masts):  # masts beside those wires hold them
        d = cKDTree(xyz[pairs, :2]).query(xyz[masts, :2], distance_upper_bound=REACH_M)[0]
        excuse[masts[d < REACH_M]] = True  # excuse is this call's own array
    return why, unsure | also | unseen_by_teacher(xyz, net, teacher, classes.MAST, excuse)
