"""The report's tables: one set of columns per layer, shared by the GeoPackage and the CSVs.

Every table is a dict of equal-length numpy columns (:data:`Table`) plus its geometries
(shapely, in the tiles' CRS: local coordinates plus the survey origin). Lengths, heights and
staggers are metres, leans degrees; NaN is a value that could not be measured (empty in the
CSV, NULL in the GeoPackage). Column meanings: docs/ohl.md.
"""

from __future__ import annotations

import numpy as np
import shapely

from railseg.ohl.measure import OhlResult

Table = dict[str, np.ndarray]


def _col(values: list, dtype: object = float) -> np.ndarray:
    return np.array(values, dtype=dtype) if values else np.zeros(0, dtype=dtype)


def masts(r: OhlResult) -> tuple[Table, np.ndarray]:
    o = r.survey.origin
    m = r.masts
    cols = {
        "mast": _col(list(range(1, len(m) + 1)), np.int64),
        "track": _col([x.track + 1 for x in m], np.int64),
        "station_m": _col([x.station for x in m]),
        "offset_m": _col([x.offset for x in m]),
        "x": _col([x.xyz[0] + o[0] for x in m]),
        "y": _col([x.xyz[1] + o[1] for x in m]),
        "z_ground": _col([x.xyz[2] + o[2] for x in m]),
        "height_m": _col([x.height for x in m]),
        "lean_deg": _col([x.lean for x in m]),
        "lean_along_deg": _col([x.lean_along for x in m]),
        "lean_across_deg": _col([x.lean_across for x in m]),
        "lean_sigma_deg": _col([x.lean_sigma for x in m]),
        "position_sigma_m": _col([x.position_sigma for x in m]),
        "points": _col([x.points for x in m], np.int64),
    }
    geom = shapely.points(np.column_stack([cols["x"], cols["y"], cols["z_ground"]]))
    return cols, np.atleast_1d(geom)


def _along(r: OhlResult, track: int, s0: float, s1: float) -> np.ndarray:
    f = r.frames[track]
    sel = (f.s >= s0) & (f.s <= s1)
    pts = f.a[sel] + r.survey.origin
    return (
        pts
        if len(pts) >= 2
        else np.vstack([f.a[np.argmin(np.abs(f.s - s0))]] * 2) + r.survey.origin
    )


def spans(r: OhlResult) -> tuple[Table, np.ndarray]:
    sp = r.spans
    count = {}
    for e in r.exceedances:
        for j, x in enumerate(sp):
            if x.track == e.track and x.s0 <= e.station <= x.s1:
                count[j] = count.get(j, 0) + 1
                break
    names = (
        "height_min", "height_max", "height_support0", "height_support1", "height_mid",
        "stagger_support0", "stagger_support1", "stagger_amplitude", "messenger_sag",
        "system_height0", "system_height1",
    )  # fmt: skip
    cols = {
        "span": _col(list(range(1, len(sp) + 1)), np.int64),
        "track": _col([x.track + 1 for x in sp], np.int64),
        "status": _col(["electrified" if x.electrified else "not electrified" for x in sp], object),
        "station0_m": _col([x.s0 for x in sp]),
        "station1_m": _col([x.s1 for x in sp]),
        "length_m": _col([x.length for x in sp]),
        **{f"{n}_m": _col([getattr(x, n) for x in sp]) for n in names},
        "wire_found": _col([x.wire_found for x in sp]),
        "objects": _col([x.objects for x in sp], np.int64),
        "closest_object_m": _col([x.closest_object for x in sp]),
        "exceedances": _col([count.get(j, 0) for j in range(len(sp))], np.int64),
    }
    geom = [shapely.linestrings(_along(r, x.track, x.s0, x.s1)) for x in sp]
    return cols, np.array(geom, dtype=object)


def exceedances(r: OhlResult) -> tuple[Table, np.ndarray]:
    o = r.survey.origin
    e = r.exceedances
    xyz = np.array([x.xyz + o for x in e]) if e else np.zeros((0, 3))
    cols = {
        "kind": _col([x.kind for x in e], object),
        "track": _col([x.track + 1 for x in e], np.int64),
        "station_m": _col([x.station for x in e]),
        "value": _col([x.value for x in e]),
        "limit": _col([x.limit for x in e]),
        "extent_m": _col([x.extent_m for x in e]),
        "detail": _col([x.detail for x in e], object),
        "x": xyz[:, 0],
        "y": xyz[:, 1],
        "z": xyz[:, 2],
    }
    return cols, np.array([shapely.points(p) for p in xyz], dtype=object)


def profile(r: OhlResult) -> Table:
    """Every metre of every track: the per-metre figures (CSV only)."""
    o = r.survey.origin
    rows: dict[str, list] = {
        k: []
        for k in (
            "track", "station_m", "x", "y", "z_rail", "contact_height_m", "stagger_m",
            "messenger_height_m", "design_height_m", "in_switch",
        )
    }  # fmt: skip
    for i, f in enumerate(r.frames):
        n = len(f)
        rows["track"].append(np.full(n, i + 1))
        rows["station_m"].append(f.s)
        for k, name in enumerate(("x", "y", "z_rail")):
            rows[name].append(f.a[:, k] + o[k])
        rows["contact_height_m"].append(r.contact[i].height)
        rows["stagger_m"].append(r.contact[i].stagger)
        rows["messenger_height_m"].append(r.messenger[i].height)
        rows["design_height_m"].append(np.full(n, r.design_heights[i]))
        rows["in_switch"].append(f.switch.astype(np.int64))
    return {k: np.concatenate(v) if v else np.zeros(0) for k, v in rows.items()}


def wires(r: OhlResult) -> tuple[Table, np.ndarray]:
    """The measured wires as 3D polylines, one per stretch where each was found."""
    o = r.survey.origin
    cols: dict[str, list] = {"track": [], "wire": [], "station0_m": [], "station1_m": []}
    geom = []
    for i, f in enumerate(r.frames):
        for kind, w in (("contact", r.contact[i]), ("messenger", r.messenger[i])):
            p = f.a + w.stagger[:, None] * f.c + w.height[:, None] * f.u + o
            edges = np.flatnonzero(np.diff(np.r_[0, w.found.astype(np.int8), 0]))
            for a, b in zip(edges[::2], edges[1::2], strict=True):
                if b - a < 2:
                    continue
                cols["track"].append(i + 1)
                cols["wire"].append(kind)
                cols["station0_m"].append(f.s[a])
                cols["station1_m"].append(f.s[b - 1])
                geom.append(shapely.linestrings(p[a:b]))
    out = {
        "track": _col(cols["track"], np.int64),
        "wire": _col(cols["wire"], object),
        "station0_m": _col(cols["station0_m"]),
        "station1_m": _col(cols["station1_m"]),
    }
    return out, np.array(geom, dtype=object)
