"""OSM XML export of a synthetic network in WGS84, with realistic map errors.

Tracks become ``railway=rail`` ways (switch nodes shared between ways, so a reader must split
ways at shared nodes), switches ``railway=switch`` nodes and masts ``power=catenary_mast``
nodes. The track line is displaced by a smooth field of at most ``meander_m`` (0.3 m), some
masts are left out and some are moved by a few metres, as in real OpenStreetMap data.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from pydantic import BaseModel, Field
from pyproj import CRS, Transformer

from synthetic.limits import SettingError
from synthetic.network import Network


@dataclass
class LocalFrame:
    """Local metric frame: a projected CRS and an origin; local = (E - E0, N - N0, U - U0)."""

    crs: str
    origin: tuple[float, float, float]

    def __post_init__(self) -> None:
        self._fwd = Transformer.from_crs(CRS.from_user_input(self.crs), "EPSG:4326", always_xy=True)

    def to_wgs84(self, xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(lat, lon, alt) of local points (K, 3); alt is U0 + u (no geoid model)."""
        xyz = np.atleast_2d(xyz)
        lon, lat = self._fwd.transform(xyz[:, 0] + self.origin[0], xyz[:, 1] + self.origin[1])
        return np.asarray(lat), np.asarray(lon), xyz[:, 2] + self.origin[2]

    def from_wgs84(self, lat: np.ndarray, lon: np.ndarray, alt: np.ndarray | float = 0.0):
        """Local (K, 3) from WGS84 latitude, longitude and altitude."""
        e, n = self._fwd.transform(np.asarray(lon), np.asarray(lat), direction="INVERSE")
        u = np.broadcast_to(np.asarray(alt, float), np.shape(e)) - self.origin[2]
        return np.column_stack([np.asarray(e) - self.origin[0], np.asarray(n) - self.origin[1], u])

    def to_json(self) -> dict:
        return {"crs": CRS.from_user_input(self.crs).to_string(), "origin": list(self.origin)}


def draw_frame(rng: np.random.Generator, crs: str = "EPSG:25832") -> LocalFrame:
    """A UTM 32N frame with its origin near (600000, 5800000, 40), on whole metres."""
    e0, n0 = 600000 + int(rng.integers(-20000, 20000)), 5800000 + int(rng.integers(-20000, 20000))
    return LocalFrame(crs, (float(e0), float(n0), float(40 + int(rng.integers(0, 60)))))


def meander_field(rng: np.random.Generator, amplitude: float = 0.3, waves: int = 4):
    """A smooth 2D displacement field with |d| <= ``amplitude`` (wavelengths 40-400 m)."""
    ang = rng.uniform(0, 2 * np.pi, (2, waves))
    k = np.c_[np.cos(ang[0]), np.sin(ang[0])] * (2 * np.pi / rng.uniform(40, 400, waves))[:, None]
    u = np.c_[np.cos(ang[1]), np.sin(ang[1])]  # unit displacement direction of each wave
    phase = rng.uniform(0, 2 * np.pi, waves)
    w = rng.uniform(0.3, 1.0, waves)
    w *= amplitude / w.sum()  # |d| <= sum(w) = amplitude

    def field(xy: np.ndarray) -> np.ndarray:
        return (w * np.sin(np.asarray(xy)[:, :2] @ k.T + phase)) @ u

    return field


def _track_node_indices(track: np.ndarray, fixed: list[int], spacing: float) -> np.ndarray:
    """Vertex indices roughly every ``spacing`` metres, always including the ends and ``fixed``."""
    step = max(1, int(round(spacing / np.median(np.linalg.norm(np.diff(track, axis=0), axis=1)))))
    idx = set(range(0, len(track), step)) | {len(track) - 1, *fixed}
    return np.array(sorted(idx))


class MapErrors(BaseModel):
    """How far ``map.osm`` departs from the world (OpenStreetMap's own errors): the share of
    masts left out, the share of the others moved and by how far, and the amplitude of the
    smooth displacement of the rails. The defaults are the trips' usual map."""

    p_missing: float = Field(0.08, ge=0.0, le=1.0)
    p_misplaced: float = Field(0.06, ge=0.0, le=1.0)
    misplace_m: tuple[float, float] = (1.0, 3.0)
    meander_m: float = Field(0.3, ge=0.0, le=10.0)

    @classmethod
    def of_options(
        cls,
        share: float | None,
        moved: float | None,
        offset: float | None,
        rails: float | None,
    ) -> MapErrors | None:
        """The errors of ``python -m synthetic trip``'s map options (None: the usual map):
        the share of masts mapped, the share moved, how far (0.3 m to ``offset``), the rails'
        wander."""
        if share is None and moved is None and offset is None and rails is None:
            return None
        d = cls()
        p_missing = d.p_missing if share is None else 1.0 - share
        p_moved = d.p_misplaced if moved is None else moved
        if p_missing + p_moved > 1.0 + 1e-9:
            raise SettingError("--map-masts-moved is more than the masts kept (--map-masts)")
        span = d.misplace_m if offset is None else (0.3, offset)
        rail = d.meander_m if rails is None else rails
        return cls(p_missing=p_missing, p_misplaced=p_moved, misplace_m=span, meander_m=rail)


