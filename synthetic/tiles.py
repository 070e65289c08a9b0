"""Labelled ALS tiles: a pure function of (seed, tile index), written through railseg.io.las."""

from __future__ import annotations

import dataclasses
import datetime
import inspect
import json
from pathlib import Path

import numpy as np

from synthetic.alignment import draw_corridor
from synthetic.als_scan import ALSParams, sample_als
from synthetic.limits import SettingError, check
from synthetic.scene import Scene, SceneParams, build_scene
from synthetic.survey import RANGES as SURVEY_RANGES
from synthetic.survey import SURVEYS

CRS_EPSG = 7415  # Amersfoort / RD New + NAP height
MARGIN = 15.0  # scene beyond the tile edge (occluders, terrain)
CREATION_DATE = datetime.date(2026, 1, 1)  # LAS header date: the same bytes on any day
MAX_POINTS = 15e6  # per tile (size^2 x density): about 6 GB while the tile is made


def check_survey(
    size: float, density: float | None, survey: str | None, randomise: bool = False
) -> None:
    """Refuse an unknown survey preset, or a tile of more than ``MAX_POINTS`` points."""
    if survey is not None and survey not in SURVEYS:
        raise SettingError(f"--survey must be one of {', '.join(SURVEYS)} (got {survey!r})")
    if density is None:  # the top of the range it is drawn from
        per = SURVEY_RANGES["density"]
        names = [survey] if survey else (list(SURVEYS) if randomise else ["helicopter"])
        density = max(per[n][1 if randomise else 0][1] for n in names)
    if size * size * density > MAX_POINTS:
        top = (MAX_POINTS / density) ** 0.5
        raise SettingError(
            f"--size {size:g} m at {density:g} pts/m² makes about "
            f"{size * size * density / 1e6:.0f} M points, more than {MAX_POINTS / 1e6:.0f} M "
            f"per tile: use --size {int(top)} or less at that density"
        )


def make_tile(
    seed: int,
    index: int,
    *,
    size: float = 200.0,
    density: float | None = None,
    n_tracks: int | None = None,
    gauge: float | None = None,
    scene_overrides: dict | None = None,
    als_overrides: dict | None = None,
    corridor_overrides: dict | None = None,
    survey: str | None = None,
    randomise: bool = False,
    ideal: bool = False,
    mast_designs: str | None = None,
) -> tuple[dict, Scene, dict]:
    """Draw and scan one tile. Returns (points in world coordinates, scene, metadata).

    ``gauge`` (m between the inner rail-head faces; default ``SceneParams.gauge``, 1.435) sets
    the rails, sleepers and ballast of every track; the json records it as ``gauge_m``.

    ``corridor_overrides``: keywords of ``draw_corridor`` / ``draw_alignment`` (e.g.
    ``{"curve_prob": 0.0, "max_grade": 0.0}``: straight and flat), recorded in the json.
    ``survey``: ``helicopter`` (default), ``uav`` or ``fixed-wing`` (:mod:`synthetic.survey`);
    ``randomise``: every survey and error parameter (and, where the scene supports it, every
    scene parameter) from its full documented range; ``ideal``: the ALS error model off.
    ``mast_designs`` (``"concrete,lattice"``): each mast's design drawn from these, equally
    weighted (:mod:`synthetic.mast_designs`, its own generator: the rest of the tile is
    unchanged); None keeps the scene's one mast type.
    """
    check("seed", seed, "seed")
    check("size", size, "size")
    check("density", density, "density")
    check("tracks", n_tracks, "n_tracks")
    check("gauge", gauge, "gauge")
    check_survey(size, density, survey, randomise)
    ss = np.random.SeedSequence([int(seed), int(index)])
    r_cor, r_scene, r_als = (np.random.default_rng(s) for s in ss.spawn(3))
    origin = np.array(
        [float(r_cor.integers(20, 270) * 1000), float(r_cor.integers(310, 610) * 1000), 0.0]
    )
    centre = np.array([*(size / 2 + r_cor.uniform(-0.2, 0.2, 2) * size), r_cor.uniform(-2, 25)])
    cor = draw_corridor(
        r_cor,
        size * np.sqrt(2) + 120.0,
        centre=centre,
        n_tracks=n_tracks,
        **(corridor_overrides or {}),
    )
    scene_ov = dict(scene_overrides or {})
    if gauge is not None:
        scene_ov["gauge"] = float(gauge)
    if randomise and "randomise" in inspect.signature(SceneParams.draw).parameters:
        scene_ov["randomise"] = True
    params = SceneParams.draw(r_scene, **scene_ov)
    if mast_designs is not None:
        from synthetic import mast_designs as md

        md.attach(params, md.draw(int(seed) * 100_000 + int(index), designs=mast_designs))
    ext = (-MARGIN, -MARGIN, size + MARGIN, size + MARGIN)
    scene = build_scene(cor.axes, params, r_scene, extent=ext)
    ov = dict(als_overrides or {})
    if density is not None:
        ov["density"] = float(density)
    if ideal:
        ov["errors"] = False
    als = ALSParams.draw(
        r_als,
        survey=survey,
        randomise=randomise,
        track_heading=cor.heading,
        track_point=tuple(centre[:2]),
        **ov,
    )
    info: dict = {}
    pts = sample_als(scene, als, r_als, bbox=(0.0, 0.0, size, size), info=info)
    pts["xyz"] = pts["xyz"] + origin
    meta = {
        "seed": int(seed),
        "index": int(index),
        "size_m": size,
        "gauge_m": params.gauge,
        "origin": origin.tolist(),
        "crs_epsg": CRS_EPSG,
        "local_frame": "local = world - origin",
        "corridor": cor.truth(),
        "centre_local": centre.tolist(),
        "als": {**dataclasses.asdict(als), **info},
        "scene": scene.truth,
        "axes_local": [a.xyz[::10].round(3).tolist() for a in scene.axes],
        "n_points": int(len(pts["xyz"])),
        "class_counts": {
            str(int(c)): int(n)
            for c, n in zip(*np.unique(pts["classification"], return_counts=True), strict=False)
        },
    }
    if corridor_overrides:  # only when given: tiles without overrides keep their exact bytes
        meta["corridor_overrides"] = dict(corridor_overrides)
    return pts, scene, meta


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(type(o))


