"""The ALS error model: footprint mixing, range noise by incidence and material, strip errors.

- **Footprint mixing** (first echoes on solid surfaces): besides its central ray a pulse casts
  ``len(RING)`` sub-rays on a ring at 0.6 of the footprint radius (random rotation per pulse).
  Each sub-ray's energy is the Gaussian beam weight x reflectance x (0.25 + 0.75 cos
  incidence). Sub-rays that land within ``range_gate`` of the central range form one echo: its
  range is their energy-weighted mean; the rest of the energy belongs to other echoes. Label
  rule: the echo takes the LAS code that holds at least ``mix_threshold`` (0.6) of its energy;
  below that it is 0 (ignore) and carries no instance. Only pulses in *mixed cells* are split
  (a cell of 0.3-1 m, or a neighbour of one, whose central hits differ in code or material or
  lie more than 3 cm off a plane fitted to them): on one plane the blend is the central hit.
- **Range noise**: ``sqrt((range_noise * m)^2 + (footprint * tan(incidence) / 4)^2)`` with
  ``m = clip(sqrt(0.3 / reflectance), 0.7, 2.5)``: dark and grazing returns are noisier.
- **Strip errors**: per strip a height offset, a plan offset, a boresight rotation about the
  pulse origin and an intensity gain (ranges in :mod:`synthetic.survey`).
"""

from __future__ import annotations

import numpy as np

from synthetic.mesh import REFLECTANCE

RING = 6  # sub-rays per split pulse, besides the central one
RING_R = 0.6  # ring radius / footprint radius
W_RING = float(np.exp(-2 * RING_R**2))  # Gaussian (1/e2) beam weight of a ring sub-ray
CELL = 1.0  # m, largest cell of the mixed-cell test (see :func:`cell_size`)
FLAT = 0.03  # m, largest distance of a cell's central hits from their plane


def mixed_cells(
    xy: np.ndarray, z: np.ndarray, code: np.ndarray, material: np.ndarray, cell: float = CELL
) -> np.ndarray:
    """True for hits in a 1 m cell (or next to one) whose hits differ in code or material or
    leave a plane fitted to them by more than ``FLAT``; only those pulses are split."""
    if not len(xy):
        return np.zeros(0, bool)
    ij = np.floor(xy / cell).astype(np.int64)
    key = (ij[:, 0] << 32) + (ij[:, 1] & 0xFFFFFFFF)
    uk, inv = np.unique(key, return_inverse=True)
    q = xy - (ij + 0.5) * cell  # within-cell coordinates
    cols = [np.ones(len(z)), q[:, 0], q[:, 1]]
    s = {
        (i, j): np.bincount(inv, cols[i] * cols[j], len(uk)) for i in range(3) for j in range(i, 3)
    }
    rhs = np.stack([np.bincount(inv, c * z, len(uk)) for c in cols], -1)
    a = np.empty((len(uk), 3, 3))
    for (i, j), v in s.items():
        a[:, i, j] = a[:, j, i] = v
    a += np.eye(3) * 1e-6  # cells of 1-2 hits: a level plane through their mean
    coef = np.linalg.solve(a, rhs[..., None])[..., 0][inv]
    res = np.abs(z - coef[:, 0] - coef[:, 1] * q[:, 0] - coef[:, 2] * q[:, 1])
    tag = code.astype(np.int64) * 64 + material
    order = np.argsort(inv, kind="stable")
    starts = np.flatnonzero(np.r_[True, np.diff(inv[order]) > 0])
    rmax = np.maximum.reduceat(res[order], starts)
    tmin = np.minimum.reduceat(tag[order], starts)
    tmax = np.maximum.reduceat(tag[order], starts)
    busy = uk[(rmax > FLAT) | (tmin != tmax)]
    hit = np.zeros(len(xy), bool)
    if not len(busy):
        return hit
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            k = ((ij[:, 0] + di) << 32) + ((ij[:, 1] + dj) & 0xFFFFFFFF)
            hit |= busy[np.clip(np.searchsorted(busy, k), 0, len(busy) - 1)] == k
    return hit


def cell_size(footprint: float, density: float) -> float:
    """Cell of the mixed-cell test: 2 footprints, and large enough for about 4 hits."""
    return float(np.clip(max(2 * footprint, 2 / np.sqrt(max(density, 1e-3))), 0.3, CELL))


