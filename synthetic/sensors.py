"""Train-LiDAR sensor presets (datasheet figures) and ``--randomise`` draws of every parameter.

A preset fills the fields of :class:`synthetic.lidar.LidarConfig`: beam elevations, columns per
revolution, scan rate, ranges, range noise, beam divergence and whether the unit has dual
returns. Values are from the vendors' datasheets named in :data:`PRESETS`; those marked
approximate in synthetic/README.md could not be checked against a datasheet and are rounded.
"""

from __future__ import annotations

import numpy as np

from synthetic.sensor_intensity import CONVENTIONS
from synthetic.sensor_presets import PRESETS, SENSORS, Preset

#: LAS code of returns from the train itself (roof, cab nose, roof equipment); a user code.
EGO_CODE = 99


#: The presets and their names (defined in :mod:`synthetic.sensor_presets`).
__all__ = ["EGO_CODE", "PRESETS", "RANDOM_RANGES", "SENSORS", "Preset", "draw_sensor"]


def preset_fields(name: str, channels: int | None = None) -> dict:
    """LidarConfig fields of preset ``name``; ``channels`` keeps that many of its beams,
    evenly spread (an OS1-32 from an OS1-128)."""
    p = PRESETS[name]
    el = np.asarray(p.elevations_deg)
    if channels is not None and channels != len(el):
        el = el[np.unique(np.round(np.linspace(0, len(el) - 1, channels)).astype(int))]
    rosette = p.pattern == "rosette"
    half = p.window_deg / 2
    return {
        "sensor": name,
        "channels": len(el),
        "elevations_deg": None if rosette else tuple(float(v) for v in el),
        "vfov_deg": (-half, half) if rosette else (float(el.min()), float(el.max())),
        "rate_hz": p.rates_hz[0],
        "max_range_m": p.max_range_m,
        "range_10pct_m": p.range_10pct_m,
        "min_range_m": p.min_range_m,
        "range_noise_m": p.range_noise_m,
        "noise_weak_m": p.noise_weak_m,
        "divergence_mrad": p.divergence_mrad,
        "dual": p.dual,
        "dual_returns": False,
        "columns": p.columns[0],
        "columns_per_rev": p.window_deg >= 360.0,
        "hfov_deg": p.window_deg,
        "pattern": p.pattern,
        "mount": p.mount,
        "height_m": p.height_m,
    }


#: Documented ranges of what ``--randomise`` draws for a trip (README "Realism" table).
RANDOM_RANGES: dict[str, tuple[float, float]] = {
    "noise_scale": (0.7, 1.5),  # both range-noise figures, times this
    "range_scale": (0.8, 1.1),  # rated ranges (weather, window dirt), times this
    "beam_gain_sigma": (0.03, 0.2),  # per-beam sensitivity spread (1 sigma)
    "dropout": (0.0, 0.02),  # extra random missing returns
    "height_m": (1.5, 4.6),  # sensor above rail top: MOUNT_HEIGHTS_M by the preset's mount
    "ego_ahead_m": (0.5, 2.0),  # roof ahead of the sensor
    "ego_mount_m": (0.25, 0.6),  # sensor above the roof
    "hfov_deg": (90.0, 360.0),  # azimuth window of a spinning unit (360 = whole revolution)
    "v_min_kmh": (60.0, 100.0),  # line speed range of the trip: lower end
    "v_max_kmh": (100.0, 160.0),  # ... and upper end
    "pitch_deg": (-10.0, 5.0),  # mount pitch, nose up positive
    "ego_behind_m": (0.8, 1.5),  # front mount: the cab face behind the sensor
}

#: Sensor above rail top by mount: on the roof, or on the cab front / behind the windscreen.
MOUNT_HEIGHTS_M: dict[str, tuple[float, float]] = {"roof": (3.6, 4.6), "front": (1.5, 4.0)}


def draw_sensor(
    rng: np.random.Generator, name: str | None = None
) -> tuple[dict, tuple[float, float]]:
    """Draw a sensor for ``--randomise``: preset (unless ``name`` is given), columns, rate, dual
    returns, ego handling, mount height and pitch, intensity convention and every scale in
    :data:`RANDOM_RANGES`; returns LidarConfig fields and the line-speed range (km/h)."""
    if name is None:
        name = str(rng.choice([s for s in SENSORS if s != "generic"]))
    p = PRESETS[name]
    f = preset_fields(name)
    u = {k: float(rng.uniform(*v)) for k, v in RANDOM_RANGES.items() if k != "height_m"}
    cols = int(rng.choice(p.columns))
    # Ouster: 2048 columns only at 10 Hz; Velodyne: columns x rate is fixed by its firing rate
    rates = [p.firing_hz / cols] if p.firing_hz else [r for r in p.rates_hz if r * cols <= 20_480]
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
        height_m=float(rng.uniform(*MOUNT_HEIGHTS_M[p.mount])),
        ego_ahead_m=u["ego_ahead_m"],
        ego_mount_m=u["ego_mount_m"],
        ego_behind_m=u["ego_behind_m"],
        hfov_deg=round(u["hfov_deg"], 1) if p.window_deg >= 360.0 else p.window_deg,
        beam_seed=int(rng.integers(2**31)),
        pitch_deg=round(u["pitch_deg"], 2),
        intensity_convention=str(rng.choice(CONVENTIONS)),
    )
    return f, (u["v_min_kmh"], u["v_max_kmh"])