def write_osm(
    path: Path,
    net: Network,
    masts: np.ndarray,
    frame: LocalFrame,
    rng: np.random.Generator,
    *,
    meander_m: float = 0.3,
    p_missing: float = 0.08,
    p_misplaced: float = 0.06,
    misplace_m: tuple[float, float] = (1.0, 3.0),
    spacing_m: float = 10.0,
    electrified: bool = True,
    gauge: float = 1.435,
) -> dict:
    """Write ``map.osm``; return the injected map errors (truth for tests and evaluation)."""
    field = meander_field(rng, meander_m)
    ids: dict[tuple, int] = {}  # rounded local xy of shared nodes -> node id
    nodes: list[tuple[int, np.ndarray, dict]] = []
    ways: list[tuple[int, list[int], dict]] = []
    names = {tuple(np.round(v[:2], 6)): k for k, v in net.nodes.items()}
    for wid, (name, ax) in enumerate(sorted(net.tracks.items()), start=1):
        key = [tuple(np.round(p, 6)) for p in ax.xyz[:, :2]]
        fixed = [i for i, kk in enumerate(key) if kk in names]
        refs = []
        for i in _track_node_indices(ax.xyz, fixed, spacing_m):
            kk = key[i]
            if kk not in ids:
                ids[kk] = len(nodes) + 1
                node = names.get(kk, "")
                tags = {"railway": "switch", "ref": node} if node in net.switches else {}
                nodes.append((ids[kk], ax.xyz[i, :2] + field(ax.xyz[i : i + 1])[0], tags))
            refs.append(ids[kk])
        usage = {"A": "main", "B": "main", "C": "branch", "X": "main"}[name]
        tags = {
            "railway": "rail",
            "usage": usage,
            "gauge": str(round(gauge * 1000)),
            "ref": name,
            "electrified": "contact_line" if electrified else "no",
        }
        if name == "X":
            tags["service"] = "crossover"
        ways.append((wid, refs, tags))
    masts = np.asarray(masts, float).reshape(-1, 3)
    fate = rng.random(len(masts))
    missing = fate < p_missing
    misplaced = (fate >= p_missing) & (fate < p_missing + p_misplaced)
    ang = rng.uniform(0, 2 * np.pi, len(masts))
    dist = np.where(misplaced, rng.uniform(*misplace_m, len(masts)), 0.0)
    shift = np.c_[np.cos(ang), np.sin(ang)] * dist[:, None]
    mast_ids = []
    for i in range(len(masts)):
        if missing[i]:
            mast_ids.append(None)
            continue
        mast_ids.append(len(nodes) + 1)
        nodes.append((len(nodes) + 1, masts[i, :2] + shift[i], {"power": "catenary_mast"}))
    lat, lon, _ = frame.to_wgs84(np.array([np.r_[p, 0.0] for _, p, _ in nodes]).reshape(-1, 3))
    _write_xml(path, nodes, lat, lon, ways)
    return {
        "meander_m": meander_m,
        "n_nodes": len(nodes),
        "n_ways": len(ways),
        "mast_node_ids": mast_ids,
        "mast_missing": np.flatnonzero(missing).tolist(),
        "mast_misplaced": np.flatnonzero(misplaced).tolist(),
        "mast_shift_m": shift[misplaced].round(4).tolist(),
    }


def _tags(tags: dict) -> str:
    return "".join(f"\n    <tag k={quoteattr(k)} v={quoteattr(str(v))}/>" for k, v in tags.items())


def _write_xml(path: Path, nodes: list, lat: np.ndarray, lon: np.ndarray, ways: list) -> None:
    out = [
        "<?xml version='1.0' encoding='UTF-8'?>",
        '<osm version="0.6" generator="railseg.synthetic" upload="false">',
        f'  <bounds minlat="{lat.min():.7f}" minlon="{lon.min():.7f}" '
        f'maxlat="{lat.max():.7f}" maxlon="{lon.max():.7f}"/>',
    ]
    for (nid, _, tags), la, lo in zip(nodes, lat, lon, strict=True):
        attrs = f'  <node id="{nid}" version="1" lat="{la:.7f}" lon="{lo:.7f}"'
        out.append(f"{attrs}>{_tags(tags)}\n  </node>" if tags else f"{attrs}/>")
    for wid, refs, tags in ways:
        nds = "".join(f'\n    <nd ref="{r}"/>' for r in refs)
        out.append(f'  <way id="{wid}" version="1">{nds}{_tags(tags)}\n  </way>')
    out.append("</osm>\n")
    Path(path).write_text("\n".join(out), encoding="utf-8")


def dump_frame(path: Path, frame: LocalFrame) -> None:
    """Write ``frame.json``."""
    Path(path).write_text(json.dumps(frame.to_json(), indent=2) + "\n")
