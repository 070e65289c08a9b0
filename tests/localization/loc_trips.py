"""A hand-made trip folder in the documented layout, written without the synthetic package.

Two straight parallel tracks along local x (y = 0 and y = 4.5 m), irregular poles on both
sides, a train on track 0 at ``speed`` m/s; scans hold a ground grid, pole columns and a few
walls, with no motion distortion (replay them with ``odometry.deskew = False``).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from railseg.localization.config import LocalizationConfig
from railseg.localization.frame import read_frame
from railseg.localization.railgraph import Edge

ORIGIN = (608000.0, 5791000.0, 40.0)
TRACKS_Y = (0.0, 4.5)


def pole_xy(seed: int = 3) -> np.ndarray:
    rng = np.random.default_rng(seed)
    xs = np.cumsum(rng.uniform(25.0, 55.0, 40)) - 60.0
    side = np.where(np.arange(len(xs)) % 2 == 0, -3.2, 7.7)
    return np.column_stack([xs, side])


def _scan(pos: np.ndarray, poles: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    gx = rng.uniform(3.0, 60.0, 600)
    gy = rng.uniform(-12.0, 12.0, 600)
    ground = np.column_stack([gx, gy, np.full(gx.size, -3.8)])
    rel = poles - pos
    near = rel[(rel[:, 0] > 3.0) & (rel[:, 0] < 55.0)]
    cols = []
    for p in near:
        z = np.arange(-3.7, 4.0, 0.12)
        a = rng.uniform(0, 2 * np.pi, len(z))
        cols.append(np.column_stack([p[0] + 0.12 * np.cos(a), p[1] + 0.12 * np.sin(a), z]))
    walls = []
    for wx in np.arange(-200.0, 800.0, 35.0):  # wall faces across the track, far to the side
        x = wx - pos[0]
        if 3.0 < x < 60.0:
            yy, zz = np.meshgrid(np.arange(14.0, 20.0, 0.4), np.arange(-3.5, 2.0, 0.4))
            walls.append(np.column_stack([np.full(yy.size, x), yy.ravel(), zz.ravel()]))
    xyz = np.vstack([ground, *cols, *walls])
    xyz += rng.normal(0.0, 0.01, xyz.shape)
    inten = np.full((len(xyz), 1), 0.5)
    return np.hstack([xyz, inten]).astype(np.float32)


def _osm(path: Path, frame_path: Path, poles: np.ndarray) -> None:
    frame = read_frame(frame_path)
    nodes, ways, nid = [], [], 1
    for wid, y in enumerate(TRACKS_Y, start=1):
        xs = np.arange(-150.0, 800.0, 10.0)
        lon, lat = frame.to_wgs84(np.column_stack([xs, np.full(len(xs), y)]))
        refs = []
        for a, b in zip(lon, lat, strict=True):
            nodes.append(f'<node id="{nid}" lat="{b:.9f}" lon="{a:.9f}"/>')
            refs.append(nid)
            nid += 1
        nd = "".join(f'<nd ref="{r}"/>' for r in refs)
        ways.append(f'<way id="{wid}">{nd}<tag k="railway" v="rail"/></way>')
    lon, lat = frame.to_wgs84(poles)
    for a, b in zip(lon, lat, strict=True):
        nodes.append(f'<node id="{nid}" lat="{b:.9f}" lon="{a:.9f}">'
                     '<tag k="power" v="catenary_mast"/></node>')  # fmt: skip
        nid += 1
    body = "\n".join([*nodes, *ways])
    path.write_text(
        f"<?xml version='1.0' encoding='UTF-8'?>\n<osm version=\"0.6\">\n{body}\n</osm>\n"
    )


def make_trip(root: Path, scans: int = 25, speed: float = 25.0, seed: int = 0,
              poses: bool = True,
              gnss_offset: tuple[float, float] = (0.0, 0.0)) -> Path:  # fmt: skip
    """Write the trip; ``gnss_offset`` (m) moves the first fix (a wrong initial fix)."""
    rng = np.random.default_rng(seed)
    root.mkdir(parents=True, exist_ok=True)
    (root / "velodyne").mkdir(exist_ok=True)
    (root / "frame.json").write_text(json.dumps({"crs": "EPSG:25832", "origin": list(ORIGIN)}))
    poles = pole_xy()
    _osm(root / "map.osm", root / "frame.json", poles)
    times = 0.1 * (np.arange(scans) + 1)
    x = speed * times
    for k in range(scans):
        _scan(np.array([x[k], 0.0]), poles, rng).tofile(root / "velodyne" / f"{k:06d}.bin")
    (root / "times.txt").write_text("".join(f"{t:.6e}\n" for t in times))
    if poses:
        rows = [f"1 0 0 {xk:.6f} 0 1 0 0 0 0 1 0.9" for xk in x]
        (root / "poses.txt").write_text("\n".join(rows) + "\n")
    frame = read_frame(root / "frame.json")
    gt = np.arange(0.0, times[-1] + 1e-9, 1.0)
    gxy = np.column_stack([speed * gt, np.zeros(len(gt))]) + rng.normal(0, 0.2, (len(gt), 2))
    gxy[0] += gnss_offset
    lon, lat = frame.to_wgs84(gxy)
    lines = ["t,lat,lon,alt,std_m"] + [
        f"{t:.3f},{b:.9f},{a:.9f},{ORIGIN[2] + 0.9:.3f},0.300"
        for t, a, b in zip(gt, lon, lat, strict=True)
    ]
    (root / "gnss.csv").write_text("\n".join(lines) + "\n")
    return root


def two_track_edges(x0: float, x1: float) -> list[Edge]:
    """The rail-graph edges of two straight tracks along x from ``x0`` to ``x1`` (1 m vertices):
    track 0 at y = TRACKS_Y[0], track 1 at y = TRACKS_Y[1]."""
    edges = []
    for i, y in enumerate(TRACKS_Y):
        xy = np.column_stack([np.arange(x0, x1 + 1.0), np.full(int(x1 - x0) + 1, y)])
        s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))]
        edges.append(Edge(xy, s, 10 * i, 10 * i + 1, i + 1))
    return edges


def hand_trip_config() -> LocalizationConfig:
    """The settings these trips replay with: no deskew (their scans have no motion
    distortion), 200 particles."""
    cfg = LocalizationConfig()
    cfg.odometry.deskew = False
    cfg.filter.particles = 200
    return cfg
