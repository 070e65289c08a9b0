"""Train-LiDAR sensor presets (datasheet figures) and ``--randomise`` draws of every parameter.

A preset fills the fields of :class:`synthetic.lidar.LidarConfig`: beam elevations, columns per
revolution, scan rate, ranges, range noise, beam divergence and whether the unit has dual
returns. Values are from the vendors' datasheets named in :data:`PRESETS`; those marked
approximate in synthetic/README.md could not be checked against a datasheet and are rounded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: LAS code of returns from the train itself (roof, cab nose, roof equipment); a user code.
EGO_CODE = 99


@dataclass(frozen=True)
class Preset:
    """One sensor as its datasheet describes it."""

    name: str
    datasheet: str
    elevations_deg: tuple[float, ...]  # top beam first
    columns: tuple[int, ...]  # columns per revolution the unit offers (first: default)
    rates_hz: tuple[float, ...]  # scan rates the unit offers (first: default)
    max_range_m: float  # bright (80 %) target
    range_10pct_m: float  # 10 % Lambertian target at ~90 % detection probability
    min_range_m: float
    range_noise_m: float  # 1 sigma, strong return
    noise_weak_m: float  # 1 sigma at the detection limit (10 % target at range_10pct_m)
    divergence_mrad: float
    dual: str  # "" (single return only), "second" (strongest + second strongest), "last"
    points_per_s: int  # datasheet, single return


def _uniform(n: int, top: float, bottom: float) -> tuple[float, ...]:
    return tuple(float(v) for v in np.round(np.linspace(top, bottom, n), 4))


def _hdl64() -> tuple[float, ...]:
    """HDL-64E: an upper block of 32 lasers +2.0 to -8.33 deg (~1/3 deg apart) and a lower block
    of 32 lasers -8.87 to -24.9 deg (~1/2 deg apart)."""
    return _uniform(32, 2.0, -8.33) + _uniform(32, -8.87, -24.9)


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
    ),
    "os1-64": Preset(
        "os1-64",
        "Ouster OS1 datasheet",
        _uniform(64, 22.5, -22.5),
        (1024, 512, 2048),
        (10.0, 20.0),
        120.0,
        40.0,
        0.8,
        0.015,
        0.10,
        2.3,
        "second",
        1_310_720,
    ),
    "os1-128": Preset(
        "os1-128",
        "Ouster OS1 datasheet",
        _uniform(128, 22.5, -22.5),
        (1024, 512, 2048),
        (10.0, 20.0),
        120.0,
        40.0,
        0.8,
        0.015,
        0.10,
        3.1,
        "second",
        2_621_440,
    ),
    "os2-128": Preset(
        "os2-128",
        "Ouster OS2 datasheet",
        _uniform(128, 11.25, -11.25),
        (1024, 512, 2048),
        (10.0, 20.0),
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
    ),
}

SENSORS: tuple[str, ...] = tuple(PRESETS)


def preset_fields(name: str, channels: int | None = None) -> dict:
    """LidarConfig fields of preset ``name``; ``channels`` keeps that many of its beams,
    evenly spread (an OS1-32 from an OS1-128)."""
    p = PRESETS[name]
    el = np.asarray(p.elevations_deg)
    if channels is not None and channels != len(el):
        el = el[np.unique(np.round(np.linspace(0, len(el) - 1, channels)).astype(int))]
    return {
        "sensor": name,
        "channels": len(el),
        "elevations_deg": tuple(float(v) for v in el),
        "vfov_deg": (float(el.min()), float(el.max())),
        "rate_hz": p.rates_hz[0],
        "max_range_m": p.max_range_m,
        "range_10pct_m": p.range_10pct_m,
        "min_range_m": p.min_range_m,
        "range_noise_m": p.range_noise_m,
        "noise_weak_m": p.noise_weak_m,
        "divergence_mrad": p.divergence_mrad,
        "dual": p.dual,
        "dual_returns": False,
        **(
            {"columns": p.columns[0], "columns_per_rev": True, "hfov_deg": 360.0}
            if name != "generic"
            else {"columns_per_rev": False}
        ),
    }


#: Documented ranges of what ``--randomise`` draws for a trip (README "Realism" table).
RANDOM_RANGES: dict[str, tuple[float, float]] = {
    "noise_scale": (0.7, 1.5),  # both range-noise figures, times this
    "range_scale": (0.8, 1.1),  # rated ranges (weather, window dirt), times this
    "beam_gain_sigma": (0.03, 0.2),  # per-beam sensitivity spread (1 sigma)
    "dropout": (0.0, 0.02),  # extra random missing returns
    "height_m": (3.6, 4.6),  # sensor above rail top
    "ego_ahead_m": (0.5, 2.0),  # roof ahead of the sensor
    "ego_mount_m": (0.25, 0.6),  # sensor above the roof
    "hfov_deg": (90.0, 360.0),  # azimuth window (360 = whole revolution)
    "v_min_kmh": (60.0, 100.0),  # line speed range of the trip: lower end
    "v_max_kmh": (100.0, 160.0),  # ... and upper end
}


def draw_sensor(
    rng: np.random.Generator, name: str | None = None
) -> tuple[dict, tuple[float, float]]:
    """Draw a sensor for ``--randomise``: preset (unless ``name`` is given), columns, rate, dual
    returns, ego handling and every scale in :data:`RANDOM_RANGES`; returns LidarConfig fields
    and the line-speed range (km/h)."""
    if name is None:
        name = str(rng.choice([s for s in SENSORS if s != "generic"]))
    p = PRESETS[name]
    f = preset_fields(name)
    u = {k: float(rng.uniform(*v)) for k, v in RANDOM_RANGES.items()}
    cols = int(rng.choice(p.columns))
    # Ouster: 2048 columns only at 10 Hz; HDL-64E: columns x rate is fixed by its firing rate
    rates = [20_480 / cols] if name == "hdl-64e" else [r for r in p.rates_hz if r * cols <= 20_480]
    f.update(
        columns=cols,
        rate_hz=float(rng.choice(rates)),
        dual_returns=bool(p.dual and rng.random() < 0.5),
        ego=str(rng.choice(["label", "mask"])),
        range_noise_m=p.range_noise_m * u["noise_scale"],
        noise_weak_m=p.noise_weak_m * u["noise_scale"],
        range_10pct_m=p.range_10pct_m * u["range_scale"],
        max_range_m=p.max_range_m * u["range_scale"],
        beam_gain_sigma=u["beam_gain_sigma"],
        dropout=u["dropout"],
        height_m=u["height_m"],
        ego_ahead_m=u["ego_ahead_m"],
        ego_mount_m=u["ego_mount_m"],
        hfov_deg=round(u["hfov_deg"], 1),
        beam_seed=int(rng.integers(2**31)),
    )
    return f, (u["v_min_kmh"], u["v_max_kmh"])
