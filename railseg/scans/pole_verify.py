"""An instance-level check of the network's pole instances: is each one a catenary mast?

The scan network labels points; :func:`railseg.scans.labels.group_instances` groups its mast points
into instances. Lamp, lighting and telegraph posts, signal posts and trees are its usual false
masts. A catenary mast differs from them by where it stands and what it carries: predicted
contact and catenary wire points pass within a few metres of it (the cantilever reaches from
the mast to the wire), its top stands above the wires, it is near a track, tall, narrow and
upright. :func:`instance_features` measures these per instance from the scan (:data:`FEATURES`),
and a logistic regression fitted on development trips (``bench/fit_pole_verify.py``; its numbers
in ``railseg/models/pole_verify.json``) gives each instance a probability of being a mast.
:func:`verify_poles` gives back the instances below the model's threshold: their points take
their most probable other class, and instance id 0. With the verifier, points the network
calls other but gives a mast probability of at least MAST_FLOOR are mast points too
(:func:`widen`): faint, far masts are found, and the verifier judges what they make.
:mod:`railseg.scans.pole_portals` then joins the legs of portals.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydantic import Field
from scipy.spatial import cKDTree

from railseg.classes import CATENARY_WIRE, CONTACT_WIRE, MAST, OTHER, RAIL
from railseg.errors import InputError
from railseg.scans.pole_width import MAX_REACH_M, MIN_VISIBLE_WIDTH_M, WidthBounds
from railseg.section import Section

MODEL = Path(__file__).resolve().parents[1] / "models" / "pole_verify.json"
#: per-instance features, in the order of the model's coefficients
FEATURES = (
    "mast_prob",  # mean network mast probability of the instance's points
    "log_points",  # log10 of its point count
    "range_m",  # horizontal distance from the sensor
    "top_m",  # its highest point above the local ground
    "span_m",  # its vertical extent
    "width_m",  # 90th percentile horizontal distance of its points from its axis
    "rail_m",  # horizontal distance from its axis to the nearest predicted rail point
    "wire_m",  # ... to the nearest predicted contact or catenary wire point
    "wire_points",  # log10(1 + predicted wire points within WIRE_NEAR of its axis)
    "top_over_wire_m",  # its top above the median height of the wire points near it
    "wires_at_range",  # log10(1 + wire points of the scan at its range, within WIRE_NEAR m)
)
CAP = 15.0  # m, distances beyond are this
WIRE_NEAR = 4.0  # m
GROUND_NEAR = 2.0  # m, radius around the axis whose lowest points are the ground
MIN_POINTS = 10
#: with the verifier, points the network calls other are mast points too from this mast
#: probability on (more of the faint, far masts found; the verifier judges what they make;
#: 0.15 chosen on development trips 7700-7729 among 0.05, 0.1, 0.15, 0.25 and none)
MAST_FLOOR = 0.15


class ScanPolesConfig(Section):
    """``railseg segment-scans --method net``: what is done after the network."""

    verify_poles: bool = Field(
        True, description="drop pole instances the verifier says are not catenary masts"
    )
    merge_portals: bool = Field(True, description="join the legs of a portal into one instance")
    min_visible_width_m: float = Field(
        MIN_VISIBLE_WIDTH_M,
        ge=0,
        description="with verify_poles: drop pole instances seen narrower than this (m) across "
        "the line of sight, thin posts (railseg/scans/pole_width.py; 0: off)",
    )
    max_reach_m: float = Field(
        MAX_REACH_M,
        gt=0,
        description="with verify_poles: drop pole instances whose points reach farther than "
        "this (m) from their trunk, buildings and canopies (railseg/scans/pole_width.py)",
    )
    verifier: Path | None = Field(
        None, description="verifier JSON (default: the shipped railseg/models/pole_verify.json)"
    )


def expand(z: np.ndarray) -> np.ndarray:
    """Standardised features (K, F) and their pairwise products (i <= j): the model's inputs."""
    i, j = np.triu_indices(z.shape[1])
    return np.hstack([z, z[:, i] * z[:, j]])


