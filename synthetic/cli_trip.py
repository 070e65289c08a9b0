"""``python -m synthetic trip``: a train-LiDAR trip with its sensor and GNSS options."""

from __future__ import annotations

from enum import StrEnum
from pathlib import Path
from typing import Annotated

import typer

from synthetic.cli_options import (
    GAUGE,
    GNSS_BIAS,
    GNSS_OUTAGE,
    GNSS_SIGMA,
    INTENSITY_CONVENTION,
    LOOKALIKES,
    MAP_MAST_OFFSET,
    MAP_MASTS,
    MAP_MASTS_MOVED,
    MAP_RAIL_OFFSET,
    MAST_DESIGNS,
    OVERWRITE,
    PANEL_SCENE,
    PANEL_SENSOR,
    PROGRESS,
    SEED,
    SENSOR_HEIGHT,
    SENSOR_PITCH,
    ranged,
)
from synthetic.limits import SettingError, check, check_duration
from synthetic.osm import MapErrors


class Poles(StrEnum):
    many = "many"
    few = "few"


class Sensor(StrEnum):
    generic = "generic"
    os1_64 = "os1-64"
    os1_128 = "os1-128"
    os2_128 = "os2-128"
    hdl_64e = "hdl-64e"
    vlp_16 = "vlp-16"
    hdl_32e = "hdl-32e"
    os1_64_front = "os1-64-front"
    at128 = "at128"
    avia = "avia"


class Intensity(StrEnum):
    float = "float"
    uint8 = "uint8"
    uint16 = "uint16"
    reflectivity = "reflectivity"
    raw = "raw"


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


