"""``python -m synthetic {als,trip,preview}`` (typer + rich), with railseg's error conventions.

Bad input (a setting out of its range, a used output folder, a missing tile) is one line on
stderr, ``error: ...``, and exit code 2, checked before anything is written. Ctrl-C exits 130
and SIGTERM 143, each with one line. Paths are printed literally.
"""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from synthetic.limits import RANGES, check, check_duration

app = typer.Typer(
    name="python -m synthetic",
    help="Synthetic railway LiDAR with exact truth: ALS tiles, train-LiDAR trips, previews. "
    "Example: python -m synthetic als out/als --tiles 2 --seed 0",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

_OUT, _SCENE, _SURVEY, _SENSOR = "Output", "Scene", "ALS survey", "Sensor and GNSS"


def _r(name: str) -> str:
    return RANGES[name].text()


_SEED = typer.Option(help=f"Seed, {_r('seed')}: same seed, same bytes. Example: --seed 2026",
                     rich_help_panel=_SCENE)  # fmt: skip
_GAUGE = typer.Option(
    help=f"Track gauge (inner rail-head faces), {_r('gauge')}; default 1.435 (standard). "
    "Example: --gauge 1.668",
    rich_help_panel=_SCENE,
    show_default=False,
)
_OVERWRITE = typer.Option(
    "--overwrite",
    help="Write into a folder that is not empty: first remove the files this command writes "
    "there (and nothing else). Example: --overwrite",
    rich_help_panel=_OUT,
)
_PROGRESS = typer.Option(help="Show a progress bar. Example: --no-progress", rich_help_panel=_OUT)


class Survey(StrEnum):
    helicopter = "helicopter"
    uav = "uav"
    fixed_wing = "fixed-wing"


@app.command()
def als(
    outdir: Annotated[Path, typer.Argument(help="Folder for the tiles. Example: out/als")],
    tiles: Annotated[int, typer.Option(help=f"Number of tiles, {_r('tiles')}. Example: --tiles 4",
                                       rich_help_panel=_OUT)] = 1,
    seed: Annotated[int, _SEED] = 0,
    start: Annotated[int, typer.Option(help=f"Index of the first tile, {_r('start')}. "
                                       "Example: --start 10", rich_help_panel=_OUT)] = 0,
    size: Annotated[float, typer.Option(help=f"Tile edge, {_r('size')}. Example: --size 100",
                                        rich_help_panel=_SURVEY)] = 200.0,
    density: Annotated[float | None, typer.Option(
        help=f"Mean ALS density over the covered area, {_r('density')}; drawn from the survey's "
        "range if not set (helicopter 30-70). Example: --density 30",
        rich_help_panel=_SURVEY, show_default=False)] = None,
    survey: Annotated[Survey | None, typer.Option(
        help="helicopter: corridor flight along the track, 50-400 m (default); uav: 30-150 m, "
        "denser; fixed-wing: strips at 300-1000 m on a random heading. Example: --survey uav",
        rich_help_panel=_SURVEY, show_default=False)] = None,
    ideal: Annotated[bool, typer.Option(
        "--ideal", help="ALS error model off: no footprint mixing, strip offsets, boresight or "
        "gain; constant range noise. Example: --ideal", rich_help_panel=_SURVEY)] = False,
    randomise: Annotated[bool, typer.Option(
        "--randomise", help="Draw every survey, sensor and error parameter (and the survey "
        "itself, if not given) across its full documented range. Example: --randomise",
        rich_help_panel=_SURVEY)] = False,
    tracks: Annotated[int | None, typer.Option(
        help=f"Parallel tracks, {_r('tracks')}; drawn if not set. Example: --tracks 2",
        rich_help_panel=_SCENE, show_default=False)] = None,
    gauge: Annotated[float | None, _GAUGE] = None,
    ground_preclassified: Annotated[bool, typer.Option(
        "--ground-preclassified",
        help="The input copy has ground as 2 and the rest as 1. Example: --ground-preclassified",
        rich_help_panel=_OUT)] = False,
    las: Annotated[bool, typer.Option("--las", help="Write .las instead of .laz. Example: --las",
                                      rich_help_panel=_OUT)] = False,
    overwrite: Annotated[bool, _OVERWRITE] = False,
    progress: Annotated[bool, _PROGRESS] = True,
) -> None:  # fmt: skip
    """Write labelled ALS tiles: truth, stripped input, drawn parameters.

    Example: python -m synthetic als out/als --tiles 4 --seed 0 --density 30
    """
    for name, value in (("tiles", tiles), ("seed", seed), ("start", start), ("size", size),
                        ("density", density), ("tracks", tracks), ("gauge", gauge)):  # fmt: skip
        check(name, value)
    from synthetic.tiles import generate_tiles

    paths = generate_tiles(
        outdir, tiles=tiles, seed=seed, start=start, size=size, density=density,
        n_tracks=tracks, gauge=gauge, ground_preclassified=ground_preclassified, laz=not las,
        progress=progress, overwrite=overwrite, survey=survey.value if survey else None,
        ideal=ideal, randomise=randomise,
    )  # fmt: skip
    print(f"wrote {len(paths)} files to {outdir}")


class Poles(StrEnum):
    many = "many"
    few = "few"


class Sensor(StrEnum):
    generic = "generic"
    os1_64 = "os1-64"
    os1_128 = "os1-128"
    os2_128 = "os2-128"
    hdl_64e = "hdl-64e"


class Trains(StrEnum):
    none = "none"
    parked = "parked"
    passing = "passing"
    both = "both"


class Ego(StrEnum):
    label = "label"
    mask = "mask"
    none = "none"


def _preset(option: str) -> str:
    return f"{option}; default: the --sensor preset's"


@app.command()
def trip(
    outdir: Annotated[Path, typer.Argument(help="Folder for the trip. Example: out/trip01")],
    seed: Annotated[int, _SEED] = 0,
    duration: Annotated[float, typer.Option(
        help=f"Seconds of driving, {_r('duration')} and at least one scan period. "
        "Example: --duration 60", rich_help_panel=_SCENE)] = 60.0,
    poles: Annotated[Poles, typer.Option(
        help="many: electrified, urban; few: mostly unelectrified. Example: --poles few",
        rich_help_panel=_SCENE)] = Poles.many,
    gauge: Annotated[float | None, _GAUGE] = None,
    trains: Annotated[Trains, typer.Option(
        help="Other trains: parked (1-2 on free track beside the route), passing (one on the "
        "other main track at 80-160 km/h, oncoming in 75 %, seen with its motion), both or "
        "none. Example: --trains none", rich_help_panel=_SCENE)] = Trains.both,
    sensor: Annotated[Sensor | None, typer.Option(
        help="Sensor preset from its datasheet: os1-64, os1-128 (Ouster OS1, 45 deg; default), "
        "os2-128 (Ouster OS2, 22.5 deg), hdl-64e (Velodyne, +2..-24.9 deg), generic (seed "
        "001's 64 x 1024 over 120 deg). Example: --sensor hdl-64e", rich_help_panel=_SENSOR,
        show_default=False)] = None,
    randomise: Annotated[bool, typer.Option(
        "--randomise", help="Draw the sensor (unless --sensor is given), its columns, rate, "
        "noise, range, beam gains, dropout, mount, ego box and the line speeds across their "
        "documented ranges. Example: --randomise", rich_help_panel=_SENSOR)] = False,
    channels: Annotated[int | None, typer.Option(
        help=_preset(f"Beams kept, evenly spread, {_r('channels')}") + ". Example: --channels 32",
        rich_help_panel=_SENSOR, show_default=False)] = None,
    columns: Annotated[int | None, typer.Option(
        help=_preset(f"Columns per revolution (generic: per window), {_r('columns')}")
        + ". Example: --columns 2048", rich_help_panel=_SENSOR, show_default=False)] = None,
    hfov_deg: Annotated[float | None, typer.Option(
        help=_preset(f"Azimuth window centred ahead, {_r('hfov-deg')} (360 for presets)")
        + ". Example: --hfov-deg 120", rich_help_panel=_SENSOR, show_default=False)] = None,
    rate_hz: Annotated[float | None, typer.Option(
        help=_preset(f"Scan rate, {_r('rate-hz')}") + ". Example: --rate-hz 20",
        rich_help_panel=_SENSOR, show_default=False)] = None,
    max_range_m: Annotated[float | None, typer.Option(
        help=_preset(f"Maximum range, {_r('max-range-m')}") + ". Example: --max-range-m 120",
        rich_help_panel=_SENSOR, show_default=False)] = None,
    motion_distortion: Annotated[bool, typer.Option(
        "--motion-distortion/--no-motion-distortion",
        help="Cast each column from its own pose along the moving train, as a real sensor "
        "sees it. Example: --no-motion-distortion", rich_help_panel=_SENSOR)] = True,
    deskewed: Annotated[bool, typer.Option(
        "--deskewed", help="Write each scan corrected to its sweep-end pose (poses.txt). "
        "Example: --deskewed", rich_help_panel=_SENSOR)] = False,
    dual_returns: Annotated[bool, typer.Option(
        "--dual-returns", help="Second echo per ray where the sensor has a dual mode "
        "(Ouster: second strongest; HDL-64E: last). Example: --dual-returns",
        rich_help_panel=_SENSOR)] = False,
    ego: Annotated[Ego | None, typer.Option(
        help="Returns from the own train (roof, roof equipment): label (code 99, default), "
        "mask (drop them) or none (no train body). Example: --ego mask",
        rich_help_panel=_SENSOR, show_default=False)] = None,
    gnss_rate_hz: Annotated[float | None, typer.Option(
        help=f"GNSS fix rate, {_r('gnss-rate-hz')}; drawn if not set. Example: --gnss-rate-hz 10",
        rich_help_panel=_SENSOR, show_default=False)] = None,
    overwrite: Annotated[bool, _OVERWRITE] = False,
    progress: Annotated[bool, _PROGRESS] = True,
) -> None:  # fmt: skip
    """Write a train-LiDAR trip: SemanticKITTI scans, poses, GNSS, OSM map.

    Example: python -m synthetic trip out/trip01 --seed 1 --duration 60 --sensor os2-128
    """
    for name, value in (("seed", seed), ("gauge", gauge), ("channels", channels),
                        ("columns", columns), ("hfov-deg", hfov_deg), ("rate-hz", rate_hz),
                        ("max-range-m", max_range_m), ("gnss-rate-hz", gnss_rate_hz)):  # fmt: skip
        check(name, value)
    from synthetic.sensors import PRESETS

    name = sensor.value if sensor else (None if randomise else "os1-128")
    check_duration(duration, rate_hz or PRESETS[name or "os1-128"].rates_hz[0])
    from synthetic.gnss import draw_gnss_config
    from synthetic.trip import _rngs, generate_trip

    gnss = None
    if gnss_rate_hz is not None:
        gnss = draw_gnss_config(_rngs(seed)["gnss"], rate_hz=gnss_rate_hz)
    given = {"channels": channels, "columns": columns, "hfov_deg": hfov_deg, "rate_hz": rate_hz,
             "max_range_m": max_range_m, "ego": ego.value if ego else None,
             "dual_returns": dual_returns or None}  # fmt: skip
    out = generate_trip(
        outdir, seed, duration, poles.value, gnss=gnss, gauge=gauge, progress=progress,
        overwrite=overwrite, sensor=name, randomise=randomise, trains=trains.value,
        motion_distortion=motion_distortion, deskewed=deskewed,
        **{k: v for k, v in given.items() if v is not None},
    )  # fmt: skip
    print(f"wrote {out}")


@app.command()
def preview(
    tile: Annotated[Path, typer.Argument(help="A truth tile. Example: out/als/tile_000.laz")],
    out: Annotated[Path | None, typer.Option("--out", "-o", help="PNG to write (default: beside "
                                             "the tile). Example: -o tile_000.png",
                                             show_default=False)] = None,
    slab: Annotated[float, typer.Option(help=f"Cross-section thickness, {_r('slab')}. "
                                        "Example: --slab 3")] = 2.0,
) -> None:  # fmt: skip
    """Render a top view and a cross section coloured by class (PNG).

    Example: python -m synthetic preview out/als/tile_000.laz -o tile_000.png
    """
    check("slab", slab)
    from synthetic.preview import render

    print(f"wrote {render(tile, out, slab=slab)}")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (0, 2 for bad input, 130/143 if stopped)."""
    from synthetic.clirun import run_app

    return run_app(app, argv)
