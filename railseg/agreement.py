"""The network checked against the classical teacher on every tile, and the ``auto`` blend.

The rules estimate their height bands from each tile, so they hold on surveys that the network
was never trained on; the network is better where it has learnt the survey. On every network
run, per tile and railway class, :func:`agreement` is the IoU of the network's and the
teacher's labels over the points where the teacher is confident (its "other" points and the
class points it gives a confidence of at least ``min_confidence``). A class that neither
labels on at least :data:`MIN_POINTS` of those points has no agreement (None): nothing to
compare.

The agreement is what a run reports; it is low both where the network is wrong and where the
teacher is (it misses a track, or half a rail), and on the development families the network
was the better one in most tiles of low agreement (``docs/network.md``). ``--method auto``
therefore falls back on a class only on evidence that the network is the one wrong there
(:func:`fallback_reasons`, on the teacher's confident points):

- **missed**: the network labels under :data:`MIN_COVERAGE` of the teacher's class points;
- **confused**: it labels more than :data:`MAX_CONFUSED` of the teacher's points of one
  railway class as another railway class (both classes fall back: wires called masts);
- **over-labelled**: more than :data:`MAX_SPILL` of its class points lie where the teacher is
  sure of "other" (ballast called rail), leaving out the points that the rules' own track
  finder explains on the network's rails (:func:`railseg.crosscheck.excused`: the rails of a
  track the teacher missed, and the wires and masts beside it; and
  :func:`railseg.crosscheck.paired_wires`: contact and messenger wires where the teacher has
  none);
- **missed objects**: the network misses (labels under a third of) at least
  :data:`MIN_MISSED` of the teacher's masts, and at least :data:`MAX_MISSED_SHARE` of them
  (:func:`railseg.crosscheck.missed_instances`): a mast design it never learnt.

A tile in which the teacher finds no railway at all keeps the network's labels (the teacher
is silent there: a sparse or unusual tile), with a note. :func:`blend` gives the teacher's
labels to the points either of them puts in a class that falls back, and to the points of a
mask (``also``: :func:`railseg.crosscheck.auto_checks`: masts the network sees in part, or
alone).
"""

from __future__ import annotations

import numpy as np

from railseg import classes

#: Fewer points than this in a class's union (over the teacher's confident points): no
#: agreement is measured for it (None).
MIN_POINTS = 50
#: ``auto`` falls back on a class whose teacher points the network labels less than this share
MIN_COVERAGE = 0.3
#: ... or of whose teacher points it labels more than this share as one other railway class
MAX_CONFUSED = 0.5
#: ... or whose network points lie where the teacher is sure of "other" beyond this share
MAX_SPILL = 0.5
#: ... or of whose objects (masts) it misses at least this many
MIN_MISSED = 2
#: ... when they are at least this share of the teacher's objects of the class
MAX_MISSED_SHARE = 1 / 3


def _sure(teacher: np.ndarray, teacher_probs: np.ndarray, min_confidence: float) -> np.ndarray:
    """Where the teacher's probability of its own label is at least ``min_confidence``."""
    conf = np.take_along_axis(np.asarray(teacher_probs), teacher[:, None].astype(np.int64), 1)
    return conf[:, 0] >= min_confidence


def _confident(
    net: np.ndarray, teacher: np.ndarray, teacher_probs: np.ndarray, min_confidence: float
) -> tuple[np.ndarray, np.ndarray]:
    """The network's and the teacher's labels of the points where the teacher's probability
    of its own label is at least ``min_confidence``."""
    net, teacher = np.asarray(net), np.asarray(teacher)
    if len(net) != len(teacher) or len(teacher_probs) != len(teacher):
        raise ValueError("net, teacher and teacher_probs need one row per point")
    sure = _sure(teacher, teacher_probs, min_confidence)
    return net[sure], teacher[sure]


def agreement(
    net: np.ndarray, teacher: np.ndarray, teacher_probs: np.ndarray, min_confidence: float
) -> dict[str, float | None]:
    """Per railway class name: the IoU of ``net`` and ``teacher`` (training indices, (N,))
    over the points where the teacher's probability of its own label is at least
    ``min_confidence``; None where that union holds fewer than :data:`MIN_POINTS` points."""
    n, t = _confident(net, teacher, teacher_probs, min_confidence)
    out: dict[str, float | None] = {}
    for k in classes.RAILWAY_INDICES:
        a, b = n == k, t == k
        union = int(np.count_nonzero(a | b))
        out[classes.NAMES[k]] = (
            None if union < MIN_POINTS else float(np.count_nonzero(a & b) / union)
        )
    return out


