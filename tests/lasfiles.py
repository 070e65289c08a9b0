"""Tiny LAS/LAZ files written with laspy itself (not railseg), for I/O and CLI tests."""

from __future__ import annotations

from pathlib import Path

import laspy
import numpy as np

RD = np.array([85000.0, 446000.0, 5.0])
UTM = np.array([600000.0, 5800000.0, 40.0])
WKT_RD = 'PROJCS["Amersfoort / RD New",GEOGCS["Amersfoort",DATUM["Amersfoort",SPHEROID["Bessel 1841",6377397.155,299.1528128]],PRIMEM["Greenwich",0],UNIT["degree",0.0174532925199433]],PROJECTION["Oblique_Stereographic"],PARAMETER["latitude_of_origin",52.1561605555556],PARAMETER["central_meridian",5.38763888888889],PARAMETER["scale_factor",0.9999079],PARAMETER["false_easting",155000],PARAMETER["false_northing",463000],UNIT["metre",1],AUTHORITY["EPSG","28992"]]'  # noqa: E501


def make_las(
    path: Path,
    *,
    n: int = 500,
    point_format: int = 6,
    origin: np.ndarray = RD,
    seed: int = 0,
    extra: bool = False,
    crs: bool = True,
) -> laspy.LasData:
    """Write a small random LAS/LAZ file with laspy itself (not railseg) and return it."""
    rng = np.random.default_rng(seed)
    version = "1.4" if point_format >= 6 else "1.2"
    header = laspy.LasHeader(point_format=point_format, version=version)
    header.scales = np.array([0.001, 0.001, 0.001])
    header.offsets = np.floor(origin)
    if extra:
        header.add_extra_dims(
            [
                laspy.ExtraBytesParams("reflectance", np.float32, description="test"),
                laspy.ExtraBytesParams("tag", np.uint16),
            ]
        )
    if crs and point_format >= 6:
        import pyproj

        header.add_crs(pyproj.CRS.from_wkt(WKT_RD))
    las = laspy.LasData(header)
    xyz = origin + rng.uniform([0, 0, 0], [50, 50, 10], size=(n, 3))
    las.x, las.y, las.z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    las.intensity = rng.integers(0, 65535, n, dtype=np.uint16)
    las.classification = rng.choice([1, 2, 10, 14, 15], n).astype(np.uint8)
    las.return_number = np.ones(n, dtype=np.uint8)
    las.number_of_returns = np.ones(n, dtype=np.uint8)
    if point_format in (1, 3, 4, 5) or point_format >= 6:
        las.gps_time = np.sort(rng.uniform(1e8, 1e8 + 100, n))
    if point_format in (2, 3, 5, 7, 8, 10):
        las.red = rng.integers(0, 65535, n, dtype=np.uint16)
    if extra:
        las.reflectance = rng.normal(size=n).astype(np.float32)
        las.tag = rng.integers(0, 1000, n, dtype=np.uint16)
    las.write(path)
    return laspy.read(path)
