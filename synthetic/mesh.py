"""Triangle mesh arrays with a LAS code, instance id and material per triangle.

The builder collects vectorised primitives (boxes, sweeps, vertical cylinders, ellipsoids,
height fields) and hands one :class:`TriMesh` to open3d's ``RaycastingScene``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# material id -> (reflectance, porosity): porosity is the chance a pulse passes a hit on it
MATERIALS: dict[str, tuple[int, float, float]] = {
    "soil": (0, 0.25, 0.0),
    "ballast": (1, 0.18, 0.0),
    "rail": (2, 0.45, 0.0),
    "concrete": (3, 0.35, 0.0),
    "steel": (4, 0.30, 0.0),
    "vegetation": (5, 0.50, 0.6),
    "roof": (6, 0.20, 0.0),
    "asphalt": (7, 0.12, 0.0),
    "wire": (8, 0.25, 0.0),
    "fence": (9, 0.30, 0.7),
    "wood": (10, 0.30, 0.0),
}
REFLECTANCE = np.zeros(16)
POROSITY = np.zeros(16)
for _i, _r, _p in MATERIALS.values():
    REFLECTANCE[_i], POROSITY[_i] = _r, _p


def mat(name: str) -> int:
    """Material id by name."""
    return MATERIALS[name][0]


@dataclass
class TriMesh:
    vertices: np.ndarray  # (V, 3) float64
    triangles: np.ndarray  # (T, 3) int32
    tri_code: np.ndarray  # (T,) uint8 LAS codes
    tri_instance: np.ndarray  # (T,) uint32, 0 = none
    tri_material: np.ndarray  # (T,) uint8 material ids

    def raycasting_scene(self, origin: np.ndarray | None = None):
        """An open3d ``RaycastingScene`` of this mesh (float32, shifted by ``origin``)."""
        import open3d as o3d

        v = self.vertices - (np.zeros(3) if origin is None else origin)
        m = o3d.t.geometry.TriangleMesh()
        m.vertex.positions = o3d.core.Tensor(v.astype(np.float32))
        m.triangle.indices = o3d.core.Tensor(self.triangles.astype(np.int32))
        rc = o3d.t.geometry.RaycastingScene()
        rc.add_triangles(m)
        return rc


def frames(path: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangent, side and up unit vectors along a 3D polyline."""
    t = np.gradient(path, axis=0) if len(path) > 1 else np.array([[1.0, 0, 0]])
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    ref = np.where(np.abs(t[:, 2:3]) > 0.9, [[1.0, 0, 0]], [[0, 0, 1.0]])
    n = np.cross(ref, t)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return t, n, np.cross(t, n)


