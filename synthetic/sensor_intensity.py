"""What a scan's stored intensity is: the driver's convention (``--intensity-convention``).

Every convention starts from an echo's signal ``s`` (synthetic.scan_effects.signal:
reflectivity x share x incidence term x beam gain / r^2) and one multiplicative noise draw
(1 ± 0.05) per point:

- ``float`` (the default): 0-1, ``s r^2 / (1 + (r / 80 m)^2)``, falling slowly with range;
- ``uint8``, ``uint16``: the same scaled to 0-255 / 0-65535 and rounded (a driver's counts);
- ``reflectivity``: calibrated reflectivity in percent, 0-100 and range-independent: the beam
  gain and the range are taken out (``100 s r^2 / gain``; a white Lambertian target at normal
  incidence gives 100), rounded, as an Ouster's reflectivity channel;
- ``raw``: the signal itself, range-dependent (``∝ 1 / r^2``), in counts: :data:`RAW_AT_LIMIT`
  counts at the detection limit (a 10 % target at the rated range), rounded, saturating at 65535.

The scan file keeps float32 either way (KITTI layout); trip.json records the convention.
"""

from __future__ import annotations

import numpy as np

#: The conventions, the default first.
CONVENTIONS: tuple[str, ...] = ("float", "uint8", "uint16", "reflectivity", "raw")
#: Ranges of the stored values per convention.
INTENSITY_RANGES: dict[str, tuple[float, float]] = {
    "float": (0.0, 1.0),
    "uint8": (0.0, 255.0),
    "uint16": (0.0, 65535.0),
    "reflectivity": (0.0, 100.0),
    "raw": (0.0, 65535.0),
}
#: Raw counts of a 10 % target at the rated range (an SNR of about 10).
RAW_AT_LIMIT = 10.0


def stored_intensity(
    convention: str,
    sig: np.ndarray,
    true_range: np.ndarray,
    gain: np.ndarray,
    noise: np.ndarray,
    range_10pct_m: float,
) -> np.ndarray:
    """Intensity of returns of signal ``sig`` at ``true_range`` (m) from beams of ``gain``,
    times the noise draw ``noise``, in ``convention`` (module docstring)."""
    r2 = np.maximum(true_range, 0.3) ** 2
    if convention == "raw":
        rated = 0.1 / range_10pct_m**2
        return np.clip(np.round(RAW_AT_LIMIT * sig / rated * noise), 0.0, 65535.0)
    if convention == "reflectivity":
        return np.clip(np.round(100.0 * sig * r2 / gain * noise), 0.0, 100.0)
    raw = sig * r2 / (1.0 + (true_range / 80.0) ** 2)
    unit = np.clip(raw * noise, 0.0, 1.0)
    if convention == "float":
        return unit
    return np.round(unit * INTENSITY_RANGES[convention][1])
