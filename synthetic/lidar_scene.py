"""Train LiDAR, ray-cast with open3d's RaycastingScene; the sensor model is in synthetic.lidar.

A porous surface (vegetation, fences) returns a share of the pulse and passes the rest on.
Wires are cast as tubes of radius ``wire_radius_m``, kept where the beam footprint (divergence
x range) overlaps the real wire, which takes its share from the surfaces behind. Up to three
echoes per ray (wire, two solid, or the own train); synthetic.scan_effects picks the reported
ones. Each column is cast from its own pose (motion distortion); ``deskewed`` writes the points
in the sweep-end frame.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import open3d as o3d

from railseg.classes import semantic_kitti_join
from synthetic.lidar import LidarConfig, column_azimuths, ray_directions
from synthetic.scan_effects import (
    DEFAULT_REFLECTIVITY,
    REFLECTIVITY,
    beam_gains,
    choose_returns,
    detect_probability,
    ego_hits,
    merge_solid,
    range_sigma,
    signal,
)
from synthetic.sensor_intensity import stored_intensity
from synthetic.sensor_mount import to_train
from synthetic.sensor_patterns import row_groups
from synthetic.sensors import EGO_CODE
from synthetic.wire_tubes import closest_approach, tube_mesh


class Returns(NamedTuple):
    """The reported returns of one scan: echo row and ray of each, its signal, true range and
    measured (noisy) range."""

    echo: np.ndarray
    ray: np.ndarray
    signal: np.ndarray
    true_range: np.ndarray
    measured: np.ndarray


def _raycaster(vertices: np.ndarray, triangles: np.ndarray) -> o3d.t.geometry.RaycastingScene:
    sc = o3d.t.geometry.RaycastingScene()
    if len(triangles):
        sc.add_triangles(
            o3d.core.Tensor(np.asarray(vertices, np.float32)),
            o3d.core.Tensor(np.asarray(triangles, np.uint32)),
        )
    return sc


class LidarScene:
    """Scene geometry ready to be scanned: solid triangles plus wire tubes."""

    def __init__(
        self,
        vertices,
        triangles,
        tri_code,
        tri_instance,
        wires=(),
        cfg=None,
        reflectance=None,
        porosity=None,
    ) -> None:
        self.cfg = cfg or LidarConfig()
        self.solid = _raycaster(vertices, triangles)
        self.code = np.asarray(tri_code, np.uint8)
        self.instance = np.asarray(tri_instance, np.uint32)
        self.table = np.full(256, DEFAULT_REFLECTIVITY)
        self.table[list(REFLECTIVITY)] = list(REFLECTIVITY.values())
        self.refl = self.table[self.code] if reflectance is None else np.asarray(reflectance, float)
        self.porosity = np.zeros(len(self.code)) if porosity is None else np.asarray(porosity)
        tubes = tube_mesh(list(wires), self.cfg.wire_radius_m)
        wv, wt, self.wcode, self.winst, self.wdiam, self.wseg = tubes
        self.wire = _raycaster(wv, wt) if len(wt) else None
        self.col_frac = column_azimuths(self.cfg)[1]
        self.n_columns = len(self.col_frac)
        self.index = None
        self._set_rays(0)
        n_beams = len(self.dirs) // max(self.n_columns, 1)
        self.beam_gain = np.repeat(beam_gains(self.cfg, n_beams), self.n_columns)

    def _set_rays(self, index: int) -> None:
        """The rays of scan ``index`` (sensor frame) and which of them the own train stops."""
        if self.index is not None and (self.cfg.pattern != "rosette" or index == self.index):
            return
        self.index = index
        self.dirs = ray_directions(self.cfg, index)
        self.ego_t, self.ego_cos = ego_hits(to_train(self.dirs, self.cfg.pitch_deg), self.cfg)
        self.ego = np.isfinite(self.ego_t)  # rays the own train stops
        self.free = np.flatnonzero(~self.ego)
        self.groups = row_groups(self.dirs, self.n_columns, self.cfg.pitch_deg)

    @classmethod
    def from_scene(cls, scene, cfg: LidarConfig | None = None) -> LidarScene:
        """From a :class:`synthetic.scene.Scene` (its materials give reflectance and porosity)."""
        from synthetic.mesh import POROSITY, REFLECTANCE

        m = scene.meshes
        mat = np.asarray(m.tri_material, np.intp)
        return cls(
            m.vertices,
            m.triangles,
            m.tri_code,
            m.tri_instance,
            scene.wires,
            cfg,
            REFLECTANCE[mat],
            POROSITY[mat],
        )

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
        tc, dist = closest_approach(o[cand], d[cand], self.wseg[wp[c]])
        foot = self.wdiam[wp[c]] / 2 + 0.5e-3 * self.cfg.divergence_mrad * tc
        hit = dist <= foot
        idx, prim = cand[hit], wp[c][hit]
        cover = np.minimum(1.0, self.wdiam[prim] / (2 * foot[hit]))
        echo["t"][0, idx], echo["share"][0, idx], echo["cos"][0, idx] = tc[hit], cover, 1.0
        echo["code"][0, idx], echo["inst"][0, idx] = self.wcode[prim], self.winst[prim]
        echo["refl"][0, idx] = self.table[self.wcode[prim]]
        echo["share"][1:, idx] *= 1.0 - cover

    def scan(
        self,
        poses: np.ndarray,
        rng: np.random.Generator,
        ref: np.ndarray | None = None,
        extra=None,
        index: int = 0,
    ) -> tuple[np.ndarray, np.ndarray]:
        """One scan: float32 (N, 4) x, y, z, intensity in the sensor frame, uint32 labels.

        ``poses`` is (4, 4) or (columns, 4, 4): one pose per cast column (motion distortion).
        Each point is where the sensor saw it at its column's time, as a real unit reports it;
        with ``cfg.deskewed`` points are given in the frame of ``ref`` (default: the last pose).
        ``extra(o, d, rays)``: range (inf: none), code, instance, cos of hits off the scene.
        ``index``: the scan's number in the trip (a rosette's rays differ from scan to scan).
        ``poses`` are those of the sensor's own (pitched) frame.
        """
        poses = np.asarray(poses).reshape(-1, 4, 4)
        self._set_rays(index)
        o, d = self._rays(poses)
        echo = self._echoes(o, d, rng, extra)
        ret = self._returns(echo, rng)
        return self._points(echo, ret, o, d, poses, ref, rng)

    def _rays(self, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Origin and unit direction of every ray (channels * columns, 3) in the scene frame;
        with more than one pose, column c is cast from ``poses[c]``."""
        n = len(self.dirs)
        if len(poses) > 1:  # one pose per column (einsum: matmul with K=3 is slow)
            grid = self.dirs.reshape(-1, self.n_columns, 3)
            d = np.einsum("cij,bcj->bci", poses[:, :3, :3], grid).reshape(n, 3)
            o = np.broadcast_to(poses[:, :3, 3], grid.shape).reshape(n, 3)
        else:
            d = np.einsum("ij,nj->ni", poses[0, :3, :3], self.dirs)
            o = np.broadcast_to(poses[0, :3, 3], d.shape)
        return o, d

    def _echoes(self, o: np.ndarray, d: np.ndarray, rng: np.random.Generator, extra) -> dict:
        """Echoes per ray, arrays (3, rays): row 0 wire, rows 1-2 solid (row 1 also the own
        train); range ``t`` (inf: none), footprint ``share``, code, instance, reflectance, cos."""
        n = len(d)
        echo = {
            "t": np.full((3, n), np.inf),
            "share": np.zeros((3, n)),
            "code": np.zeros((3, n), np.uint8),
            "inst": np.zeros((3, n), np.uint32),
            "refl": np.zeros((3, n)),
            "cos": np.ones((3, n)),
        }
        free = self.free
        self._cast(o, d, rng, echo, free)
        if extra is not None:  # nearest hit wins (before the wires, which a train hides)
            hit = self._extra(extra, o, d, free)
            merge_solid(echo, free, *hit, self.table[hit[1]])
        self._wires(o, d, echo, free)
        ego = self.ego  # the own train: opaque, nothing cast behind it
        echo["t"][1, ego], echo["cos"][1, ego] = self.ego_t[ego], self.ego_cos[ego]
        echo["share"][1, ego], echo["code"][1, ego] = 1, EGO_CODE
        echo["refl"][1, ego] = self.table[EGO_CODE]
        return echo

    def _extra(self, extra, o: np.ndarray, d: np.ndarray, rays: np.ndarray) -> tuple:
        """``extra``'s hits of ``rays``, cast by groups of rows that share their first row's
        heading in each column (one group but for a pitched unit or a rosette: the trains are
        culled column by column by that heading, :mod:`synthetic.trip_trains`)."""
        if len(self.groups) == 1:
            return extra(o, d, rays)
        n = self.n_columns
        t, cos = np.full(len(rays), np.inf), np.ones(len(rays))
        code, inst = np.zeros(len(rays), np.uint8), np.zeros(len(rays), np.uint32)
        row = rays // n
        for r0, r1 in self.groups:
            sel = np.flatnonzero((row >= r0) & (row < r1))
            part = slice(r0 * n, r1 * n)
            t[sel], code[sel], inst[sel], cos[sel] = extra(o[part], d[part], rays[sel] - r0 * n)
        return t, code, inst, cos

    def _returns(self, echo: dict, rng: np.random.Generator) -> Returns:
        """The echoes the sensor detects and reports, with their signal and measured range."""
        cfg, t = self.cfg, echo["t"]
        n = t.shape[1]
        k = np.flatnonzero((t >= cfg.min_range_m) & (t <= cfg.max_range_m))  # flat (echo, ray)
        gain = self.beam_gain[k % n]
        sk = signal(
            echo["refl"].flat[k], echo["share"].flat[k], echo["cos"].flat[k], t.flat[k], gain
        )
        s = np.zeros((3, n))
        s.flat[k] = np.where(rng.random(len(k)) < detect_probability(sk, cfg), sk, 0.0)
        e, ray = choose_returns(s, t, cfg.dual, cfg.dual_returns)
        if cfg.ego == "mask":
            keep = (e != 1) | ~self.ego[ray]
            e, ray = e[keep], ray[keep]
        se, te = s[e, ray], t[e, ray]
        r = te + rng.normal(0.0, 1.0, len(ray)) * range_sigma(se, cfg)
        return Returns(e, ray, se, te, r)

    def _points(
        self,
        echo: dict,
        ret: Returns,
        o: np.ndarray,
        d: np.ndarray,
        poses: np.ndarray,
        ref: np.ndarray | None,
        rng: np.random.Generator,
    ) -> tuple[np.ndarray, np.ndarray]:
        """x, y, z, intensity (float32) of the returns in the frame the scan is written in, and
        their SemanticKITTI labels."""
        e, ray, r = ret.echo, ret.ray, ret.measured
        if self.cfg.deskewed and len(poses) > 1:
            ref = poses[-1] if ref is None else np.asarray(ref)
            world = o[ray] + d[ray] * r[:, None]
            local = (world - ref[:3, 3]) @ ref[:3, :3]
        else:  # as measured: the sensor frame at the column's time
            local = self.dirs[ray] * r[:, None]
        noise = rng.normal(1.0, 0.05, len(ray))
        cfg = self.cfg
        inten = stored_intensity(
            cfg.intensity_convention,
            ret.signal,
            ret.true_range,
            self.beam_gain[ray],
            noise,
            cfg.range_10pct_m,
        )
        pts = np.hstack([local, inten[:, None]]).astype(np.float32)
        return pts, semantic_kitti_join(echo["code"][e, ray], echo["inst"][e, ray] & 0xFFFF)