class MeshBuilder:
    """Collects primitives; :meth:`build` concatenates them into one :class:`TriMesh`."""

    def __init__(self) -> None:
        self._parts: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
        self._nv = 0

    def add(self, v: np.ndarray, f: np.ndarray, code, instance=0, material=0) -> None:
        """Add vertices ``v`` and faces ``f`` (local indices); scalars broadcast per face."""
        if len(f) == 0:
            return
        n = len(f)
        self._parts.append(
            (
                np.asarray(v, float).reshape(-1, 3),
                np.asarray(f, np.int64).reshape(-1, 3) + self._nv,
                np.broadcast_to(np.asarray(code, np.uint8), (n,)),
                np.broadcast_to(np.asarray(instance, np.uint32), (n,)),
                np.broadcast_to(np.asarray(material, np.uint8), (n,)),
            )
        )
        self._nv += len(self._parts[-1][0])

    def boxes(self, centre, axes, half, code, instance=0, material=0) -> None:
        """Oriented boxes: centre (B,3), axes (B,3,3) rows = unit box axes, half sizes (B,3)."""
        c, ax, h = (np.asarray(a, float) for a in (centre, axes, half))
        c, ax, h = c.reshape(-1, 3), ax.reshape(-1, 3, 3), h.reshape(-1, 3)
        corners = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float)
        v = c[:, None] + np.einsum("ck,bk,bkd->bcd", corners, h, ax)
        quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
        f = np.array([t for a, b, cc, d in quads for t in ((a, b, cc), (a, cc, d))])
        faces = (f[None] + 8 * np.arange(len(c))[:, None, None]).reshape(-1, 3)
        self.add(v, faces, _per(code, len(c), 12), _per(instance, len(c), 12), material)

    def sweep(
        self, path, profile, code, instance=0, material=0, side=None, up=None, closed=True, dz=None
    ) -> None:
        """Sweep a 2D ``profile`` (P,2) in (side, up) coordinates along ``path`` (K,3).

        ``dz`` (K, P) adds a vertical offset per vertex (roughness).
        """
        path = np.asarray(path, float)
        prof = np.asarray(profile, float)
        _, n, u = frames(path)
        n = n if side is None else side
        u = u if up is None else up
        k, p = len(path), len(prof)
        v = path[:, None] + prof[None, :, :1] * n[:, None] + prof[None, :, 1:] * u[:, None]
        if dz is not None:
            v[..., 2] += dz
        q = p if closed else p - 1
        i, j = np.meshgrid(np.arange(k - 1), np.arange(q), indexing="ij")
        a, b = i * p + j, i * p + (j + 1) % p
        c, d = a + p, b + p
        f = np.concatenate([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], 1).reshape(-1, 3)
        self.add(v.reshape(-1, 3), f, code, instance, material)

    def tube(self, path, radius: float, code, instance=0, material=0, sides: int = 6) -> None:
        """A closed-profile tube of ``radius`` along ``path``."""
        a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
        self.sweep(path, radius * np.column_stack([np.cos(a), np.sin(a)]), code, instance, material)

    def cylinders(self, base, height, r0, r1, code, instance=0, material=0, sides=8) -> None:
        """Vertical (tapered) cylinders with a top cap: base (B,3), heights, radii (B,)."""
        base = np.asarray(base, float).reshape(-1, 3)
        b = len(base)
        h, r0, r1 = (np.broadcast_to(np.asarray(x, float), (b,)) for x in (height, r0, r1))
        a = np.linspace(0, 2 * np.pi, sides, endpoint=False)
        ring = np.column_stack([np.cos(a), np.sin(a), np.zeros(sides)])
        lo = base[:, None] + ring[None] * r0[:, None, None]
        hi = (
            base[:, None]
            + ring[None] * r1[:, None, None]
            + np.array([0, 0, 1.0]) * h[:, None, None]
        )
        top = (base + np.column_stack([0 * h, 0 * h, h]))[:, None]
        v = np.concatenate([lo, hi, top], 1)
        j = np.arange(sides)
        jn = (j + 1) % sides
        f = np.concatenate(
            [
                np.stack([j, jn, jn + sides], 1),
                np.stack([j, jn + sides, j + sides], 1),
                np.stack([j + sides, jn + sides, np.full(sides, 2 * sides)], 1),
            ]
        )
        nv = 2 * sides + 1
        faces = (f[None] + nv * np.arange(b)[:, None, None]).reshape(-1, 3)
        self.add(v, faces, _per(code, b, len(f)), _per(instance, b, len(f)), material)

    def ellipsoids(
        self, centre, radii, code, instance=0, material=0, nu=8, nv=5, rough=None
    ) -> None:
        """Low-poly ellipsoids: centre (B,3), radii (B,3); ``rough`` (B, V) scales each
        vertex's radius (V = :func:`ellipsoid_vertices`), for irregular lobes."""
        c = np.asarray(centre, float).reshape(-1, 3)
        r = np.asarray(radii, float).reshape(-1, 3)
        th = np.linspace(0, np.pi, nv + 1)[1:-1]
        ph = np.linspace(0, 2 * np.pi, nu, endpoint=False)
        t, p = np.meshgrid(th, ph, indexing="ij")
        unit = np.column_stack(
            [(np.sin(t) * np.cos(p)).ravel(), (np.sin(t) * np.sin(p)).ravel(), np.cos(t).ravel()]
        )
        unit = np.vstack([[0, 0, 1.0], unit, [0, 0, -1.0]])
        v = c[:, None] + unit[None] * r[:, None] * (1.0 if rough is None else rough[..., None])
        f = []
        j = np.arange(nu)
        jn = (j + 1) % nu
        f += list(np.stack([np.zeros(nu, int), 1 + jn, 1 + j], 1))
        for i in range(nv - 2):
            a, b = 1 + i * nu + j, 1 + i * nu + jn
            f += list(np.stack([a, b, b + nu], 1)) + list(np.stack([a, b + nu, a + nu], 1))
        last = len(unit) - 1
        f += list(np.stack([np.full(nu, last), 1 + (nv - 2) * nu + j, 1 + (nv - 2) * nu + jn], 1))
        f = np.array(f)
        faces = (f[None] + len(unit) * np.arange(len(c))[:, None, None]).reshape(-1, 3)
        self.add(v, faces, _per(code, len(c), len(f)), _per(instance, len(c), len(f)), material)

    def heightfield(self, x: np.ndarray, y: np.ndarray, z: np.ndarray, code, material=0) -> None:
        """A grid surface z[i, j] at (x[i], y[j])."""
        nx, ny = len(x), len(y)
        gx, gy = np.meshgrid(x, y, indexing="ij")
        v = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()])
        i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
        a = (i * ny + j).ravel()
        f = np.concatenate(
            [np.stack([a, a + ny, a + ny + 1], 1), np.stack([a, a + ny + 1, a + 1], 1)]
        )
        self.add(v, f, code, 0, material)

    def build(self) -> TriMesh:
        if not self._parts:
            z = np.zeros(0)
            return TriMesh(
                np.zeros((0, 3)),
                np.zeros((0, 3), np.int32),
                z.astype(np.uint8),
                z.astype(np.uint32),
                z.astype(np.uint8),
            )
        v, f, c, i, m = (np.concatenate(p) for p in zip(*self._parts, strict=False))
        return TriMesh(
            v, f.astype(np.int32), c.astype(np.uint8), i.astype(np.uint32), m.astype(np.uint8)
        )


def ellipsoid_vertices(nu: int = 8, nv: int = 5) -> int:
    """Vertices of one :meth:`MeshBuilder.ellipsoids` ellipsoid."""
    return nu * (nv - 1) + 2


def _per(value, n: int, per: int) -> np.ndarray:
    """Broadcast a scalar or a per-primitive array (n,) to per-face (n * per,)."""
    a = np.asarray(value)
    return np.repeat(np.broadcast_to(a, (n,)), per)
