"""Airborne laser scanning of a scene: flight strips, occlusion, multiple returns, thin wires.

Pulses come from parallel flight strips at ``altitude`` with scan angles up to
``max_scan_angle``, across the track or, with ``look_tilt_deg``, looking ahead and back by
that much (more points on the sides of masts); open3d's ``RaycastingScene`` finds the hits.
Porous materials (vegetation, mesh fences) give a return with some chance and let the pulse go
on, so trees give 2nd/3rd returns. Thin wires are inflated to the footprint radius in the ray
scene; a hit on one is kept with probability ``wire_gain * diameter / footprint`` and snapped
onto the wire axis, otherwise the pulse passes on to what lies below. Survey presets and
parameter ranges: :mod:`synthetic.survey`; the error model (footprint mixing on solid surfaces,
range noise by incidence and material, per-strip offsets, boresight and gain):
:mod:`synthetic.als_errors`, off with ``ALSParams(errors=False)``. Tiles:
:mod:`synthetic.tiles`.
"""

from __future__ import annotations

import numpy as np

from synthetic import als_errors as err
from synthetic.mesh import POROSITY, REFLECTANCE, MeshBuilder, mat
from synthetic.survey import ALSParams

NOISE = 7

__all__ = ["NOISE", "ALSParams", "sample_als"]


def _pulses(p: ALSParams, bbox, zref: float, rng: np.random.Generator):
    """Origins, unit directions, scan angles (deg), strip ids and times of pulses in ``bbox``."""
    x0, y0, x1, y1 = bbox
    c = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
    if p.line_point is not None:  # corridor flight: strips along a line through line_point
        c = np.asarray(p.line_point, float)
    f = np.array([np.cos(p.flight_heading), np.sin(p.flight_heading)])
    a = np.array([-f[1], f[0]])
    h, amax = p.altitude, np.radians(p.max_scan_angle)
    w = h * np.tan(amax)
    step = 2 * w * (1 - p.overlap)
    corners = np.array([[x0, y0], [x1, y0], [x0, y1], [x1, y1]]) - c
    ca, cf = corners @ a, corners @ f
    ks = np.arange(np.floor((ca.min() - w) / step) - 1, np.ceil((ca.max() + w) / step) + 2)
    centres = (ks + rng.uniform(0, 1)) * step
    if p.strip_offsets:
        centres = np.asarray(p.strip_offsets, float)
    g = np.stack(np.meshgrid(np.linspace(x0, x1, 16), np.linspace(y0, y1, 16)), -1).reshape(-1, 2)
    ga = (g - c) @ a
    th = np.arctan2(ga[:, None] - centres[None], h)
    cover = (np.abs(th) <= amax) * np.cos(th) ** 2
    cov = cover.sum(1)
    cov = cov[cov > 0] if (cov > 0).any() else cov
    rho = p.density / max(cov.mean(), 1e-9)  # per-strip nadir density over the covered area
    dl = 1.0 / np.sqrt(rho)
    dth = dl / h
    out = []
    for k, ck in enumerate(centres):
        lo = np.arctan2(ca.min() - ck, h)
        hi = np.arctan2(ca.max() - ck, h)
        lo, hi = max(lo, -amax), min(hi, amax)
        if lo >= hi:
            continue
        al = np.arange(cf.min(), cf.max() + dl, dl)
        an = np.arange(lo, hi + dth, dth)
        al, an = (v.ravel() for v in np.meshgrid(al, an, indexing="ij"))
        al = al + rng.uniform(-0.3, 0.3, len(al)) * dl
        an = np.clip(an + rng.uniform(-0.3, 0.3, len(an)) * dth, -amax, amax)
        ground = c + al[:, None] * f + (ck + h * np.tan(an))[:, None] * a
        inside = (ground[:, 0] >= x0) & (ground[:, 0] < x1) & (ground[:, 1] >= y0)
        inside &= ground[:, 1] < y1
        al, an, ground = al[inside], an[inside], ground[inside]
        back = al
        if p.look_tilt_deg > 0:  # the sensor stands behind (or ahead of) the point it hits
            look = rng.integers(-1, 2, len(al))
            back = al - look * h * np.tan(np.radians(p.look_tilt_deg))
        org = np.column_stack([c + back[:, None] * f + ck * a, np.full(len(al), zref + h)])
        d = np.column_stack([ground, np.full(len(al), zref)]) - org
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        out.append((org, d, np.degrees(an), np.full(len(al), k), al / p.speed + 900.0 * k))
    return [np.concatenate(v) for v in zip(*out, strict=False)]