@dataclass(frozen=True)
class Verifier:
    """A logistic regression on standardised :data:`FEATURES` and their products
    (:func:`expand`), and its acceptance threshold."""

    mean: np.ndarray
    scale: np.ndarray
    coef: np.ndarray
    intercept: float
    threshold: float

    def probability(self, feats: np.ndarray) -> np.ndarray:
        """P(mast) per row of ``feats`` (K, F)."""
        z = expand((feats - self.mean) / self.scale) @ self.coef + self.intercept
        return 1.0 / (1.0 + np.exp(-z))

    def to_json(self) -> dict:
        """The plain numbers that :func:`load_verifier` reads back."""
        return {
            "mean": self.mean.tolist(),
            "scale": self.scale.tolist(),
            "coef": self.coef.tolist(),
            "intercept": float(self.intercept),
            "threshold": float(self.threshold),
        }


def verifier_from_json(d: dict) -> Verifier:
    """A :class:`Verifier` of its JSON numbers (``Verifier.to_json``), lengths checked."""
    n = len(FEATURES)
    arr = [np.asarray(d[k], np.float64) for k in ("mean", "scale", "coef")]
    if arr[0].shape != (n,) or arr[1].shape != (n,) or arr[2].shape != (n + n * (n + 1) // 2,):
        raise ValueError("mean, scale or coef has the wrong length")
    intercept, threshold = float(d["intercept"]), float(d["threshold"])
    if not all(np.isfinite(a).all() for a in arr) or not np.isfinite(intercept):
        raise ValueError("mean, scale, coef and intercept must be finite numbers")
    if not (arr[1] > 0).all():
        raise ValueError("every scale must be above 0")
    if not 0.0 <= threshold <= 1.0:
        raise ValueError(f"threshold must lie in 0..1 (got {threshold})")
    return Verifier(*arr, intercept, threshold)


def verifier_for(model: Path | str | None, given: Path | str | None = None) -> Path | None:
    """The verifier file to use with scan ``model``: ``given`` (``scans.verifier``), else
    ``MODEL.verify.json`` beside the model when there is one (what ``railseg adapt-scans``
    writes with an adapted model), else None (the shipped one)."""
    if given is not None:
        return Path(given)
    near = beside(model) if model is not None else None
    return near if near is not None and near.is_file() else None


def beside(model: Path | str) -> Path:
    """Where a scan model's own pole verifier is: ``MODEL.verify.json`` beside ``MODEL.onnx``
    (what ``railseg adapt-scans`` writes)."""
    return Path(model).with_suffix(".verify.json")


def load_verifier(path: Path | str | None = None) -> Verifier:
    """The verifier of a JSON file (default: the shipped one), checked against FEATURES."""
    path = Path(path) if path is not None else MODEL
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
        if d["features"] != list(FEATURES):
            raise ValueError(f"features {d['features']} are not {list(FEATURES)}")
        return verifier_from_json(d)
    except OSError as exc:
        raise InputError(path, f"cannot read the pole verifier ({exc.strerror or exc})") from None
    except (ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(path, f"not a pole verifier: {exc}") from None


def _tree(xyz: np.ndarray, mask: np.ndarray) -> tuple[cKDTree | None, np.ndarray]:
    sel = np.flatnonzero(mask)
    return (cKDTree(xyz[sel, :2]) if len(sel) else None), sel


def instance_groups(inst: np.ndarray, min_points: int) -> tuple[np.ndarray, list[np.ndarray]]:
    """Ids with at least ``min_points`` points, and each one's point indices."""
    on = np.flatnonzero(inst > 0)
    order = on[np.argsort(inst[on], kind="stable")]
    ids, start, cnt = np.unique(inst[order], return_index=True, return_counts=True)
    keep = cnt >= min_points
    return ids[keep], [order[s : s + c] for s, c in zip(start[keep], cnt[keep], strict=True)]


def trunk_axis(p: np.ndarray) -> np.ndarray:
    """xy of an instance's trunk: the median of its lower half."""
    z = p[:, 2]
    low = z <= z.min() + 0.5 * (z.max() - z.min())
    return np.median(p[low, :2], axis=0)


def reach(p: np.ndarray, axis: np.ndarray | None = None) -> float:
    """How far an instance's points ``p`` reach from its trunk ``axis`` (default
    :func:`trunk_axis`): the 90th percentile of their horizontal distances (m, ``width_m``)."""
    c = trunk_axis(p) if axis is None else axis
    return float(np.quantile(np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]), 0.9))


