"""The train-LiDAR presets: datasheet figures of each unit (:data:`PRESETS`).

Spinning units (Ouster, Velodyne) count columns per revolution; a forward-facing solid-state
unit sweeps a ``window_deg`` window ahead (``raster``, Hesai AT128-like) or draws a
non-repetitive rosette (Livox Avia-like, :mod:`synthetic.sensor_patterns`). ``mount`` says what
of the own train the unit sees: ``roof`` (the roof below it, reaching ahead) or ``front`` (on the
cab front: the cab hides the rear half, :func:`synthetic.scan_effects.ego_boxes`). Figures
marked approximate in synthetic/README.md could not be checked against a datasheet and are
rounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Preset:
    """One sensor as its datasheet describes it."""

    name: str
    datasheet: str
    elevations_deg: tuple[float, ...]  # top beam first (rosette: one 0 per channel)
    columns: tuple[int, ...]  # columns per revolution (or window) the unit offers (first: default)
    rates_hz: tuple[float, ...]  # scan rates the unit offers (first: default)
    max_range_m: float  # bright (80 %) target
    range_10pct_m: float  # 10 % Lambertian target at ~90 % detection probability
    min_range_m: float
    range_noise_m: float  # 1 sigma, strong return
    noise_weak_m: float  # 1 sigma at the detection limit (10 % target at range_10pct_m)
    divergence_mrad: float
    dual: str  # "" (single return only), "second" (strongest + second strongest), "last"
    points_per_s: int  # datasheet, single return
    window_deg: float = 360.0  # 360: columns per revolution; else columns over this window
    pattern: str = "grid"  # "grid" (beams x columns) or "rosette"
    mount: str = "roof"  # "roof" or "front" (see the module docstring)
    height_m: float = 3.8  # default mounting height above rail top
    firing_hz: float = 0.0  # > 0: columns x rate is fixed at this (Velodyne); else at most 20,480


def _uniform(n: int, top: float, bottom: float) -> tuple[float, ...]:
    return tuple(float(v) for v in np.round(np.linspace(top, bottom, n), 4))


def _hdl64() -> tuple[float, ...]:
    """HDL-64E: an upper block of 32 lasers +2.0 to -8.33 deg (~1/3 deg apart) and a lower block
    of 32 lasers -8.87 to -24.9 deg (~1/2 deg apart)."""
    return _uniform(32, 2.0, -8.33) + _uniform(32, -8.87, -24.9)


_OUSTER = ((1024, 512, 2048), (10.0, 20.0))


def _os1(name: str, beams: int, divergence: float, pts: int, **kw) -> Preset:
    el = _uniform(beams, 22.5, -22.5)
    sheet = kw.pop("datasheet", "Ouster OS1 datasheet")
    return Preset(
        name, sheet, el, *_OUSTER, 120.0, 40.0, 0.8, 0.015, 0.10, divergence, "second", pts, **kw
    )


PRESETS: dict[str, Preset] = {
    "generic": Preset(
        "generic",
        "seed 001's sensor (no datasheet)",
        _uniform(64, 15.0, -25.0),
        (1024,),
        (10.0,),
        200.0,
        120.0,
        1.0,
        0.02,
        0.02,
        3.0,
        "",
        655_360,
        window_deg=120.0,
    ),
    "os1-64": _os1("os1-64", 64, 2.3, 1_310_720),
    "os1-128": _os1("os1-128", 128, 3.1, 2_621_440),
    "os2-128": Preset(
        "os2-128",
        "Ouster OS2 datasheet",
        _uniform(128, 11.25, -11.25),
        *_OUSTER,
        240.0,
        120.0,
        1.0,
        0.025,
        0.10,
        1.6,
        "second",
        2_621_440,
    ),
    "hdl-64e": Preset(
        "hdl-64e",
        "Velodyne HDL-64E S3 datasheet and manual",
        _hdl64(),
        (2048, 4096, 1024),
        (10.0, 5.0, 20.0),
        120.0,
        50.0,
        0.9,
        0.02,
        0.06,
        2.0,
        "last",
        1_333_312,
        firing_hz=20_480.0,
    ),
    "vlp-16": Preset(
        "vlp-16",
        "Velodyne VLP-16 (Puck) datasheet",
        _uniform(16, 15.0, -15.0),
        (1800, 900, 3600),
        (10.0, 20.0, 5.0),
        100.0,
        50.0,
        0.5,
        0.015,
        0.05,
        3.0,
        "last",
        300_000,
        firing_hz=18_000.0,
    ),
    "hdl-32e": Preset(
        "hdl-32e",
        "Velodyne HDL-32E datasheet",
        _uniform(32, 10.67, -30.67),
        (2048, 1024),
        (10.0, 20.0),
        100.0,
        50.0,
        1.0,
        0.02,
        0.06,
        2.8,
        "last",
        695_000,
        firing_hz=20_480.0,
    ),
    "os1-64-front": _os1(
        "os1-64-front",
        64,
        2.3,
        1_310_720,
        datasheet="Ouster OS1 datasheet, on the cab front",
        mount="front",
        height_m=2.2,
    ),
    "at128": Preset(
        "at128",
        "Hesai AT128 datasheet",
        _uniform(128, 12.9, -12.5),
        (1200,),
        (10.0,),
        210.0,
        200.0,
        0.5,
        0.02,
        0.05,
        1.0,
        "last",
        1_536_000,
        window_deg=120.0,
        mount="front",
        height_m=2.8,
    ),
    "avia": Preset(
        "avia",
        "Livox Avia datasheet",
        (0.0,) * 12,
        (2000,),
        (10.0,),
        450.0,
        190.0,
        1.0,
        0.02,
        0.05,
        2.0,
        "last",
        240_000,
        window_deg=70.4,
        pattern="rosette",
        mount="front",
        height_m=2.8,
    ),
}

SENSORS: tuple[str, ...] = tuple(PRESETS)
