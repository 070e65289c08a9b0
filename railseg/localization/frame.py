"""The trip's local metric frame (``frame.json``) and WGS84 transforms (pyproj).

``frame.json`` holds a pyproj CRS string and an origin ``[E0, N0, U0]``; local = world - origin
(docs/architecture.md, "File formats"). A frame can also be a plain EPSG code with a zero origin.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pyproj import CRS, Transformer
from pyproj.exceptions import CRSError

from railseg.errors import InputError


@dataclass
class Frame:
    """A projected CRS and an origin; local = (E - E0, N - N0, U - U0)."""

    crs: CRS
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    source: str = "<frame>"

    def __post_init__(self) -> None:
        self.origin = np.asarray(self.origin, np.float64).reshape(3)
        self._geo = Transformer.from_crs("EPSG:4326", self.crs, always_xy=True)

    def to_local(self, lon: np.ndarray, lat: np.ndarray) -> np.ndarray:
        """Local (K, 2) easting/northing minus the origin, from WGS84 degrees."""
        e, n = self._geo.transform(np.asarray(lon, np.float64), np.asarray(lat, np.float64))
        e, n = np.atleast_1d(e), np.atleast_1d(n)
        return np.column_stack([e - self.origin[0], n - self.origin[1]])

    def to_wgs84(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lon, lat) in degrees of local points (K, 2)."""
        xy = np.asarray(xy, np.float64).reshape(-1, 2)
        lon, lat = self._geo.transform(
            xy[:, 0] + self.origin[0], xy[:, 1] + self.origin[1], direction="INVERSE"
        )
        return np.atleast_1d(np.asarray(lon)), np.atleast_1d(np.asarray(lat))

    def to_json(self) -> dict:
        """The ``frame.json`` mapping of this frame."""
        return {"crs": self.crs.to_string(), "origin": [float(v) for v in self.origin]}


def parse_crs(value: object, source: object = "<crs>") -> CRS:
    """A projected pyproj CRS from a string or EPSG code; InputError if unknown or geographic."""
    try:
        text = str(value).strip()
        crs = CRS.from_user_input(f"EPSG:{text}" if text.isdigit() else text)
    except (CRSError, TypeError, ValueError):
        raise InputError(source, f"unknown CRS {value!r}") from None
    if not crs.is_projected:
        raise InputError(source, f"CRS {value!r} is not a projected (metric) CRS")
    return crs


def frame_from_epsg(code: int | str, origin: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Frame:
    """A frame in a configured EPSG code (``3067`` or ``"EPSG:3067"``), origin zero by default."""
    name = f"EPSG:{code}" if str(code).isdigit() else str(code)
    return Frame(parse_crs(code, name), np.asarray(origin, float), name)


def read_frame(path: Path | str) -> Frame:
    """Read ``frame.json``; one-line InputError for a missing file, bad JSON, a missing ``crs`` or
    ``origin`` (never taken as zero: an origin is what makes the local frame), or an unknown CRS."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(path, "frame file not found") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(path, f"cannot read the frame ({type(exc).__name__})") from None
    need = "it needs a 'crs' and an 'origin' [E0, N0, U0]"
    if not isinstance(data, dict) or "crs" not in data:
        raise InputError(path, f"frame.json has no 'crs': {need}")
    if "origin" not in data:
        raise InputError(path, f"frame.json has no 'origin': {need} (it is never taken as zero)")
    origin = data["origin"]
    try:
        origin = np.asarray(origin, np.float64).reshape(3)
    except (TypeError, ValueError):
        raise InputError(path, f"origin must be three numbers (got {origin!r})") from None
    if not np.isfinite(origin).all():
        raise InputError(path, "origin is not finite")
    return Frame(parse_crs(data["crs"], path), origin, str(path))


def as_frame(frame_or_epsg: Frame | int | str | Path) -> Frame:
    """A Frame from a Frame, an EPSG code (int or ``"EPSG:n"``), or a ``frame.json`` path."""
    if isinstance(frame_or_epsg, Frame):
        return frame_or_epsg
    if isinstance(frame_or_epsg, int):
        return frame_from_epsg(frame_or_epsg)
    text = str(frame_or_epsg)
    if isinstance(frame_or_epsg, Path) or text.endswith(".json"):
        return read_frame(text)
    return frame_from_epsg(text)
