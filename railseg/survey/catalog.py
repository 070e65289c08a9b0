"""A folder of tiles as one survey: footprints from the headers, neighbours, one CRS.

``index(root)`` reads only the header of every LAS/LAZ/COPC file below ``root`` (recursive;
hidden entries skipped): bounds, point count, point format and CRS. A catalogue whose tiles
carry different CRSs is refused with one line. ``write_index`` saves the footprints as GeoJSON
(a ``crs`` member names the EPSG code, so QGIS places them), atomically.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

from railseg.errors import InputError, RailsegError
from railseg.io.atomic import atomic_path
from railseg.io.las import read_header
from railseg.io.paths import tile_suffix
from railseg.survey.neighbours import FootprintIndex, TileInfo, duplicate_pairs

__all__ = ["Catalog", "TileInfo", "index", "tile_files", "tile_info", "write_index"]


@dataclass
class Catalog:
    """The tiles of a survey, sorted by path, with the entries that could not be read."""

    root: Path
    tiles: list[TileInfo] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)
    _index: tuple = field(default=(), repr=False, compare=False)  # (key, FootprintIndex)

    def footprints(self) -> FootprintIndex:
        """The footprint index of :attr:`tiles` (rebuilt when the list is replaced, changes
        length, or its first or last tile changes)."""
        key = (id(self.tiles), len(self.tiles), *map(id, self.tiles[:1] + self.tiles[-1:]))
        if not self._index or self._index[0] != key:
            self._index = (key, FootprintIndex(self.tiles))
        return self._index[1]

    @property
    def points(self) -> int:
        return sum(t.points for t in self.tiles)

    @property
    def epsg(self) -> int | None:
        """The EPSG code of the survey's CRS: that of the first tile naming one (the tiles
        that name one agree, :func:`index`)."""
        return next((t.epsg for t in self.tiles if t.crs), None)

    @property
    def without_crs(self) -> list[TileInfo]:
        """The tiles that name no CRS, in a survey where others do (taken to share theirs)."""
        named = any(t.crs for t in self.tiles)
        return [t for t in self.tiles if named and not t.crs]

    def neighbours(self, tile: TileInfo, buffer: float) -> list[TileInfo]:
        """The other tiles whose footprint comes within ``buffer`` m of ``tile``'s."""
        near = self.footprints().near(tile, buffer)
        return [self.tiles[i] for i in near if self.tiles[i].path != tile.path]

    def duplicates(self) -> list[tuple[TileInfo, TileInfo]]:
        """Pairs of tiles that cover the same footprint (a copied or re-delivered tile)."""
        return duplicate_pairs(self.tiles, self.footprints())

    def to_geojson(self) -> dict:
        """The footprints as a GeoJSON FeatureCollection in the tiles' CRS."""
        features = []
        for t in self.tiles:
            (x0, y0, _), (x1, y1, _) = t.mins, t.maxs
            ring = [[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
            props = {
                "path": str(t.path.relative_to(self.root)),
                "points": t.points,
                "point_format": t.point_format,
                "zmin": t.mins[2],
                "zmax": t.maxs[2],
                "bytes": t.size,
            }
            geometry = {"type": "Polygon", "coordinates": [ring]}
            features.append({"type": "Feature", "properties": props, "geometry": geometry})
        out: dict = {"type": "FeatureCollection", "name": self.root.name, "features": features}
        if self.epsg is not None:
            crs = {"name": f"urn:ogc:def:crs:EPSG::{self.epsg}"}
            out["crs"] = {"type": "name", "properties": crs}
        return out


def tile_info(path: Path) -> TileInfo:
    """A tile's header summary (the header alone is read and checked)."""
    header = read_header(path)
    st = path.stat()
    wkt, epsg = _crs(path, header)
    return TileInfo(
        path=path,
        mins=tuple(float(v) for v in header.mins),
        maxs=tuple(float(v) for v in header.maxs),
        points=int(header.point_count),
        point_format=int(header.point_format.id),
        crs=wkt,
        epsg=epsg,
        size=st.st_size,
        mtime_ns=st.st_mtime_ns,
    )


def _crs(path: Path, header: object) -> _ParsedCrs:
    """The header's CRS as (WKT, EPSG) or (None, None); parsed once per distinct CRS record,
    since a survey's tiles all carry the same one and parsing costs about 0.5 ms a tile."""
    try:
        key = _crs_key(header)
    except Exception:  # noqa: BLE001 - an odd record: parse it afresh
        key = None
    found = _CRS_SEEN.get(key) if key is not None else None
    if found is None:
        try:
            crs = header.parse_crs()
            found = (crs.to_wkt(), crs.to_epsg()) if crs is not None else (None, None)
        except Exception as exc:  # noqa: BLE001 - a broken CRS record is the file's fault
            found = f"unreadable CRS record ({exc})"
        if key is not None and len(_CRS_SEEN) < 256:
            _CRS_SEEN[key] = found
    if isinstance(found, str):
        raise InputError(path, found) from None
    return found


_ParsedCrs = tuple[str | None, int | None]
_CRS_SEEN: dict[tuple, _ParsedCrs | str] = {}


def _crs_key(header: object) -> tuple:
    """What laspy's ``parse_crs`` reads: the WKT and GeoTIFF key records."""
    from laspy.vlrs.known import GeoKeyDirectoryVlr, WktCoordinateSystemVlr

    records = list(header.vlrs.get_by_id("LASF_Projection"))
    if header.evlrs is not None:
        records += header.evlrs.get_by_id("LASF_Projection")
    return tuple(
        ("wkt", r.string)
        if isinstance(r, WktCoordinateSystemVlr)
        else ("geokeys", tuple((k.id, k.value_offset) for k in r.geo_keys))
        for r in records
        if isinstance(r, WktCoordinateSystemVlr | GeoKeyDirectoryVlr)
    )


def tile_files(root: Path, recursive: bool = True) -> list[Path]:
    """LAS/LAZ/COPC files below ``root`` (hidden entries skipped), sorted."""
    if not root.is_dir():
        raise InputError(root, "not a directory" if root.exists() else "no such directory")
    found = []
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if not d.startswith(".")) if recursive else []
        found += [Path(folder, f) for f in files if not f.startswith(".") and tile_suffix(f)]
    return sorted(found)


def index(root: Path | str, recursive: bool = True) -> Catalog:
    """The catalogue of every tile below ``root``; refuses tiles in more than one CRS."""
    root = Path(root)
    cat = Catalog(root)
    for path in tile_files(root, recursive):
        try:
            cat.tiles.append(tile_info(path))
        except (RailsegError, OSError) as exc:
            cat.skipped.append((path, str(exc)))
    if not cat.tiles:
        raise InputError(root, "holds no readable .las/.laz tiles")
    _check_one_crs(cat)
    return cat


def _check_one_crs(cat: Catalog) -> None:
    import pyproj

    first = next((t for t in cat.tiles if t.crs), None)
    if first is None:
        return
    ref = pyproj.CRS.from_wkt(first.crs)
    for t in cat.tiles:
        if t.crs is None or t.crs == first.crs:
            continue
        if not pyproj.CRS.from_wkt(t.crs).equals(ref, ignore_axis_order=True):
            raise InputError(
                cat.root,
                f"tiles in more than one CRS: {first.path.name} is {ref.name}, "
                f"{t.path.name} is {pyproj.CRS.from_wkt(t.crs).name}; split the folder by CRS",
            )


def write_index(cat: Catalog, path: Path | str) -> Path:
    """Write the footprints as GeoJSON (atomically) and return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(cat.to_geojson(), indent=1))
    return path