class LocalGround:
    """The ground under an instance: the 5 % height quantile of the scan's points within
    GROUND_NEAR of its axis, or its own lowest point where that is lower or none is near."""

    def __init__(self, xyz: np.ndarray) -> None:
        self.xyz, self.order, self.x = xyz, None, None  # sorted by x on the first call

    def __call__(self, axis: np.ndarray, points: np.ndarray) -> float:
        if self.order is None:
            self.order = np.argsort(self.xyz[:, 0], kind="stable")
            self.x = self.xyz[self.order, 0]
        lo, hi = np.searchsorted(self.x, [axis[0] - GROUND_NEAR, axis[0] + GROUND_NEAR])
        box = self.xyz[self.order[lo:hi]]
        box = box[np.hypot(box[:, 0] - axis[0], box[:, 1] - axis[1]) <= GROUND_NEAR]
        ground = float(points[:, 2].min())  # no point near the axis (a bent or hollow one)
        return min(float(np.quantile(box[:, 2], 0.05)), ground) if len(box) else ground


def instance_features(
    xyz: np.ndarray,
    idx: np.ndarray,
    probs: np.ndarray,
    inst: np.ndarray,
    min_points: int = MIN_POINTS,
) -> tuple[np.ndarray, np.ndarray]:
    """(ids (K,), features (K, len(FEATURES))) of the instances of >= ``min_points`` points."""
    ids, members = instance_groups(inst, min_points)
    feats = np.zeros((len(ids), len(FEATURES)))
    if not len(ids):
        return ids, feats
    rails, _ = _tree(xyz, idx == RAIL)
    wires, wsel = _tree(xyz, (idx == CONTACT_WIRE) | (idx == CATENARY_WIRE))
    wire_range = np.sort(np.hypot(xyz[wsel, 0], xyz[wsel, 1]))
    ground_of = LocalGround(xyz)
    for k, mem in enumerate(members):
        p = xyz[mem]
        c = trunk_axis(p)
        ground = ground_of(c, p)
        top = float(p[:, 2].max())
        rail_m = min(float(rails.query(c)[0]), CAP) if rails is not None else CAP
        wire_m, n_wire, over = CAP, 0, -3.0
        if wires is not None:
            wire_m = min(float(wires.query(c)[0]), CAP)
            near = wires.query_ball_point(c, WIRE_NEAR)
            n_wire = len(near)
            if n_wire:
                over = float(np.clip(top - np.median(xyz[wsel[near], 2]), -3.0, 3.0))
        r = float(np.hypot(*c))
        at_range = np.diff(np.searchsorted(wire_range, [r - WIRE_NEAR, r + WIRE_NEAR]))[0]
        feats[k] = (
            probs[mem, MAST].mean(),
            np.log10(len(mem)),
            r,
            top - ground,
            top - float(p[:, 2].min()),
            reach(p, c),
            rail_m,
            wire_m,
            np.log10(1 + n_wire),
            over,
            np.log10(1 + at_range),
        )
    return ids, feats


def widen(idx: np.ndarray, probs: np.ndarray, floor: float = MAST_FLOOR) -> np.ndarray:
    """``idx`` with the points of class other and a mast probability >= ``floor`` as mast."""
    return np.where((idx == OTHER) & (probs[:, MAST] >= floor), MAST, idx).astype(idx.dtype)


def give_back(
    idx: np.ndarray, probs: np.ndarray, inst: np.ndarray, drop: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and ids with the ``drop`` points given their most probable other class, id 0."""
    if not drop.any():
        return idx, inst
    idx, inst = idx.copy(), inst.copy()
    other = probs[drop].astype(np.float32)
    other[:, MAST] = -1.0
    idx[drop] = other.argmax(axis=1).astype(idx.dtype)
    inst[drop] = 0
    return idx, inst


def verify_poles(
    xyz: np.ndarray,
    idx: np.ndarray,
    probs: np.ndarray,
    inst: np.ndarray,
    verifier: Verifier,
    widths: WidthBounds = WidthBounds(),
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and ids with the instances the verifier rejects given back (module docstring),
    those outside the ``widths`` (thin posts, buildings: :mod:`railseg.scans.pole_width`) and
    those of fewer than MIN_POINTS points: too few to judge, so no pole."""
    ids, feats = instance_features(xyz, idx, probs, inst)
    bad = ids
    if len(ids):
        members = instance_groups(inst, MIN_POINTS)[1]
        out = widths.outside(xyz, members, feats[:, FEATURES.index("width_m")])
        bad = ids[(verifier.probability(feats) < verifier.threshold) | out]
    small = np.bincount(inst, minlength=1) < MIN_POINTS
    return give_back(idx, probs, inst, (inst > 0) & (np.isin(inst, bad) | small[inst]))
