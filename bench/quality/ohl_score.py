"""Score a ``railseg ohl`` result against the truth of a synthetic world (``python -m synthetic
world``): wire height and stagger every metre, masts, and the injected faults.

Truth per metre: at each station of a truth track the true contact wire's height above the
centre line's top of rail and its offset in plan square to the track, both read off the wire
polyline (densified to 5 cm) where it crosses the station's normal plane: the same
definitions as :mod:`railseg.ohl.frames`. A measured track is matched to the truth track whose
centre line lies within ``MATCH_M`` of most of its stations; each measured metre to the nearest
truth station.

Exceedances: one of a kind that finds an injected fault within ``FAULT_M`` of it found that
fault. Of the rest, a stagger exceedance where the truth's own stagger breaks the limit within
``TRUTH_NEAR_M`` metres is the world's (``truth_exceedances``: a line drawn beyond the limit,
as a long span on a curve where the generator left a support out); every other one is false.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from railseg.ohl.measure import OhlResult

MATCH_M = 0.5  # a measured centre within this of a truth centre is on that track (m)
MAST_M = 0.3  # a measured mast within this of a true mast found it (m)
FAULT_M = 30.0  # an exceedance within this of a fault (along the track, m) found it
TRUTH_NEAR_M = 3  # metres either side where the truth's own stagger is looked at


def _dense(poly: np.ndarray, step: float = 0.05) -> np.ndarray:
    d = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    s = np.r_[0, np.cumsum(d)]
    t = np.arange(0, s[-1], step)
    return np.column_stack([np.interp(t, s, poly[:, k]) for k in range(3)])


def truth_profiles(world: Path) -> list[dict]:
    """Per truth track: centre (M, 3), tangent (M, 2), true height and stagger (M,), and the
    centre's cKDTree in plan (``tree``)."""
    data = json.loads((world / "truth" / "ohl.json").read_text())
    out = []
    for ax in data["axes"]:
        a, t = np.array(ax["centre_line"]), np.array(ax["tangent"])
        t = t / np.linalg.norm(t, axis=1, keepdims=True)
        n = np.column_stack([-t[:, 1], t[:, 0]])
        h, st = np.full(len(a), np.nan), np.full(len(a), np.nan)
        tree = cKDTree(a[:, :2])
        for wire in ax["contact_wires"]:
            w = _dense(np.array(wire))
            _, k = tree.query(w[:, :2])
            d = w - a[k]
            along = np.einsum("ij,ij->i", d[:, :2], t[k])
            best = {}
            for j in np.argsort(np.abs(along)):
                if abs(along[j]) > 0.06:
                    break
                best.setdefault(int(k[j]), j)
            for kk, j in best.items():
                h[kk] = d[j, 2]
                st[kk] = float(d[j, :2] @ n[kk])
        out.append({"a": a, "t": t, "height": h, "stagger": st, "tree": tree})
    return out


def _wire_errors(r: OhlResult, truth: list[dict]) -> dict:
    o = r.survey.origin
    trees = [tr["tree"] for tr in truth]
    dh, ds = [], []
    for i, f in enumerate(r.frames):
        a = f.a + o
        dists = [tr.query(a[:, :2])[0] for tr in trees]
        j = int(np.argmin([np.median(d) for d in dists]))
        if np.median(dists[j]) > MATCH_M:
            continue
        d, k = trees[j].query(a[:, :2])
        tr = truth[j]
        ok = (d < MATCH_M) & r.contact[i].found & np.isfinite(tr["height"][k])
        # the truth's tangent may run the other way: stagger is signed to the left of each
        sign = np.sign(np.einsum("ij,ij->i", f.t[:, :2], tr["t"][k]))
        dh.append(r.contact[i].height[ok] - tr["height"][k[ok]])
        ds.append(r.contact[i].stagger[ok] - sign[ok] * tr["stagger"][k[ok]])
    dh = np.concatenate(dh) if dh else np.zeros(0)
    ds = np.concatenate(ds) if ds else np.zeros(0)
    rms = lambda v: float(np.sqrt(np.mean(v**2))) if len(v) else float("nan")  # noqa: E731
    return {
        "metres": int(len(dh)),
        "height_rms_m": rms(dh),
        "height_bias_m": float(np.mean(dh)) if len(dh) else float("nan"),
        "stagger_rms_m": rms(ds),
    }


