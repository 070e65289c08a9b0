"""Train LiDAR, ray-cast with open3d's RaycastingScene; sensor presets in synthetic.sensors.

A porous surface (vegetation, fences) returns a share of the pulse and passes the rest on.
Wires are cast as tubes of radius ``wire_radius_m``, kept where the beam footprint (divergence
x range) overlaps the real wire, which takes its share from the surfaces behind. Up to three
echoes per ray (wire, two solid, or the own train); synthetic.scan_effects picks the reported
ones. Each column is cast from its own pose (motion distortion); ``deskewed`` writes the points
in the sweep-end frame.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import open3d as o3d
from pydantic import BaseModel

from railseg.classes import semantic_kitti_join
from synthetic.scan_effects import (
    beam_gains,
    choose_returns,
    detect_probability,
    ego_hits,
    merge_solid,
    range_sigma,
    signal,
)
from synthetic.sensors import EGO_CODE
from synthetic.wire import Wire

#: Diffuse reflectivity per LAS code (1 = bright; 65 pole, 66 signal, 67 cabinet, 68 trough,
#: 69 train and 99 own roof painted metal); codes not listed use ``_DEFAULT_REFL``.
_REFL = {1: 0.3, 2: 0.2, 3: 0.4, 4: 0.45, 5: 0.5, 6: 0.3, 10: 0.6, 13: 0.35, 14: 0.45,
         15: 0.35, 17: 0.25, 64: 0.4, 65: 0.35, 66: 0.4, 67: 0.35, 68: 0.3, 69: 0.3,
         99: 0.3}  # fmt: skip
_DEFAULT_REFL = 0.3


class LidarConfig(BaseModel):
    """Sensor model; the defaults are the ``generic`` sensor (seed 001's: 64 even beams over
    -25..+15 deg, 1024 columns over a 120 deg window); presets come from
    :func:`synthetic.sensors.preset_fields`."""

    sensor: str = "generic"
    channels: int = 64
    columns: int = 1024  # over the window, or per revolution if columns_per_rev
    columns_per_rev: bool = False
    hfov_deg: float = 120.0  # azimuth window centred ahead
    vfov_deg: tuple[float, float] = (-25.0, 15.0)
    elevations_deg: tuple[float, ...] | None = None  # beam table (top first); None: even
    rate_hz: float = 10.0
    min_range_m: float = 1.0
    max_range_m: float = 200.0
    range_10pct_m: float = 120.0  # 10 % target detected with probability 0.9
    range_noise_m: float = 0.02  # 1 sigma, strong echo
    noise_weak_m: float = 0.02  # 1 sigma at the detection limit
    dropout: float = 0.002  # extra random missing returns
    beam_gain_sigma: float = 0.1  # per-beam sensitivity spread
    beam_seed: int = 0
    divergence_mrad: float = 3.0
    wire_radius_m: float = 0.1
    dual: str = ""  # what the unit's dual mode reports: "", "second" or "last"
    dual_returns: bool = False
    motion_distortion: bool = True
    deskewed: bool = False
    ego: Literal["label", "mask", "none"] = "label"
    ego_ahead_m: float = 0.3  # own train's roof reaches this far ahead of the sensor
    ego_mount_m: float = 0.4  # sensor above the roof
    ego_half_width_m: float = 1.45
    ego_length_m: float = 20.0
    height_m: float = 3.8  # sensor above rail top


def elevations(cfg: LidarConfig) -> np.ndarray:
    """Beam elevations (degrees), top beam first."""
    if cfg.elevations_deg is not None:
        return np.asarray(cfg.elevations_deg, np.float64)
    return np.linspace(cfg.vfov_deg[1], cfg.vfov_deg[0], cfg.channels)


def column_azimuths(cfg: LidarConfig) -> tuple[np.ndarray, np.ndarray]:
    """Azimuth (radians, +y left) of each cast column and its time as a fraction of the sweep.

    Per revolution, columns run clockwise seen from above, from behind over the left and the
    front to the right; the window keeps those within ``hfov_deg / 2`` of straight ahead.
    """
    n = cfg.columns
    if not cfg.columns_per_rev:
        return np.radians(np.linspace(cfg.hfov_deg / 2, -cfg.hfov_deg / 2, n)), np.arange(n) / n
    j = np.arange(n)
    az = np.pi - 2 * np.pi * (j + 0.5) / n
    keep = np.abs(az) <= np.radians(cfg.hfov_deg) / 2 + 1e-12
    keep[np.argmin(np.abs(az))] = True  # a window narrower than a column keeps one
    return az[keep], j[keep] / n


def ray_directions(cfg: LidarConfig) -> np.ndarray:
    """Unit ray directions (channels * columns, 3) in the sensor frame, row-major, top row first."""
    el = np.radians(elevations(cfg))
    az = column_azimuths(cfg)[0]
    e, a = np.meshgrid(el, az, indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], -1).reshape(-1, 3)


def tube_mesh(wires: list[Wire], radius: float, sides: int = 6) -> tuple[np.ndarray, ...]:
    """Prisms around wire polylines: vertices, triangles and per-triangle code, instance,
    diameter and axis segment (T, 2, 3)."""
    verts, tris, codes, inst, diam, segs = [], [], [], [], [], []
    ang = 2 * np.pi * np.arange(sides) / sides
    base = 0
    for w in wires:
        p = np.asarray(w.points, dtype=np.float64)
        t = np.gradient(p, axis=0)
        t /= np.linalg.norm(t, axis=1, keepdims=True)
        a = np.cross(t, [0.0, 0.0, 1.0])
        a /= np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-9)
        b = np.cross(t, a)
        ring = p[:, None] + radius * (
            np.cos(ang)[None, :, None] * a[:, None] + np.sin(ang)[None, :, None] * b[:, None]
        )
        verts.append(ring.reshape(-1, 3))
        i, k = np.meshgrid(np.arange(len(p) - 1), np.arange(sides), indexing="ij")
        v00, v01 = base + i * sides + k, base + i * sides + (k + 1) % sides
        v10, v11 = v00 + sides, v01 + sides
        f = np.concatenate([np.stack([v00, v10, v11], -1), np.stack([v00, v11, v01], -1)], 1)
        tris.append(f.reshape(-1, 3))
        n = len(tris[-1])
        codes.append(np.full(n, w.code, np.uint8))
        inst.append(np.full(n, w.instance, np.uint32))
        diam.append(np.full(n, w.diameter, np.float32))
        seg = np.stack([p[:-1], p[1:]], 1)
        segs.append(np.repeat(seg, 2 * sides, axis=0))
        base += len(p) * sides
    if not verts:
        empty = (np.zeros(0, d) for d in ("u1", "u4", "f4"))
        return np.zeros((0, 3)), np.zeros((0, 3), np.int32), *empty, np.zeros((0, 2, 3))
    return tuple(np.concatenate(x) for x in (verts, tris, codes, inst, diam, segs))


def _closest_approach(o: np.ndarray, d: np.ndarray, seg: np.ndarray) -> tuple[np.ndarray, ...]:
    """Ray parameter of the closest approach to each segment's line, and that distance."""
    e, w0 = seg[:, 1] - seg[:, 0], o - seg[:, 0]
    b, c = np.einsum("ij,ij->i", d, e), np.einsum("ij,ij->i", e, e)
    dd, ee = np.einsum("ij,ij->i", d, w0), np.einsum("ij,ij->i", e, w0)
    den = np.maximum(c - b * b, 1e-12)
    t, u = (b * ee - c * dd) / den, (ee - b * dd) / den
    gap = w0 + t[:, None] * d - u[:, None] * e
    return t, np.linalg.norm(gap, axis=1)