def fallback_reasons(
    net: np.ndarray,
    teacher: np.ndarray,
    teacher_probs: np.ndarray,
    min_confidence: float,
    excused: np.ndarray | None = None,
    missed: dict[int, tuple[int, int]] | None = None,
) -> dict[str, str]:
    """Class name -> why ``auto`` takes the teacher's labels for it (module docstring); empty
    where the teacher finds no railway on its confident points.

    ``excused`` (N,) bool: points left out of the over-labelled share
    (:func:`railseg.crosscheck.excused`); ``missed``: class index -> (objects the network
    misses, the teacher's objects) (:func:`railseg.crosscheck.missed_instances`).
    """
    n, t = _confident(net, teacher, teacher_probs, min_confidence)
    if excused is not None:
        excused = np.asarray(excused)[_sure(np.asarray(teacher), teacher_probs, min_confidence)]
    counts = {k: int(np.count_nonzero(t == k)) for k in classes.RAILWAY_INDICES}
    out: dict[str, str] = {}
    if not any(c >= MIN_POINTS for c in counts.values()):
        return out
    names = classes.NAMES
    for k in classes.RAILWAY_INDICES:
        tk = t == k
        if counts[k] >= MIN_POINTS:
            got = n[tk]
            cov = float(np.count_nonzero(got == k) / counts[k])
            if cov < MIN_COVERAGE:
                out.setdefault(names[k], f"the network labels {cov:.0%} of the teacher's points")
            for j in classes.RAILWAY_INDICES:
                share = float(np.count_nonzero(got == j) / counts[k]) if j != k else 0.0
                if share > MAX_CONFUSED:
                    why = f"the network labels {share:.0%} of the teacher's {names[k]} {names[j]}"
                    out.setdefault(names[k], why)
                    out.setdefault(names[j], why)
        nk = n == k
        if counts[k] >= MIN_POINTS and np.count_nonzero(nk) >= MIN_POINTS:
            against = nk & (t == classes.OTHER)
            if excused is not None:
                against &= ~excused
            spill = float(np.count_nonzero(against) / np.count_nonzero(nk))
            if spill > MAX_SPILL:
                why = f"{spill:.0%} of the network's points lie where the teacher is sure of other"
                out.setdefault(names[k], why)
        lost, of = (missed or {}).get(k, (0, 0))
        if lost >= MIN_MISSED and lost >= MAX_MISSED_SHARE * of:
            why = f"the network misses {lost} of the teacher's {of} {names[k]}s"
            out.setdefault(names[k], why)
    return out


def unsure(net: np.ndarray, net_probs: np.ndarray | None, min_probability: float) -> np.ndarray:
    """(N,) bool: the points the network puts in a railway class at a probability of its own
    label under ``min_probability`` (none without ``net_probs``). On every development and
    held-out tile the median rail probability of the network's false rail points (ballast and
    sleepers beside the rails) was 0.57-0.91, of its true ones 0.99-1.00 (``docs/network.md``)."""
    net = np.asarray(net)
    if net_probs is None or min_probability <= 0:
        return np.zeros(len(net), bool)
    own = np.take_along_axis(np.asarray(net_probs), net[:, None].astype(np.int64), 1)[:, 0]
    return np.isin(net, classes.RAILWAY_INDICES) & (own < min_probability)


def teacher_silent(teacher: np.ndarray) -> bool:
    """Whether the teacher labels no railway point at all."""
    return not bool(np.isin(np.asarray(teacher), classes.RAILWAY_INDICES).any())


def blend(
    net: np.ndarray,
    net_probs: np.ndarray | None,
    teacher: np.ndarray,
    teacher_probs: np.ndarray,
    fallback: list[str],
    also: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray | None]:
    """The network's labels (and probabilities), but the teacher's on every point that either
    of them puts in a class of ``fallback`` (names), and where ``also`` (N,) bool is set."""
    ks = [classes.NAMES.index(name) for name in fallback]
    idx = np.array(net, copy=True)
    take = np.isin(net, ks) | np.isin(teacher, ks)
    if also is not None:
        take |= np.asarray(also, bool)
    if not take.any():
        return idx, net_probs
    idx[take] = np.asarray(teacher)[take]
    probs = None
    if net_probs is not None:
        probs = np.array(net_probs, copy=True)
        probs[take] = np.asarray(teacher_probs)[take]
    return idx, probs
