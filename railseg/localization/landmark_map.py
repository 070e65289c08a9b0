"""The pole landmark map: its files (OSM masts, a surveyed CSV), clustering, and the comparison
with a synthetic trip's truth masts.

Maps are written as OSM nodes tagged ``power=catenary_mast`` or as a CSV of local ``x,y``; see
docs/architecture.md ("Maps"). A map from a mapping run: :mod:`railseg.localization.landmark_trip`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from pydantic import Field
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from railseg.errors import InputError
from railseg.io.atomic import atomic_path
from railseg.localization.frame import Frame
from railseg.localization.osm import read_osm
from railseg.section import Section


class LandmarkMapConfig(Section):
    cluster_m: float = Field(0.8, gt=0, description="detections closer than this are one pole")
    min_hits: int = Field(3, ge=1, description="detections (scans) a mapped pole needs")
    max_range_m: float = Field(40.0, gt=0, description="detections farther from the sensor unused")
    compare_m: float = Field(1.5, gt=0, description="radius matching map poles to truth (m)")
    deskew: bool = Field(
        True, description="move each detection to the sweep end with the scan's motion"
    )
    sweep_start_deg: float | None = Field(
        None, description="azimuth of a sweep's first column (deg, +y left); null: the trip's"
    )
    sweep_deg: float | None = Field(
        None, gt=0, le=360, description="azimuth swept clockwise per sweep; null: the trip's"
    )


@dataclass
class Landmarks:
    """Mapped poles (P, 2) local xy and the number of scans that saw each."""

    xy: np.ndarray
    hits: np.ndarray


def read_landmarks(path: Path | str, frame: Frame) -> np.ndarray:
    """Poles (P, 2) local xy from an OSM file (``power=catenary_mast``) or a CSV with a header
    ``x,y`` (local metres) or ``lon,lat`` (WGS84 degrees)."""
    path = Path(path)
    if path.suffix.lower() != ".csv":
        osm = read_osm(path, ())
        return frame.to_local(osm.mast_lonlat[:, 0], osm.mast_lonlat[:, 1])
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except FileNotFoundError:
        raise InputError(path, "landmark file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(path, f"cannot read the landmark file ({type(exc).__name__})") from None
    head = [c.strip().lower() for c in lines[0].split(",")] if lines else []
    cols = next((c for c in (("x", "y"), ("lon", "lat")) if set(c) <= set(head)), None)
    if cols is None:
        raise InputError(path, "landmark CSV needs a header with x,y or lon,lat")
    idx = [head.index(c) for c in cols]
    try:
        a = np.array([[float(r.split(",")[i]) for i in idx] for r in lines[1:]]).reshape(-1, 2)
    except (ValueError, IndexError):
        raise InputError(path, "landmark CSV holds a row that is not numbers") from None
    if not np.isfinite(a).all():
        raise InputError(path, "landmark CSV holds NaN or infinite values")
    return a if cols == ("x", "y") else frame.to_local(a[:, 0], a[:, 1])


def cluster_detections(xy: np.ndarray, scan: np.ndarray, radius: float, min_hits: int) -> Landmarks:
    """Single-linkage clusters of detections (D, 2) closer than ``radius``; a cluster seen in
    ``min_hits`` distinct scans becomes a pole at the median of its detections."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    if not len(xy):
        return Landmarks(np.zeros((0, 2)), np.zeros(0, np.int64))
    pairs = cKDTree(xy).query_pairs(radius, output_type="ndarray")
    n = len(xy)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    k, lab = connected_components(graph, directed=False)
    order = np.argsort(lab, kind="stable")
    cut = np.flatnonzero(np.diff(lab[order])) + 1
    centres, hits = [], []
    for members in np.split(order, cut):
        seen = len(np.unique(scan[members]))
        if seen >= min_hits:
            centres.append(np.median(xy[members], axis=0))
            hits.append(seen)
    return Landmarks(np.asarray(centres).reshape(-1, 2), np.asarray(hits, np.int64))


def write_landmarks(path: Path | str, xy: np.ndarray, frame: Frame) -> None:
    """Write poles as OSM XML nodes (``power=catenary_mast``; ``.osm``) or CSV ``x,y``
    (local metres; any other suffix), through a temporary file and a rename."""
    path = Path(path)
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    if path.suffix.lower() == ".osm":
        lon, lat = frame.to_wgs84(xy)
        rows = [
            "<?xml version='1.0' encoding='UTF-8'?>",
            '<osm version="0.6" generator="railseg.localization" upload="false">',
        ]
        tag = f'\n    <tag k="power" v={quoteattr("catenary_mast")}/>\n  </node>'
        for i, (lo, la) in enumerate(zip(lon, lat, strict=True), start=1):
            rows.append(f'  <node id="-{i}" version="1" lat="{la:.9f}" lon="{lo:.9f}">{tag}')
        text = "\n".join([*rows, "</osm>", ""])
    else:
        text = "x,y\n" + "".join(f"{x:.4f},{y:.4f}\n" for x, y in xy)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def truth_masts(trip_dir: Path | str) -> np.ndarray:
    """Truth masts (M, 2) local xy of a synthetic trip (``trip.json``, key ``masts``)."""
    path = Path(trip_dir) / "trip.json"
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(path, f"cannot read the trip's truth ({type(exc).__name__})") from None
    return np.array([m["xy"][:2] for m in meta.get("masts", [])], np.float64).reshape(-1, 2)


def compare_landmarks(map_xy: np.ndarray, truth_xy: np.ndarray, radius: float) -> dict:
    """Match map poles to truth one to one (closest pairs first, within ``radius``) and report
    the position errors of the matches, the missing truth poles and the spurious map poles."""
    a = np.asarray(map_xy, np.float64).reshape(-1, 2)
    b = np.asarray(truth_xy, np.float64).reshape(-1, 2)
    pairs: list[tuple[float, int, int]] = []
    if len(a) and len(b):
        d, j = cKDTree(b).query(a, k=min(4, len(b)), distance_upper_bound=radius)
        d, j = np.asarray(d).reshape(len(a), -1), np.asarray(j).reshape(len(a), -1)
        pairs = sorted(
            (float(d[i, q]), i, int(j[i, q])) for i, q in zip(*np.nonzero(d <= radius), strict=True)
        )
    used_a, used_b, err = set(), set(), []
    for dist, i, k in pairs:
        if i not in used_a and k not in used_b:
            used_a.add(i)
            used_b.add(k)
            err.append(dist)
    e = np.asarray(err)
    stats = (
        {
            "mean_m": float(e.mean()),
            "median_m": float(np.median(e)),
            "rmse_m": float(np.sqrt(np.mean(e**2))),
            "max_m": float(e.max()),
        }
        if len(e)
        else {
            "mean_m": float("nan"),
            "median_m": float("nan"),
            "rmse_m": float("nan"),
            "max_m": float("nan"),
        }
    )
    return {
        "map": len(a),
        "truth": len(b),
        "matched": len(e),
        "missing": len(b) - len(e),
        "spurious": len(a) - len(e),
        "radius_m": float(radius),
        **stats,
    }


def compare_to_trip(
    map_xy: np.ndarray, trip_dir: Path | str, cfg: LandmarkMapConfig | None = None
) -> dict:
    """:func:`compare_landmarks` against a synthetic trip's truth masts within ``compare_m``."""
    cfg = cfg or LandmarkMapConfig()
    return compare_landmarks(map_xy, truth_masts(trip_dir), cfg.compare_m)