def trip(
    outdir: Annotated[Path, typer.Argument(help="Folder for the trip. Example: out/trip01")],
    seed: Annotated[int, SEED] = 0,
    duration: Annotated[
        float,
        typer.Option(
            help=f"Seconds of driving, {ranged('duration')} and at least one scan period. "
            "Example: --duration 60",
            rich_help_panel=PANEL_SCENE,
        ),
    ] = 60.0,
    poles: Annotated[
        Poles,
        typer.Option(
            help="many: electrified, urban; few: mostly unelectrified. Example: --poles few",
            rich_help_panel=PANEL_SCENE,
        ),
    ] = Poles.many,
    gauge: Annotated[float | None, GAUGE] = None,
    trains: Annotated[
        Trains,
        typer.Option(
            help="Other trains: parked (1-2 on free track beside the route), passing (one on the "
            "other main track at 80-160 km/h, oncoming in 75 %, seen with its motion), both or "
            "none. Example: --trains none",
            rich_help_panel=PANEL_SCENE,
        ),
    ] = Trains.both,
    sensor: Annotated[
        Sensor | None,
        typer.Option(
            help="Sensor preset from its datasheet: os1-64, os1-128 (Ouster OS1, 45 deg; default), "
            "os2-128 (Ouster OS2, 22.5 deg), hdl-64e, hdl-32e, vlp-16 (Velodyne), os1-64-front "
            "(on the cab front, the cab hides the rear half), at128 (Hesai-like raster, 120 x "
            "25.4 deg), avia (Livox-like rosette, 70.4 deg), generic (seed 001's 64 x 1024 over "
            "120 deg). Example: --sensor hdl-64e",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    randomise: Annotated[
        bool,
        typer.Option(
            "--randomise",
            help="Draw the sensor (unless --sensor is given), its columns, rate, "
            "noise, range, beam gains, dropout, mount height and pitch, ego box, intensity "
            "convention and the line speeds across their documented ranges. Example: --randomise",
            rich_help_panel=PANEL_SENSOR,
        ),
    ] = False,
    channels: Annotated[
        int | None,
        typer.Option(
            help=_preset(f"Beams kept, evenly spread, {ranged('channels')}")
            + ". Example: --channels 32",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    columns: Annotated[
        int | None,
        typer.Option(
            help=_preset(f"Columns per revolution (generic: per window), {ranged('columns')}")
            + ". Example: --columns 2048",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    hfov_deg: Annotated[
        float | None,
        typer.Option(
            help=_preset(f"Azimuth window centred ahead, {ranged('hfov-deg')} (360 for presets)")
            + ". Example: --hfov-deg 120",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    rate_hz: Annotated[
        float | None,
        typer.Option(
            help=_preset(f"Scan rate, {ranged('rate-hz')}") + ". Example: --rate-hz 20",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    max_range_m: Annotated[
        float | None,
        typer.Option(
            help=_preset(f"Maximum range, {ranged('max-range-m')}")
            + ". Example: --max-range-m 120",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    motion_distortion: Annotated[
        bool,
        typer.Option(
            "--motion-distortion/--no-motion-distortion",
            help="Cast each column from its own pose along the moving train, as a real sensor "
            "sees it. Example: --no-motion-distortion",
            rich_help_panel=PANEL_SENSOR,
        ),
    ] = True,
    deskewed: Annotated[
        bool,
        typer.Option(
            "--deskewed",
            help="Write each scan corrected to its sweep-end pose (poses.txt). Example: --deskewed",
            rich_help_panel=PANEL_SENSOR,
        ),
    ] = False,
    dual_returns: Annotated[
        bool,
        typer.Option(
            "--dual-returns",
            help="Second echo per ray where the sensor has a dual mode "
            "(Ouster: second strongest; HDL-64E: last). Example: --dual-returns",
            rich_help_panel=PANEL_SENSOR,
        ),
    ] = False,
    ego: Annotated[
        Ego | None,
        typer.Option(
            help="Returns from the own train (roof, roof equipment): label (code 99, default), "
            "mask (drop them) or none (no train body). Example: --ego mask",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    sensor_height_m: Annotated[float | None, SENSOR_HEIGHT] = None,
    sensor_pitch_deg: Annotated[float | None, SENSOR_PITCH] = None,
    intensity_convention: Annotated[Intensity | None, INTENSITY_CONVENTION] = None,
    mast_designs: Annotated[str | None, MAST_DESIGNS] = None,
    lookalikes: Annotated[bool | None, LOOKALIKES] = None,
    gnss_rate_hz: Annotated[
        float | None,
        typer.Option(
            help=f"GNSS fix rate, {ranged('gnss-rate-hz')}; drawn if not set. "
            "Example: --gnss-rate-hz 10",
            rich_help_panel=PANEL_SENSOR,
            show_default=False,
        ),
    ] = None,
    map_masts: Annotated[float | None, MAP_MASTS] = None,
    map_masts_moved: Annotated[float | None, MAP_MASTS_MOVED] = None,
    map_mast_offset_m: Annotated[float | None, MAP_MAST_OFFSET] = None,
    map_rail_offset_m: Annotated[float | None, MAP_RAIL_OFFSET] = None,
    gnss_outage_s: Annotated[float, GNSS_OUTAGE] = 0.0,
    gnss_sigma_m: Annotated[float | None, GNSS_SIGMA] = None,
    gnss_bias_m: Annotated[float | None, GNSS_BIAS] = None,
    overwrite: Annotated[bool, OVERWRITE] = False,
    progress: Annotated[bool, PROGRESS] = True,
) -> None:
    """Write a train-LiDAR trip: SemanticKITTI scans, poses, GNSS, OSM map.

    Example: python -m synthetic trip out/trip01 --seed 1 --duration 60 --sensor os2-128
    """
    for name, value in (
        ("seed", seed),
        ("gauge", gauge),
        ("channels", channels),
        ("columns", columns),
        ("hfov-deg", hfov_deg),
        ("rate-hz", rate_hz),
        ("max-range-m", max_range_m),
        ("gnss-rate-hz", gnss_rate_hz),
    ):
        check(name, value)
    from synthetic.sensor_mount import check_mount
    from synthetic.sensors import PRESETS

    check_mount("sensor-height-m", sensor_height_m)
    check_mount("sensor-pitch-deg", sensor_pitch_deg)
    from synthetic import mast_designs as md

    md.check_option(mast_designs)

    name = sensor.value if sensor else (None if randomise else "os1-128")
    check_duration(duration, rate_hz or PRESETS[name or "os1-128"].rates_hz[0])
    from synthetic.trip import generate_trip

    given = {
        "channels": channels,
        "columns": columns,
        "hfov_deg": hfov_deg,
        "rate_hz": rate_hz,
        "max_range_m": max_range_m,
        "ego": ego.value if ego else None,
        "dual_returns": dual_returns or None,
        "height_m": sensor_height_m,
        "pitch_deg": sensor_pitch_deg,
        "intensity_convention": intensity_convention.value if intensity_convention else None,
    }
    scene = {"scene_mast_designs": mast_designs, "scene_lookalikes": lookalikes}
    errors = MapErrors.of_options(map_masts, map_masts_moved, map_mast_offset_m, map_rail_offset_m)
    if gnss_outage_s >= duration:
        raise SettingError(f"--gnss-outage-s {gnss_outage_s:g} must be shorter than --duration")
    out = generate_trip(
        outdir,
        seed,
        duration,
        poles.value,
        map_errors=errors,
        gnss_outage_s=gnss_outage_s,
        gnss_sigma_m=gnss_sigma_m,
        gnss_bias_m=gnss_bias_m,
        gnss_rate_hz=gnss_rate_hz,
        gauge=gauge,
        progress=progress,
        overwrite=overwrite,
        sensor=name,
        randomise=randomise,
        trains=trains.value,
        motion_distortion=motion_distortion,
        deskewed=deskewed,
        **{k: v for k, v in {**given, **scene}.items() if v is not None},
    )
    print(f"wrote {out}")
