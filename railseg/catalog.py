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


@dataclass(frozen=True)
class TileInfo:
    """What a tile's header says, and the file's identity (size, modification time)."""

    path: Path
    mins: tuple[float, float, float]
    maxs: tuple[float, float, float]
    points: int
    point_format: int
    crs: str | None  # WKT, or None when the file names no CRS
    epsg: int | None
    size: int
    mtime_ns: int

    def overlaps(self, other: TileInfo, buffer: float = 0.0) -> bool:
        """Whether the footprints, this one grown by ``buffer`` m, intersect (xy)."""
        return all(
            self.mins[k] - buffer <= other.maxs[k] and other.mins[k] <= self.maxs[k] + buffer
            for k in (0, 1)
        )

    def same_area(self, other: TileInfo, tol: float = 0.01) -> bool:
        """Whether two tiles cover the same footprint (within ``tol`` m): a duplicate."""
        return all(
            abs(a - b) <= tol
            for a, b in zip(self.mins + self.maxs, other.mins + other.maxs, strict=True)
        )


@dataclass
class Catalog:
    """The tiles of a survey, sorted by path, with the entries that could not be read."""

    root: Path
    tiles: list[TileInfo] = field(default_factory=list)
    skipped: list[tuple[Path, str]] = field(default_factory=list)

    @property
    def points(self) -> int:
        return sum(t.points for t in self.tiles)

    @property
    def epsg(self) -> int | None:
        return self.tiles[0].epsg if self.tiles else None

    def neighbours(self, tile: TileInfo, buffer: float) -> list[TileInfo]:
        """The other tiles whose footprint comes within ``buffer`` m of ``tile``'s."""
        return [t for t in self.tiles if t.path != tile.path and tile.overlaps(t, buffer)]

    def duplicates(self) -> list[tuple[TileInfo, TileInfo]]:
        """Pairs of tiles that cover the same footprint (a copied or re-delivered tile)."""
        out = []
        for i, a in enumerate(self.tiles):
            out += [(a, b) for b in self.tiles[i + 1 :] if a.same_area(b)]
        return out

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
    crs = _crs(path, header)
    return TileInfo(
        path=path,
        mins=tuple(float(v) for v in header.mins),
        maxs=tuple(float(v) for v in header.maxs),
        points=int(header.point_count),
        point_format=int(header.point_format.id),
        crs=crs.to_wkt() if crs is not None else None,
        epsg=crs.to_epsg() if crs is not None else None,
        size=st.st_size,
        mtime_ns=st.st_mtime_ns,
    )


def _crs(path: Path, header: object) -> object | None:
    try:
        return header.parse_crs()
    except Exception as exc:  # noqa: BLE001 - a broken CRS record is the file's fault
        raise InputError(path, f"unreadable CRS record ({exc})") from None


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
