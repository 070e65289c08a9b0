"""Forward-facing train LiDAR (seed 001's sensor), ray-cast with open3d's RaycastingScene.

Solid surfaces are cast as they are. Wires are much thinner than the beam spacing, so they are
cast as tubes of radius ``wire_radius_m``; a tube hit is kept where the beam footprint (its
divergence times range) overlaps the real wire, and the point is put where the ray passes the
wire axis. Range noise, dropouts, intensity and
optional motion distortion (one time offset per column of the sweep) are applied on top.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d
from pydantic import BaseModel

from railseg.classes import semantic_kitti_join
from synthetic.wire import Wire

#: Diffuse reflectivity per LAS code (1 = bright); codes not listed use ``_DEFAULT_REFL``.
_REFL = {1: 0.3, 2: 0.2, 3: 0.4, 4: 0.45, 5: 0.5, 6: 0.3, 10: 0.6, 13: 0.35, 14: 0.45,
         15: 0.35, 17: 0.25, 64: 0.4}  # fmt: skip
_DEFAULT_REFL = 0.3


class LidarConfig(BaseModel):
    """Sensor model; defaults resemble a 64-channel long-range unit on the cab roof."""

    channels: int = 64
    columns: int = 1024
    hfov_deg: float = 120.0
    vfov_deg: tuple[float, float] = (-25.0, 15.0)
    rate_hz: float = 10.0
    min_range_m: float = 1.0
    max_range_m: float = 200.0
    range_noise_m: float = 0.02
    dropout: float = 0.01
    divergence_mrad: float = 3.0
    wire_radius_m: float = 0.1
    motion_distortion: bool = False
    height_m: float = 3.8


def ray_directions(cfg: LidarConfig) -> np.ndarray:
    """Unit ray directions (channels * columns, 3) in the sensor frame, row-major, top row first."""
    el = np.radians(np.linspace(cfg.vfov_deg[1], cfg.vfov_deg[0], cfg.channels))
    az = np.radians(np.linspace(cfg.hfov_deg / 2, -cfg.hfov_deg / 2, cfg.columns))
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
        table = np.full(256, _DEFAULT_REFL)
        for c, r in _REFL.items():
            table[c] = r
        self.refl = table[self.code] if reflectance is None else np.asarray(reflectance, float)
        self.porosity = np.zeros(len(self.code)) if porosity is None else np.asarray(porosity)
        wv, wt, self.wcode, self.winst, self.wdiam, self.wseg = tube_mesh(
            list(wires), self.cfg.wire_radius_m
        )
        self.wire = _raycaster(wv, wt) if len(wt) else None
        self.dirs = ray_directions(self.cfg)

    @classmethod
    def from_scene(cls, scene, cfg: LidarConfig | None = None) -> LidarScene:
        """From a :class:`synthetic.scene.Scene` (its materials give reflectance and porosity)."""
        from synthetic.mesh import POROSITY, REFLECTANCE

        m = scene.meshes
        mat = np.asarray(m.tri_material, np.intp)
        return cls(m.vertices, m.triangles, m.tri_code, m.tri_instance, scene.wires, cfg,
                   REFLECTANCE[mat], POROSITY[mat])  # fmt: skip

    def _cast(self, o: np.ndarray, d: np.ndarray, rng: np.random.Generator):
        """First solid hit per ray; a porous hit (vegetation, fences) lets the pulse go on."""
        t = np.full(len(d), np.inf)
        prim = np.zeros(len(d), np.int64)
        nrm = np.zeros((len(d), 3), np.float32)
        todo, start = np.arange(len(d)), np.zeros(len(d))
        for _ in range(3):
            rays = np.hstack([o[todo] + d[todo] * start[todo, None], d[todo]])
            hit = self.solid.cast_rays(o3d.core.Tensor(rays.astype(np.float32)))
            th = hit["t_hit"].numpy().astype(np.float64) + start[todo]
            pid = hit["primitive_ids"].numpy().astype(np.int64)
            ok = np.isfinite(th)
            t[todo[ok]], prim[todo[ok]] = th[ok], pid[ok]
            nrm[todo[ok]] = hit["primitive_normals"].numpy()[ok]
            through = ok & (rng.random(len(todo)) < self.porosity[np.where(ok, pid, 0)])
            if not through.any():
                break
            t[todo[through]] = np.inf
            todo = todo[through]
            start[todo] = th[through] + 0.05
        return t, prim, nrm

    def scan(self, poses: np.ndarray, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """One scan: float32 (N, 4) x, y, z, intensity in the sensor frame, uint32 labels.

        ``poses`` is (4, 4) or, with motion distortion, (columns, 4, 4): one pose per column.
        Each point is where the sensor saw it at its column's time, so a moving sensor's scan is
        distorted relative to ``poses[0]`` as a real one is (not deskewed).
        """
        cfg = self.cfg
        poses = np.asarray(poses).reshape(-1, 4, 4)
        col = np.tile(np.arange(cfg.columns), cfg.channels) if len(poses) > 1 else 0
        rot, org = poses[col, :3, :3], poses[col, :3, 3]
        sub = "nij,nj->ni" if len(poses) > 1 else "ij,nj->ni"  # einsum: matmul with K=3 is slow
        d = np.einsum(sub, rot, self.dirs)
        o = np.broadcast_to(org, d.shape)
        t, prim, nrm = self._cast(o, d, rng)
        ok = np.isfinite(t)
        code = np.zeros(len(t), np.uint8)
        inst = np.zeros(len(t), np.uint32)
        code[ok], inst[ok] = self.code[prim[ok]], self.instance[prim[ok]]
        cos = np.abs(np.einsum("ij,ij->i", nrm, d))
        refl = np.where(ok, self.refl[prim], _DEFAULT_REFL)
        gain = np.ones(len(t))
        if self.wire is not None:
            wh = self.wire.cast_rays(o3d.core.Tensor(np.hstack([o, d]).astype(np.float32)))
            tw = wh["t_hit"].numpy().astype(np.float64)
            wp = wh["primitive_ids"].numpy().astype(np.int64)
            cand = np.flatnonzero(np.isfinite(tw) & (tw < np.where(ok, t, np.inf)))
            tc, dist = _closest_approach(o[cand], d[cand], self.wseg[wp[cand]])
            foot = self.wdiam[wp[cand]] / 2 + 0.5e-3 * cfg.divergence_mrad * tc
            keep = np.zeros(len(t), bool)
            keep[cand[dist <= foot]] = True
            t[cand[dist <= foot]] = tc[dist <= foot]
            ok |= keep
            refl[keep] = _REFL[14]
            cover = np.minimum(1.0, self.wdiam[wp[cand]] / (2 * foot))
            gain[cand[dist <= foot]] = cover[dist <= foot]  # a wire fills part of the footprint
            cos[keep] = 1.0
            code[keep], inst[keep] = self.wcode[wp[keep]], self.winst[wp[keep]]
            cos[keep] = 1.0
        ok &= (t >= cfg.min_range_m) & (t <= cfg.max_range_m)
        signal = refl * gain * (0.2 + 0.8 * cos) / (1.0 + (t / 80.0) ** 2)
        ok &= rng.random(len(t)) >= cfg.dropout + np.clip(1 - signal / 0.02, 0, 1)
        idx = np.flatnonzero(ok)
        r = t[idx] + rng.normal(0.0, cfg.range_noise_m, len(idx))
        local = self.dirs[idx] * r[:, None]  # as measured: the sensor frame at the column's time
        inten = np.clip(signal[idx] * rng.normal(1.0, 0.05, len(idx)), 0.0, 1.0)
        pts = np.hstack([local, inten[:, None]]).astype(np.float32)
        return pts, semantic_kitti_join(code[idx], inst[idx] & 0xFFFF)