def mix_footprint(cast, org, d, rng0, code0, inst0, gain0, fp, flight, mesh, n_solid, p, rng):
    """Blend the footprint of pulses (``org`` shifted, unit ``d``, central range ``rng0``).

    ``cast(rays) -> (t, primitive id, normals)``; ``gain0`` is the central ray's energy per
    unit weight. Returns the blended range, code, instance and energy per unit weight.
    """
    n = len(org)
    e1 = np.cross(d, flight)
    e1 /= np.maximum(np.linalg.norm(e1, axis=1, keepdims=True), 1e-12)
    e2 = np.cross(d, e1)
    phi = rng.uniform(0, 2 * np.pi, n)[:, None] + 2 * np.pi * np.arange(RING)[None] / RING
    r = (RING_R * fp / 2)[:, None]
    off = (r * np.cos(phi))[..., None] * e1[:, None] + (r * np.sin(phi))[..., None] * e2[:, None]
    o = (org[:, None] + off).reshape(-1, 3)
    dd = np.repeat(d, RING, axis=0)
    buf = np.empty((n * RING, 6), np.float32)
    buf[:, :3], buf[:, 3:] = o, dd
    t, pid, nrm = cast(buf)
    ok = np.isfinite(t) & (pid < n_solid)
    ok &= np.abs(t - np.repeat(rng0, RING)) < p.range_gate
    sp = np.where(ok, pid, 0)

    cos = np.abs(np.einsum("ij,ij->i", nrm, dd))
    e = np.where(ok, W_RING * REFLECTANCE[mesh.tri_material[sp]] * (0.25 + 0.75 * cos), 0.0)
    e = np.column_stack([gain0, e.reshape(n, RING)])  # (n, 1 + RING), central weight 1
    rr = np.column_stack([rng0, np.where(ok, t, 0.0).reshape(n, RING)])
    ring_code = np.where(ok, mesh.tri_code[sp], -1).reshape(n, RING)
    cc = np.column_stack([code0, ring_code]).astype(np.int64)
    ii = np.column_stack([inst0, mesh.tri_instance[sp].reshape(n, RING)])
    tot = np.maximum(e.sum(1), 1e-12)
    rmix = (e * rr).sum(1) / tot
    share = np.column_stack([((cc == cc[:, j : j + 1]) * e).sum(1) for j in range(1 + RING)])
    share /= tot[:, None]
    best = np.argmax(share + 1e-9 * e, axis=1)
    rows = np.arange(n)
    dominant = share[rows, best] >= p.mix_threshold
    code = np.where(dominant, cc[rows, best], 0).astype(np.uint8)
    inst = np.where(dominant, ii[rows, best], 0).astype(np.uint32)
    gain = tot / (1 + RING * W_RING)
    return rmix, code, inst, gain


def range_sigma(p, refl: np.ndarray, cos: np.ndarray, fp: np.ndarray) -> np.ndarray:
    """Range noise (1 sigma, m) by material reflectance, incidence and footprint."""
    m = np.clip(np.sqrt(0.3 / np.maximum(refl, 1e-3)), 0.7, 2.5)
    tan = np.sqrt(np.maximum(1 - cos**2, 0)) / np.maximum(cos, 0.1)
    return np.sqrt((p.range_noise * m) ** 2 + (fp * tan / 4) ** 2)


def draw_strip_errors(p, n_strips: int, rng: np.random.Generator) -> dict:
    """Per-strip height and plan offsets (m), boresight (roll, pitch, yaw in deg), gain."""
    ang = rng.uniform(-np.pi, np.pi, n_strips)
    mag = p.strip_dxy * rng.uniform(0.5, 1.0, n_strips)
    out = {
        "dz": rng.uniform(-p.strip_dz, p.strip_dz, n_strips),
        "dxy": np.column_stack([mag * np.cos(ang), mag * np.sin(ang)]),
        "boresight_deg": rng.uniform(-p.boresight_deg, p.boresight_deg, (n_strips, 3)),
        "gain": 1 + rng.uniform(-p.intensity_gain, p.intensity_gain, n_strips),
    }
    if not p.errors:
        out = {k: np.zeros_like(v) for k, v in out.items()}
        out["gain"] = np.ones(n_strips)
    return out


def apply_strip_errors(pos, org, strip, errs: dict, heading: float) -> np.ndarray:
    """Points as the system records them: boresight about the pulse origin, then offsets."""
    f = np.array([np.cos(heading), np.sin(heading), 0.0])
    a = np.array([-f[1], f[0], 0.0])
    rpy = np.radians(errs["boresight_deg"])[strip]
    w = rpy[:, :1] * f + rpy[:, 1:2] * a + rpy[:, 2:3] * np.array([0.0, 0.0, 1.0])
    v = pos - org
    out = org + v + np.cross(w, v)
    out[:, :2] += errs["dxy"][strip]
    out[:, 2] += errs["dz"][strip]
    return out