def write_tile(
    outdir: Path | str,
    seed: int,
    index: int,
    *,
    laz: bool = True,
    ground_preclassified: bool = False,
    **options,
) -> list[Path]:
    """Write ``tile_XXX.laz`` (truth), ``tile_XXX_input.laz`` (stripped) and ``tile_XXX.json``."""
    import pyproj

    from railseg.io.las import write_points

    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    pts, _, meta = make_tile(seed, index, **options)
    meta["ground_preclassified"] = bool(ground_preclassified)
    wkt = pyproj.CRS.from_epsg(CRS_EPSG).to_wkt()
    ext = ".laz" if laz else ".las"
    stem = outdir / f"tile_{index:03d}"
    common = {
        k: pts[k]
        for k in (
            "intensity",
            "return_number",
            "number_of_returns",
            "gps_time",
            "scan_angle",
            "point_source_id",
        )
    }
    truth = Path(f"{stem}{ext}")
    write_points(
        truth,
        pts["xyz"],
        classification=pts["classification"],
        **common,
        extra={"instance": pts["instance"]},
        crs_wkt=wkt,
        creation_date=CREATION_DATE,
    )
    stripped = np.ones(len(pts["xyz"]), np.uint8)
    if ground_preclassified:
        stripped[pts["classification"] == 2] = 2
    inp = Path(f"{stem}_input{ext}")
    write_points(
        inp,
        pts["xyz"],
        classification=stripped,
        **common,
        crs_wkt=wkt,
        creation_date=CREATION_DATE,
    )
    js = Path(f"{stem}.json")
    js.write_text(json.dumps(meta, indent=1, sort_keys=True, default=_json_default))
    return [truth, inp, js]


def generate_tiles(
    outdir: Path | str,
    tiles: int = 1,
    seed: int = 0,
    *,
    start: int = 0,
    size: float = 200.0,
    density: float | None = None,
    n_tracks: int | None = None,
    gauge: float | None = None,
    ground_preclassified: bool = False,
    laz: bool = True,
    progress: bool = True,
    overwrite: bool | None = None,
    scene_overrides: dict | None = None,
    als_overrides: dict | None = None,
    corridor_overrides: dict | None = None,
    survey: str | None = None,
    randomise: bool = False,
    ideal: bool = False,
    mast_designs: str | None = None,
) -> list[Path]:
    """Write tiles ``start .. start + tiles - 1``; each depends only on (seed, index).

    Every setting is checked against :data:`synthetic.limits.RANGES` before anything is drawn.
    ``overwrite``: None writes into ``outdir`` as it is; False refuses a non-empty folder; True
    first removes the tiles there (:func:`synthetic.outdir.prepare_outdir`).
    """
    from rich.progress import Progress

    from synthetic.outdir import ALS_OUTPUTS, prepare_outdir

    check("tiles", tiles, "tiles")
    check("start", start, "start")
    for name, value, label in (
        ("seed", seed, "seed"),
        ("size", size, "size"),
        ("density", density, "density"),
        ("tracks", n_tracks, "n_tracks"),
        ("gauge", gauge, "gauge"),
    ):
        check(name, value, label)  # all of them before the folder is touched
    check_survey(size, density, survey, randomise)
    prepare_outdir(outdir, ALS_OUTPUTS, overwrite)

    paths: list[Path] = []
    opts = dict(
        size=size,
        density=density,
        n_tracks=n_tracks,
        gauge=gauge,
        laz=laz,
        ground_preclassified=ground_preclassified,
        scene_overrides=scene_overrides,
        als_overrides=als_overrides,
        corridor_overrides=corridor_overrides,
        survey=survey,
        randomise=randomise,
        ideal=ideal,
        mast_designs=mast_designs,
    )
    with Progress(disable=not progress, transient=True) as bar:
        task = bar.add_task("ALS tiles", total=tiles)
        for i in range(start, start + tiles):
            paths += write_tile(outdir, seed, i, **opts)
            bar.advance(task)
    return paths
