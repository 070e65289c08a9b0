"""Read the railway parts of an OSM XML or PBF file with pyosmium.

Ways tagged ``railway=<type>`` (``rail``; tram, light_rail, subway when asked), nodes tagged
``railway=switch`` and ``power=catenary_mast``. Real extracts clip ways at their boundary, so a
node without a valid location splits its way; runs of fewer than two nodes are dropped.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railseg.errors import InputError

#: Way tags kept as edge attributes.
WAY_TAGS = (
    "railway",
    "gauge",
    "electrified",
    "railway:track_ref",
    "service",
    "usage",
    "ref",
    "name",
)


@dataclass
class OsmWay:
    """One run of located nodes of a railway way."""

    way_id: int
    node_ids: np.ndarray  # int64 (M,)
    lonlat: np.ndarray  # float64 (M, 2)
    tags: dict[str, str]


@dataclass
class OsmRail:
    """The railway content of an OSM file, in WGS84."""

    ways: list[OsmWay] = field(default_factory=list)
    switch_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    switch_lonlat: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    mast_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    mast_lonlat: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    clipped_nodes: int = 0  # way nodes without a location (outside the extract)


def _runs(way_id: int, refs: list, tags: dict[str, str]) -> tuple[list[OsmWay], int]:
    out, ids, ll, missing = [], [], [], 0
    for ref, lon, lat in [*refs, (None, 0.0, 0.0)]:
        if ref is None or not np.isfinite(lon):
            missing += ref is not None
            if len(ids) >= 2:
                out.append(OsmWay(way_id, np.asarray(ids, np.int64), np.asarray(ll), tags))
            ids, ll = [], []
            continue
        ids.append(ref)
        ll.append((lon, lat))
    return out, missing


def read_osm(
    path: Path | str,
    railway: tuple[str, ...] | list[str] = ("rail",),
    exclude_service: tuple[str, ...] | list[str] = (),
) -> OsmRail:
    """Railway ways, switches and masts of an OSM XML (``.osm``) or PBF (``.osm.pbf``) file."""
    import osmium
    from osmium.filter import KeyFilter

    path = Path(path)
    if not path.is_file():
        raise InputError(path, "map file not found")
    if path.stat().st_size == 0:
        raise InputError(path, "map file is empty")
    want, skip = set(railway), set(exclude_service)
    out = OsmRail()
    sw_ids, sw_ll, mast_ids, mast_ll = [], [], [], []
    try:
        fp = osmium.FileProcessor(str(path)).with_locations()
        for obj in fp.with_filter(KeyFilter("railway", "power")):
            if obj.is_node():
                if not obj.location.valid():
                    continue
                loc = (obj.location.lon, obj.location.lat)
                if obj.tags.get("railway") == "switch":
                    sw_ids.append(obj.id)
                    sw_ll.append(loc)
                if obj.tags.get("power") == "catenary_mast":
                    mast_ids.append(obj.id)
                    mast_ll.append(loc)
            elif obj.is_way() and obj.tags.get("railway") in want:
                tags = {k: obj.tags[k] for k in WAY_TAGS if k in obj.tags}
                if tags.get("service") in skip:
                    continue
                nan = float("nan")
                refs = [
                    (n.ref, n.location.lon, n.location.lat)
                    if n.location.valid()
                    else (n.ref, nan, nan)
                    for n in obj.nodes
                ]
                runs, missing = _runs(obj.id, refs, tags)
                out.ways += runs
                out.clipped_nodes += missing
    except (RuntimeError, ValueError, OSError) as exc:
        problem = str(exc).splitlines()[0] if str(exc) else "unreadable"
        raise InputError(path, f"not a readable OSM XML or PBF file ({problem})") from None
    out.switch_ids = np.asarray(sw_ids, np.int64)
    out.switch_lonlat = np.asarray(sw_ll, np.float64).reshape(-1, 2)
    out.mast_ids = np.asarray(mast_ids, np.int64)
    out.mast_lonlat = np.asarray(mast_ll, np.float64).reshape(-1, 2)
    return out


def parse_gauge(value: str | None) -> float:
    """Gauge in metres from an OSM ``gauge`` tag in mm (``1435``, ``1524;1435``); NaN if none."""
    if not value:
        return float("nan")
    try:
        return float(value.split(";")[0].strip()) / 1000.0
    except ValueError:
        return float("nan")
