"""Scene model shared by the ALS sampler and the train-LiDAR ray caster.

``build_scene(axes, params, rng)`` turns track centre lines (local E, N, U at rail-top level,
~1 m vertex spacing; plain (M, 3) arrays or :class:`~synthetic.alignment.TrackAxis` with cant)
into one triangle mesh with a LAS code, instance id and material per triangle, a list of thin
wires (treated specially by the samplers), and ``truth``: every parameter drawn.
Axes may be parallel tracks of a corridor or a network whose branches merge at switches.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from synthetic.alignment import TrackAxis
from synthetic.mesh import MeshBuilder, TriMesh
from synthetic.wire import Wire


@dataclass
class SceneParams:
    """Everything drawn per scene. :meth:`draw` draws each field; keyword overrides win."""

    gauge: float = 1.435  # m between the inner rail-head faces (track.STANDARD_GAUGE)
    rail_head_width: float = 0.072
    rail_height: float = 0.172
    sleeper_spacing: float = 0.6
    sleeper_length: float = 2.6
    ballast_shoulder: float = 0.4
    ballast_depth: float = 0.3
    ballast_roughness: float = 0.03
    electrified: bool = True
    electrified_fraction: float = 1.0  # of each axis' length, from a random start
    contact_height: float = 5.5
    system_height: float = 1.4
    trolley: bool = False  # a single contact (trolley) wire, no messenger or droppers
    stagger: float = 0.3
    sag_60m: float = 0.4  # messenger sag of a 60 m span; scales with span squared
    mast_spacing: float = 55.0
    mast_offset: float = 3.2  # mast centre from the nearest track centre line
    mast_type: str = "h_beam"  # h_beam | lattice | concrete | mixed
    mast_side: str = "left"  # left | right | alternate (single tracks)
    portal_prob: float = 0.3  # chance a group of parallel tracks gets portals
    contact_diameter: float = 0.012
    messenger_diameter: float = 0.011
    dropper_spacing: float = 7.0
    feeder: bool = False
    hv_crossing: bool = False
    terrain_relief: float = 1.5
    terrain_offset: float = 0.0  # natural ground minus formation level (< 0: embankment)
    terrain_res: float = 1.0
    embankment_slope: float = 1.5  # horizontal per vertical
    trees_per_ha: float = 15.0
    shrubs_per_ha: float = 30.0
    n_buildings: int = 2
    station: bool = False
    noise_barrier: bool = False
    fence: bool = True
    n_signals: int = 2
    lamp_posts: bool = False
    # lineside objects (synthetic.lineside; drawn by synthetic.lineside.draw_params)
    telegraph_line: bool = False  # a row of telegraph poles with wires along the line
    pole_spacing: float = 50.0  # m between telegraph poles
    n_lighting_poles: int = 0  # tall lighting poles with cross arms beside the tracks
    n_cabinets: int = 0  # relay cabinets (location cases)
    cable_trough: bool = False  # concrete cable troughs along the track
    lineside_veg_per_100m: float = 0.0  # trees and shrubs 2-5 m from the outer rail
    overbridge: bool = False
    level_crossing: bool = False
    tunnel_prob: float = 0.15  # chance :meth:`draw` gives the scene a tunnel
    tunnel: bool = False  # a tunnel over the tracks (synthetic.tunnel)
    # railway objects (drawn by synthetic.track_objects.draw_params)
    turnouts: int = 0  # crossovers / sidings added to a corridor (synthetic.turnout)
    parked_trains: int = 0  # trains standing on the tracks (synthetic.trains)
    train_tracks: list | None = None  # axis names trains may stand on (None: corridor tracks)
    railway_bridge: bool = False  # the railway on a bridge over a road or stream
    overlap_prob: float = 0.0  # chance per track of a catenary overlap with anchor masts

    @classmethod
    def draw(cls, rng: np.random.Generator, randomise: bool = False, **overrides) -> SceneParams:
        """Draw every field at random from ``rng``; ``overrides`` fix chosen fields.

        ``randomise`` draws the lineside fields across their whole documented range
        (synthetic/README.md, Realism); they come from a generator jumped off ``rng``.

        ``tunnel`` is drawn with probability ``tunnel_prob`` from a generator jumped off
        ``rng``, so it consumes none of ``rng``'s draws (scenes without a tunnel are unchanged).
        """
        from synthetic.track import STANDARD_GAUGE
        from synthetic.tunnel import side_rng

        u = rng.uniform
        electrified = bool(rng.random() < 0.85)
        wide = float(overrides.get("gauge", cls.gauge)) / STANDARD_GAUGE  # sleepers scale
        d = dict(
            sleeper_spacing=u(0.58, 0.65),
            sleeper_length=u(2.5, 2.6) * wide,
            ballast_shoulder=u(0.3, 0.55),
            ballast_depth=u(0.25, 0.4),
            ballast_roughness=u(0.015, 0.04),
            electrified=electrified,
            electrified_fraction=1.0 if rng.random() < 0.75 else u(0.3, 0.7),
            contact_height=u(5.0, 6.6),
            system_height=u(1.1, 1.8),
            stagger=u(0.2, 0.4),
            sag_60m=u(0.25, 0.6),
            mast_spacing=u(40.0, 70.0),
            mast_offset=u(2.8, 3.6),
            mast_type=str(rng.choice(["h_beam", "lattice", "concrete", "mixed"])),
            mast_side=str(rng.choice(["left", "right", "alternate"])),
            portal_prob=u(0, 1),
            contact_diameter=u(0.011, 0.0135),
            messenger_diameter=u(0.009, 0.014),
            dropper_spacing=u(5.0, 10.0),
            feeder=bool(rng.random() < 0.35),
            hv_crossing=bool(rng.random() < 0.3),
            terrain_relief=u(0.2, 3.0),
            terrain_offset=u(-3.0, 2.5),
            embankment_slope=u(1.5, 2.0),
            trees_per_ha=u(0, 40),
            shrubs_per_ha=u(0, 80),
            n_buildings=int(rng.poisson(2.5)),
            station=bool(rng.random() < 0.25),
            noise_barrier=bool(rng.random() < 0.3),
            fence=bool(rng.random() < 0.5),
            n_signals=int(rng.poisson(1.5)),
            lamp_posts=bool(rng.random() < 0.3),
            overbridge=bool(rng.random() < 0.2),
            level_crossing=bool(rng.random() < 0.15),
        )
        from synthetic.lineside import draw_params as draw_lineside

        d.update(draw_lineside(side_rng(rng, 2), randomise))
        from synthetic.track_objects import draw_params as draw_railway

        d.update(draw_railway(side_rng(rng, 3), randomise))
        d = {k: (float(v) if isinstance(v, np.floating) else v) for k, v in d.items()}
        unknown = set(overrides) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise TypeError(f"unknown scene parameters: {sorted(unknown)}")
        if (
            randomise
        ):  # OHL_RANDOMISED: compact catenary to 2 m systems, and tram-style trolley wires
            ohl = side_rng(rng, 4)
            d["system_height"] = float(ohl.uniform(0.3, 2.0))
            d["contact_height"] = float(ohl.uniform(4.95, 6.5))
            d["trolley"] = bool(ohl.random() < 0.15)
        prob = float(overrides.get("tunnel_prob", cls.tunnel_prob))
        d["tunnel_prob"] = prob
        d["tunnel"] = bool(side_rng(rng, 1).random() < prob)
        return cls(**{**d, **overrides})


#: Scene fields that ``randomise`` draws over a wider range than a plain draw.
OHL_RANDOMISED = ("system_height", "contact_height", "trolley")


@dataclass
class Scene:
    meshes: TriMesh
    wires: list[Wire]
    truth: dict
    axes: list[TrackAxis]
    rails: list[dict]  # {"axis", "side", "top": (K, 3) rail-head top centre}
    ground: object  # callable (N, 2) -> (N,) terrain height
    extent: tuple[float, float, float, float]
    tunnel: object = None  # synthetic.tunnel.Tunnel or None


@dataclass
class Ctx:
    """What the part builders share while a scene is built."""

    axes: list[TrackAxis]
    params: SceneParams
    rng: np.random.Generator
    mesh: MeshBuilder
    extent: tuple[float, float, float, float]
    wires: list[Wire] = field(default_factory=list)
    truth: dict = field(default_factory=dict)
    rails: list[dict] = field(default_factory=list)
    keepout: list[tuple[float, float, float]] = field(default_factory=list)  # x, y, radius
    next_instance: int = 1
    ground: object = None
    tunnel: object = None  # synthetic.tunnel.Tunnel once planned
    turnouts: list = field(default_factory=list)  # synthetic.turnout.describe records

    def __post_init__(self) -> None:
        pts = [a.xyz[:, :2] for a in self.axes]
        self._ids = np.concatenate([np.full(len(p), i) for i, p in enumerate(pts)])
        self._vix = np.concatenate([np.arange(len(p)) for p in pts])
        self._tree = cKDTree(np.concatenate(pts))
        # distances only: an unbalanced tree answers far-off points (a trip's terrain) 4-5x
        # faster, with the same distances (ties between shared switch vertices aside)
        self._fast = cKDTree(np.concatenate(pts), balanced_tree=False, compact_nodes=False)
        self._z = np.concatenate([a.xyz[:, 2] for a in self.axes])

    def instance(self) -> int:
        self.next_instance += 1
        return self.next_instance - 1

    def nearest_track(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Distance to the nearest track vertex, its axis and its vertex index."""
        d, i = self._tree.query(np.asarray(xy, float).reshape(-1, 2))
        return d, self._ids[i], self._vix[i]

    def track_distance(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance to the nearest track vertex and that vertex's height."""
        d, i = self._fast.query(np.asarray(xy, float).reshape(-1, 2))
        return d, self._z[i]

    def free(self, xy: np.ndarray, clearance: float) -> np.ndarray:
        """True where no track centre line and no keep-out zone lies within ``clearance``
        (nor the tunnel, if any)."""
        xy = np.asarray(xy, float).reshape(-1, 2)
        ok = self.track_distance(xy)[0] >= clearance
        for x, y, r in self.keepout:
            ok &= np.hypot(xy[:, 0] - x, xy[:, 1] - y) >= r
        if self.tunnel is not None:
            ok &= ~self.tunnel.contains(xy, clearance)
        return ok


def _as_axis(a) -> TrackAxis:
    return a if isinstance(a, TrackAxis) else TrackAxis(np.asarray(a, float))


def build_scene(
    track_axes: list,
    params: SceneParams,
    rng: np.random.Generator,
    extent: tuple[float, float, float, float] | None = None,
    margin: float = 30.0,
) -> Scene:
    """Build the scene around ``track_axes`` within ``extent`` (xmin, ymin, xmax, ymax).

    Without ``extent`` the bounding box of the axes plus ``margin`` is used. The terrain grid
    covers the extent at ``params.terrain_res`` (coarsened to stay below ~1.5 M cells).
    """
    from synthetic import bridges, ohl, surroundings, track, trains, tunnel, turnout, turnout_mesh

    axes = [_as_axis(a) for a in track_axes]
    axes += turnout.corridor_axes(axes, params, rng)  # a network keeps its own switches
    if extent is None:
        allp = np.concatenate([a.xyz[:, :2] for a in axes])
        extent = (*(allp.min(0) - margin), *(allp.max(0) + margin))
    ctx = Ctx(axes, params, rng, MeshBuilder(), tuple(float(e) for e in extent))
    ctx.truth["params"] = dataclasses.asdict(params)
    ctx.turnouts = turnout.describe(axes, params.gauge, params.rail_head_width)
    ctx.truth["turnouts"] = turnout.truth(ctx.turnouts)
    ctx.ground = surroundings.terrain(ctx)
    surroundings.plan_keepouts(ctx)
    tunnel.plan(ctx)
    bridges.plan(ctx)
    for i in range(len(axes)):
        track.add_track(ctx, i)
    turnout_mesh.add_all(ctx)
    ohl.add_overhead_line(ctx)
    trains.add_parked(ctx)
    bridges.add(ctx)
    tunnel.add(ctx)
    surroundings.add_surroundings(ctx)
    mesh = ctx.mesh.build()
    return Scene(mesh, ctx.wires, ctx.truth, axes, ctx.rails, ctx.ground, ctx.extent, ctx.tunnel)