def _ray_mesh(scene, footprint: float):
    """Solid triangles plus the wires inflated to the footprint; face -> (wire, segment)."""
    b = MeshBuilder()
    wid, seg = [], []
    for i, wi in enumerate(scene.wires):
        b.tube(wi.points, footprint / 2, wi.code, 0, mat("wire"), sides=4)
        nseg = len(wi.points) - 1
        wid.append(np.full(nseg * 8, i))
        seg.append(np.repeat(np.arange(nseg), 8))
    wm = b.build()
    m = scene.meshes
    v = np.concatenate([m.vertices, wm.vertices])
    f = np.concatenate([m.triangles, wm.triangles + len(m.vertices)])
    wid = np.concatenate(wid) if wid else np.zeros(0, int)
    seg = np.concatenate(seg) if seg else np.zeros(0, int)
    return v, f, wid, seg


def sample_als(
    scene, params: ALSParams, rng: np.random.Generator, bbox=None, info: dict | None = None
) -> dict:
    """Scan ``scene`` within ``bbox`` (local xmin, ymin, xmax, ymax); returns point arrays.

    ``info``, if given, receives the drawn per-strip errors (``strip_errors``).
    """
    import open3d as o3d

    from synthetic.mesh import TriMesh

    p = params
    bbox = scene.extent if bbox is None else bbox
    zref = float(np.median(np.concatenate([a.xyz[:, 2] for a in scene.axes])))
    org, d, ang, strip, t = _pulses(p, bbox, zref, rng)
    fp = p.divergence * p.altitude + 0.05
    v, f, wid, seg = _ray_mesh(scene, fp)
    shift = np.array([(bbox[0] + bbox[2]) / 2, (bbox[1] + bbox[3]) / 2, zref])
    n_solid = len(scene.meshes.triangles)
    rc = TriMesh(v, f, *(np.zeros(len(f), t) for t in (np.uint8, np.uint32, np.uint8)))
    rc = rc.raycasting_scene(shift)

    def cast(buf: np.ndarray):
        ans = rc.cast_rays(o3d.core.Tensor(buf), nthreads=0)
        return (
            ans["t_hit"].numpy().astype(np.float64),
            ans["primitive_ids"].numpy().astype(np.int64),
            ans["primitive_normals"].numpy().astype(np.float64),
        )

    m = scene.meshes
    reflectance = REFLECTANCE * _material_gain(p)
    wires = scene.wires
    wdia = np.array([w.diameter for w in wires] + [0.0])
    wcode = np.array([w.code for w in wires] + [0], np.uint8)
    flight = np.array([np.cos(p.flight_heading), np.sin(p.flight_heading), 0.0])
    alive = np.arange(len(org))
    t0 = np.zeros(len(org))
    last = np.full(len(org), -np.inf)
    nret = np.zeros(len(org), np.int64)
    rec: list[tuple] = []
    for rnd in range(10):
        if not len(alive):
            break
        buf = np.empty((len(alive), 6), np.float32)
        da = d[alive]
        buf[:, 3:] = da
        buf[:, :3] = org[alive] - shift + da * t0[alive, None]
        th, pid, nrm = cast(buf)
        hit = np.isfinite(th)
        alive, th, pid, nrm = alive[hit], th[hit], pid[hit], nrm[hit]
        rng_ = t0[alive] + th
        isw = pid >= n_solid
        sp = np.where(isw, 0, pid)
        code = np.where(isw, 0, m.tri_code[sp]).astype(np.uint8)
        inst = np.where(isw, 0, m.tri_instance[sp]).astype(np.uint32)
        refl = reflectance[m.tri_material[sp]]
        por = np.where(isw, 1.0, POROSITY[m.tri_material[sp]])
        cos = np.abs(np.einsum("ij,ij->i", nrm, d[alive]))
        gain = refl * (0.25 + 0.75 * np.where(isw, 1.0, cos))
        fpr = p.divergence * rng_  # footprint diameter of each hit
        if p.errors and rnd == 0:  # footprint mixing of first echoes on solid surfaces
            pos0 = org[alive] + d[alive] * rng_[:, None]
            cand = ~isw & (por == 0)
            cand[cand] = err.mixed_cells(
                pos0[cand, :2],
                pos0[cand, 2],
                code[cand],
                m.tri_material[sp[cand]],
                err.cell_size(float(np.median(fpr)), p.density),
            )
            k = np.flatnonzero(cand)
            if len(k):
                a = alive[k]
                rm, cm, im, gm = err.mix_footprint(
                    cast,
                    org[a] - shift,
                    d[a],
                    th[k],
                    code[k],
                    inst[k],
                    gain[k],
                    fpr[k],
                    flight,
                    m,
                    n_solid,
                    p,
                    rng,
                )
                rng_[k], code[k], inst[k], gain[k] = t0[a] + rm, cm, im, gm
        pos = org[alive] + d[alive] * rng_[:, None]
        u1, u2 = rng.random(len(alive)), rng.random(len(alive))
        stop = u1 >= por
        keep = stop | ((por > 0) & (u2 < 0.5))
        if isw.any():
            wi, si = wid[pid[isw] - n_solid], seg[pid[isw] - n_solid]
            pw = np.clip(p.wire_gain * wdia[wi] / fp, 0, 1)
            keep[isw] = u2[isw] < pw
            code[isw] = wcode[wi]
            gain[isw] = reflectance[mat("wire")] * pw
            pos[isw] = _snap(wires, wi, si, pos[isw]) + rng.normal(0, 0.01, (len(wi), 3))
        keep &= (rng_ - last[alive]) > p.min_separation
        keep &= nret[alive] < p.max_returns
        inten = gain * 0.5 ** nret[alive]
        sigma = err.range_sigma(p, refl, cos, fpr) if p.errors else p.range_noise
        noise = rng.normal(0, 1, len(alive)) * sigma
        pos[~isw] += d[alive][~isw] * noise[~isw, None]
        k = np.flatnonzero(keep)
        rec.append((alive[k], nret[alive[k]].copy(), pos[k], code[k], inst[k], inten[k]))
        last[alive[k]] = rng_[k]
        nret[alive[k]] += 1
        t0[alive] = rng_ + 0.03
        alive = alive[~stop & (nret[alive] < p.max_returns)]
    ray, rn, pos, code, inst, inten = (np.concatenate(c) for c in zip(*rec, strict=False))
    order = np.lexsort((rn, ray))
    ray, rn, pos, code, inst, inten = (a[order] for a in (ray, rn, pos, code, inst, inten))
    errs = err.draw_strip_errors(p, int(strip.max()) + 1 if len(strip) else 1, rng)
    pos = err.apply_strip_errors(pos, org[ray], strip[ray], errs, p.flight_heading)
    inten = inten * errs["gain"][strip[ray]]
    if info is not None:
        info["strip_errors"] = {k: np.round(v, 5).tolist() for k, v in errs.items()}
    out = {
        "xyz": pos,
        "classification": code,
        "instance": inst,
        "intensity": np.clip(inten * 40000 + rng.normal(0, 200, len(ray)), 0, 65535).astype(
            np.uint16
        ),
        "return_number": (rn + 1).astype(np.uint8),
        "number_of_returns": nret[ray].astype(np.uint8),
        "gps_time": 3.0e8 + t[ray],
        "scan_angle": ang[ray].astype(np.float32),
        "point_source_id": (strip[ray] + 1).astype(np.uint16),
    }
    _number_returns(out, rn, nret[ray], p.returns)
    inside = (pos[:, 0] >= bbox[0]) & (pos[:, 0] < bbox[2])
    inside &= (pos[:, 1] >= bbox[1]) & (pos[:, 1] < bbox[3])
    if p.returns == "first_last":
        inside &= (rn == 0) | (rn == nret[ray] - 1)
    out = {k: v[inside] for k, v in out.items()}  # a tile holds what lies over it
    return _add_noise(out, p, len(org), bbox, scene, rng)