def _raycaster(vertices: np.ndarray, triangles: np.ndarray) -> o3d.t.geometry.RaycastingScene:
    sc = o3d.t.geometry.RaycastingScene()
    if len(triangles):
        sc.add_triangles(o3d.core.Tensor(np.asarray(vertices, np.float32)),
                         o3d.core.Tensor(np.asarray(triangles, np.uint32)))  # fmt: skip
    return sc


class LidarScene:
    """Scene geometry ready to be scanned: solid triangles plus wire tubes."""

    def __init__(
        self, vertices, triangles, tri_code, tri_instance, wires=(), cfg=None,
        reflectance=None, porosity=None,
    ) -> None:  # fmt: skip
        self.cfg = cfg or LidarConfig()
        self.solid = _raycaster(vertices, triangles)
        self.code = np.asarray(tri_code, np.uint8)
        self.instance = np.asarray(tri_instance, np.uint32)
        self.table = np.full(256, _DEFAULT_REFL)
        self.table[list(_REFL)] = list(_REFL.values())
        self.refl = self.table[self.code] if reflectance is None else np.asarray(reflectance, float)
        self.porosity = np.zeros(len(self.code)) if porosity is None else np.asarray(porosity)
        tubes = tube_mesh(list(wires), self.cfg.wire_radius_m)
        wv, wt, self.wcode, self.winst, self.wdiam, self.wseg = tubes
        self.wire = _raycaster(wv, wt) if len(wt) else None
        self.dirs = ray_directions(self.cfg)
        self.col_frac = column_azimuths(self.cfg)[1]
        self.n_columns = len(self.col_frac)
        n_beams = len(self.dirs) // max(self.n_columns, 1)
        self.beam_gain = np.repeat(beam_gains(self.cfg, n_beams), self.n_columns)
        self.ego_t, self.ego_cos = ego_hits(self.dirs, self.cfg)

    @classmethod
    def from_scene(cls, scene, cfg: LidarConfig | None = None) -> LidarScene:
        """From a :class:`synthetic.scene.Scene` (its materials give reflectance and porosity)."""
        from synthetic.mesh import POROSITY, REFLECTANCE

        m = scene.meshes
        mat = np.asarray(m.tri_material, np.intp)
        return cls(m.vertices, m.triangles, m.tri_code, m.tri_instance, scene.wires, cfg,
                   REFLECTANCE[mat], POROSITY[mat])  # fmt: skip

    def _cast(self, o, d, rng, echo: dict, rays: np.ndarray) -> None:
        """Solid echoes (rows 1-2 of ``echo``) of ``rays``: a porous hit (vegetation, fences)
        returns a share of the pulse drawn around ``1 - porosity`` and passes the rest on."""
        todo, start, left = rays, np.zeros(len(rays)), np.ones(len(rays))
        for k in range(2):
            if not len(todo):
                break
            cast = np.empty((len(todo), 6), np.float32)
            cast[:, 3:] = d[todo]
            cast[:, :3] = o[todo] + cast[:, 3:] * start[:, None] if k else o[todo]
            hit = self.solid.cast_rays(o3d.core.Tensor(cast))
            th = hit["t_hit"].numpy().astype(np.float64) + start
            pid = hit["primitive_ids"].numpy().astype(np.int64)
            ok = np.isfinite(th)
            pid = pid[ok]
            nrm = hit["primitive_normals"].numpy()
            p = np.zeros(len(todo))
            p[ok] = self.porosity[pid]
            share = np.ones(len(todo))
            por = ok & (p > 0) & (p < 1)
            share[por] = rng.beta(2 * (1 - p[por]), 2 * p[por])
            row, idx = 1 + k, todo[ok]
            echo["t"][row, idx], echo["share"][row, idx] = th[ok], (left * share)[ok]
            echo["code"][row, idx], echo["inst"][row, idx] = self.code[pid], self.instance[pid]
            echo["refl"][row, idx] = self.refl[pid]
            echo["cos"][row, idx] = np.abs(np.einsum("ij,ij->i", nrm[ok], d[idx]))
            go = por & (left * (1 - share) > 0.05)
            todo, start, left = todo[go], th[go] + 0.05, (left * (1 - share))[go]

    def _wires(self, o, d, echo: dict, rays: np.ndarray) -> None:
        """Wire echoes (row 0) in front of the first solid echo; they take their share of the
        footprint from the echoes behind."""
        if self.wire is None or not len(rays):
            return
        wh = self.wire.cast_rays(o3d.core.Tensor(np.hstack([o[rays], d[rays]]).astype(np.float32)))
        tw = wh["t_hit"].numpy().astype(np.float64)
        wp = wh["primitive_ids"].numpy().astype(np.int64)
        c = np.flatnonzero(np.isfinite(tw) & (tw < echo["t"][1, rays]))
        cand = rays[c]
        tc, dist = _closest_approach(o[cand], d[cand], self.wseg[wp[c]])
        foot = self.wdiam[wp[c]] / 2 + 0.5e-3 * self.cfg.divergence_mrad * tc
        hit = dist <= foot
        idx, prim = cand[hit], wp[c][hit]
        cover = np.minimum(1.0, self.wdiam[prim] / (2 * foot[hit]))
        echo["t"][0, idx], echo["share"][0, idx], echo["cos"][0, idx] = tc[hit], cover, 1.0
        echo["code"][0, idx], echo["inst"][0, idx] = self.wcode[prim], self.winst[prim]
        echo["refl"][0, idx] = self.table[self.wcode[prim]]
        echo["share"][1:, idx] *= 1.0 - cover

    def scan(self, poses: np.ndarray, rng: np.random.Generator, ref: np.ndarray | None = None,
             extra=None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """One scan: float32 (N, 4) x, y, z, intensity in the sensor frame, uint32 labels.

        ``poses`` is (4, 4) or (columns, 4, 4): one pose per cast column (motion distortion).
        Each point is where the sensor saw it at its column's time, as a real unit reports it;
        with ``cfg.deskewed`` points are given in the frame of ``ref`` (default: the last pose).
        ``extra(o, d, rays)``: range (inf: none), code, instance, cos of hits off the scene.
        """
        cfg = self.cfg
        poses = np.asarray(poses).reshape(-1, 4, 4)
        moving = len(poses) > 1
        n = len(self.dirs)
        if moving:  # one pose per column (einsum: matmul with K=3 is slow)
            grid = self.dirs.reshape(-1, self.n_columns, 3)
            d = np.einsum("cij,bcj->bci", poses[:, :3, :3], grid).reshape(n, 3)
            o = np.broadcast_to(poses[:, :3, 3], grid.shape).reshape(n, 3)
        else:
            d = np.einsum("ij,nj->ni", poses[0, :3, :3], self.dirs)
            o = np.broadcast_to(poses[0, :3, 3], d.shape)
        # echoes per ray: row 0 wire, rows 1-2 solid (row 1 also the own train)
        echo = {"t": np.full((3, n), np.inf), "share": np.zeros((3, n)),
                "code": np.zeros((3, n), np.uint8), "inst": np.zeros((3, n), np.uint32),
                "refl": np.zeros((3, n)), "cos": np.ones((3, n))}  # fmt: skip
        free = np.flatnonzero(~np.isfinite(self.ego_t))
        self._cast(o, d, rng, echo, free)
        if extra is not None:  # nearest hit wins (before the wires, which a train hides)
            hit = extra(o, d, free)
            merge_solid(echo, free, *hit, self.table[hit[1]])
        self._wires(o, d, echo, free)
        ego = np.isfinite(self.ego_t)  # the own train: opaque, nothing cast behind it
        echo["t"][1, ego], echo["cos"][1, ego] = self.ego_t[ego], self.ego_cos[ego]
        echo["share"][1, ego], echo["code"][1, ego] = 1, EGO_CODE
        echo["refl"][1, ego] = self.table[EGO_CODE]
        t = echo["t"]
        k = np.flatnonzero((t >= cfg.min_range_m) & (t <= cfg.max_range_m))  # flat (echo, ray)
        gain = self.beam_gain[k % n]
        sk = signal(echo["refl"].flat[k], echo["share"].flat[k], echo["cos"].flat[k], t.flat[k],
                    gain)  # fmt: skip
        s = np.zeros((3, n))
        s.flat[k] = np.where(rng.random(len(k)) < detect_probability(sk, cfg), sk, 0.0)
        e, ray = choose_returns(s, t, cfg.dual, cfg.dual_returns)
        if cfg.ego == "mask":
            keep = (e != 1) | ~ego[ray]
            e, ray = e[keep], ray[keep]
        se, te = s[e, ray], t[e, ray]
        r = te + rng.normal(0.0, 1.0, len(ray)) * range_sigma(se, cfg)
        if cfg.deskewed and moving:
            ref = poses[-1] if ref is None else np.asarray(ref)
            world = o[ray] + d[ray] * r[:, None]
            local = (world - ref[:3, 3]) @ ref[:3, :3]
        else:  # as measured: the sensor frame at the column's time
            local = self.dirs[ray] * r[:, None]
        raw = se * np.maximum(te, 0.3) ** 2 / (1.0 + (te / 80.0) ** 2)
        inten = np.clip(raw * rng.normal(1.0, 0.05, len(ray)), 0.0, 1.0)
        pts = np.hstack([local, inten[:, None]]).astype(np.float32)
        return pts, semantic_kitti_join(echo["code"][e, ray], echo["inst"][e, ray] & 0xFFFF)
