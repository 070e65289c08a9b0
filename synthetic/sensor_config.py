"""The sensor of a trip: a LidarConfig from a preset, a ``--randomise`` draw or explicit fields."""

from __future__ import annotations

import numpy as np

from synthetic.lidar import LidarConfig
from synthetic.limits import SettingError
from synthetic.sensors import PRESETS, SENSORS, draw_sensor, preset_fields

#: Line speeds of a trip unless ``randomise`` draws them (km/h).
LINE_SPEEDS_KMH = (60.0, 160.0)


def lidar_config(
    rng: np.random.Generator,
    sensor: str | None = None,
    randomise: bool = False,
    lidar: LidarConfig | None = None,
    **fields,
) -> tuple[LidarConfig, tuple[float, float]]:
    """The trip's sensor and line-speed range.

    ``lidar`` (default: the generic sensor), or preset ``sensor``
    (:data:`synthetic.sensors.PRESETS`), or with ``randomise`` that preset (or a drawn one)
    with every parameter drawn from ``rng`` (:func:`synthetic.sensors.draw_sensor`). Explicit
    ``fields`` override; ``channels`` with a preset keeps that many of its beams (at most
    all of them).
    """
    if sensor is not None and sensor not in SENSORS:
        raise SettingError(f"--sensor must be one of {', '.join(SENSORS)} (got {sensor!r})")
    v_range = LINE_SPEEDS_KMH
    if randomise:
        base, v_range = draw_sensor(rng, sensor)
    elif sensor is not None:
        base = preset_fields(sensor)
    else:
        base = (lidar or LidarConfig()).model_dump()
    if "channels" in fields and base.get("sensor", "generic") == "generic":
        base["elevations_deg"] = None  # the generic sensor spreads any number of beams evenly
    elif "channels" in fields:
        name, n = base["sensor"], len(PRESETS[base["sensor"]].elevations_deg)
        if not 1 <= fields["channels"] <= n:
            raise SettingError(
                f"--channels must be between 1 and {n} for --sensor {name} "
                f"(got {fields['channels']})"
            )
        sub = preset_fields(name, fields.pop("channels"))
        base.update({k: sub[k] for k in ("channels", "elevations_deg", "vfov_deg")})
    return LidarConfig(**{**base, **fields}), v_range