def _material_gain(p: ALSParams) -> np.ndarray:
    """(16,) reflectance factor per material id: ones unless the survey draws them."""
    gain = np.ones(len(REFLECTANCE))
    given = np.asarray(p.material_gain, float)[: len(gain)]
    gain[: len(given)] = given
    return gain


def _number_returns(out: dict, rn: np.ndarray, n: np.ndarray, convention: str) -> None:
    """Rewrite ``return_number`` / ``number_of_returns`` (in place) to the file's convention;
    ``first_last`` points other than first and last are then dropped by the caller."""
    if convention == "single":
        out["return_number"] = np.ones(len(rn), np.uint8)
        out["number_of_returns"] = np.ones(len(rn), np.uint8)
    elif convention == "first_last":
        two = np.minimum(n, 2)
        out["return_number"] = np.where(rn == 0, 1, 2).astype(np.uint8)
        out["number_of_returns"] = two.astype(np.uint8)
    elif convention != "full":
        raise ValueError(f"returns must be one of full, single, first_last (got {convention!r})")


def _snap(wires, wi: np.ndarray, si: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Project hits onto the axis of their wire segment."""
    a = np.array([wires[w].points[s] for w, s in zip(wi, si, strict=False)])
    b = np.array([wires[w].points[s + 1] for w, s in zip(wi, si, strict=False)])
    ab = b - a
    u = np.clip(np.einsum("ij,ij->i", pos - a, ab) / np.maximum((ab**2).sum(1), 1e-12), 0, 1)
    return a + u[:, None] * ab


def _add_noise(out: dict, p: ALSParams, n_pulses: int, bbox, scene, rng) -> dict:
    """A few isolated outliers (multipath below ground, birds above), truth code 7."""
    n = int(rng.poisson(p.noise_rate * n_pulses))
    xy = np.column_stack([rng.uniform(bbox[0], bbox[2], n), rng.uniform(bbox[1], bbox[3], n)])
    dz = np.where(rng.random(n) < 0.5, -rng.uniform(1, 8, n), rng.uniform(20, 120, n))
    xyz = np.column_stack([xy, scene.ground(xy) + dz]) if n else np.zeros((0, 3))
    extra = {
        "xyz": xyz,
        "classification": np.full(n, NOISE, np.uint8),
        "instance": np.zeros(n, np.uint32),
        "intensity": rng.integers(0, 3000, n).astype(np.uint16),
        "return_number": np.ones(n, np.uint8),
        "number_of_returns": np.ones(n, np.uint8),
        "gps_time": np.sort(rng.uniform(out["gps_time"].min(), out["gps_time"].max(), n)),
        "scan_angle": np.zeros(n, np.float32),
        "point_source_id": np.ones(n, np.uint16),
    }
    merged = {k: np.concatenate([out[k], extra[k]]) for k in out}
    order = np.argsort(merged["gps_time"], kind="stable")
    return {k: v[order] for k, v in merged.items()}