def _true_masts(world: Path, covered: np.ndarray) -> list[dict]:
    with (world / "truth" / "masts.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    keep = []
    for m in rows:
        xy = np.array([float(m["x"]), float(m["y"])])
        if any((b[0] <= xy[0] <= b[2]) and (b[1] <= xy[1] <= b[3]) for b in covered):
            keep.append(m)
    return keep


def _mast_scores(r: OhlResult, world: Path, truth: list[dict]) -> dict:
    tiles = json.loads((world / "world.json").read_text())["tiles"]
    covered = np.array([t["bbox"] for t in tiles], float)
    true = _true_masts(world, covered)
    o = r.survey.origin
    est = np.array([m.xyz[:2] + o[:2] for m in r.masts]).reshape(-1, 2)
    txy = np.array([[float(m["x"]), float(m["y"])] for m in true]).reshape(-1, 2)
    if not len(txy) or not len(est):
        return {"true_masts": len(txy), "found": len(est)}
    d, j = cKDTree(est).query(txy)
    hit = d <= MAST_M
    de, _ = cKDTree(txy).query(est)
    lean_err = []
    for ti in np.flatnonzero(d <= 1.0):
        tm, em = true[ti], r.masts[j[ti]]
        ax = truth[int(tm["axis"])]
        _, k = ax["tree"].query(txy[ti])
        t = ax["t"][k]
        n = np.array([-t[1], t[0]])
        tv = np.tan(np.radians(float(tm["lean_along_deg"]))) * t
        tv = tv + np.tan(np.radians(float(tm["lean_across_deg"]))) * n
        f = r.frames[em.track]
        kk = int(np.argmin(np.abs(f.s - em.station)))
        t2 = f.t[kk, :2] / np.linalg.norm(f.t[kk, :2])
        n2 = np.array([-t2[1], t2[0]])
        ev = np.tan(np.radians(em.lean_along)) * t2 + np.tan(np.radians(em.lean_across)) * n2
        if np.isfinite(ev).all():  # a leg of too few points has no lean
            lean_err.append(np.degrees(np.arctan(np.linalg.norm(ev - tv))))
    near = d[d <= 1.0]
    return {
        "true_masts": len(txy),
        "found": len(est),
        "recall_0.3m": float(hit.mean()),
        "spurious": float(np.mean(de > MAST_M)),
        "position_rms_m": float(np.sqrt(np.mean(near**2))) if len(near) else float("nan"),
        "lean_rms_deg": float(np.sqrt(np.mean(np.square(lean_err)))) if lean_err else float("nan"),
        "leans": len(lean_err),
    }


#: the exceedance kinds that find each kind of fault
FINDS = {
    "low-wire": ("height_deviation", "low_wire"),
    "stagger": ("stagger",),
    "lean": ("mast_lean",),
    "tree": ("object",),
}


def _truth_beyond(r: OhlResult, truth: list[dict], xy: np.ndarray) -> bool:
    """Whether the truth's own stagger breaks the limit within ``TRUTH_NEAR_M`` of the wire
    point ``xy`` (a world's overhead line as drawn, not a measuring error: a long span on a
    curve where a support was left out)."""
    limit = r.config.contact_wire.max_stagger_m
    for tr in truth:
        d, k = tr["tree"].query(xy)
        if d > MATCH_M + limit + 1.0:
            continue
        near = tr["stagger"][max(0, k - TRUTH_NEAR_M) : k + TRUTH_NEAR_M + 1]
        if np.nanmax(np.abs(near), initial=0.0) > limit:
            return True
    return False


def _fault_scores(r: OhlResult, world: Path, truth: list[dict]) -> dict:
    faults = json.loads((world / "truth" / "faults.json").read_text())["faults"]
    o = r.survey.origin
    exc = [(e.kind, e.xyz[:2] + o[:2]) for e in r.exceedances]
    used = np.zeros(len(exc), bool)
    found = {}
    for fl in faults:
        xy = np.array(fl["xy"][:2], float)
        hits = [
            k
            for k, (kind, p) in enumerate(exc)
            if kind in FINDS[fl["kind"]] and np.linalg.norm(p - xy) <= FAULT_M
        ]
        found[fl["kind"]] = bool(hits)
        used[hits] = True
    real = [k for k in np.flatnonzero(~used) if exc[k][0] == "stagger"]
    real = [k for k in real if _truth_beyond(r, truth, exc[k][1])]
    used[real] = True
    false = [exc[k][0] for k in np.flatnonzero(~used)]
    return {
        "faults": found,
        "false_exceedances": false,
        "truth_exceedances": [exc[k][0] for k in real],
    }


def score(r: OhlResult, world: Path) -> dict:
    """Every figure of the bench for one world (module docstring)."""
    truth = truth_profiles(world)
    return {
        **_wire_errors(r, truth),
        **_mast_scores(r, world, truth),
        **_fault_scores(r, world, truth),
    }
