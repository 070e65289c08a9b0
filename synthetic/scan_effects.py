"""Sensor effects of the train LiDAR: signal strength, detection, range noise, echo selection
(single or dual returns) and returns from the train itself (the ego vehicle).

Signal of an echo: ``s = reflectivity * share * (0.2 + 0.8 cos(incidence)) * beam_gain / r^2``
(``share``: the part of the footprint the surface fills). A 10 % target at the rated range
``range_10pct_m`` gives ``s_rated = 0.1 / range_10pct_m^2``, detected with probability 0.9:
``p = (1 - dropout) / (1 + (s_rated / s)^2 / 9)``. Range noise (1 sigma) is ``noise_weak_m``
at ``s_rated`` and scales as 1 / sqrt(s), between ``range_noise_m`` and 3x ``noise_weak_m``
(the Ouster OS1 datasheet: 10 cm at SNR 12, 3 cm at SNR 100, 1.5 cm above SNR 250).
"""

from __future__ import annotations

import numpy as np

#: Diffuse reflectivity per LAS code (1 = bright; 65 pole, 66 signal, 67 cabinet, 68 trough,
#: 69 train and 99 own roof painted metal); codes not listed use ``DEFAULT_REFLECTIVITY``.
REFLECTIVITY: dict[int, float] = {
    1: 0.3,
    2: 0.2,
    3: 0.4,
    4: 0.45,
    5: 0.5,
    6: 0.3,
    10: 0.6,
    13: 0.35,
    14: 0.45,
    15: 0.35,
    17: 0.25,
    64: 0.4,
    65: 0.35,
    66: 0.4,
    67: 0.35,
    68: 0.3,
    69: 0.3,
    99: 0.3,
}
DEFAULT_REFLECTIVITY = 0.3


def signal(refl, share, cos, r, gain) -> np.ndarray:
    """Received signal of echoes (relative units, see the module docstring)."""
    return refl * share * (0.2 + 0.8 * cos) * gain / np.maximum(r, 0.3) ** 2


def detect_probability(s: np.ndarray, cfg) -> np.ndarray:
    """Probability that an echo of signal ``s`` is reported."""
    rated = 0.1 / cfg.range_10pct_m**2
    ratio = rated / np.maximum(s, 1e-30)
    return (1.0 - cfg.dropout) / (1.0 + ratio * ratio / 9.0)


def range_sigma(s: np.ndarray, cfg) -> np.ndarray:
    """Range noise (1 sigma, m) of echoes of signal ``s``: ``noise_weak_m`` at the detection
    limit, falling as 1 / sqrt(signal) to ``range_noise_m``, at most 3x ``noise_weak_m``."""
    rated = 0.1 / cfg.range_10pct_m**2
    weak = cfg.noise_weak_m * np.sqrt(rated / np.maximum(s, 1e-30))
    return np.clip(weak, cfg.range_noise_m, 3.0 * cfg.noise_weak_m)


def beam_gains(cfg, n: int) -> np.ndarray:
    """Sensitivity (mean 1) of each of ``n`` beams, fixed for a unit by ``cfg.beam_seed``."""
    rng = np.random.default_rng([cfg.beam_seed, 77])
    return np.clip(rng.normal(1.0, cfg.beam_gain_sigma, n), 0.5, 1.5)


def ego_boxes(cfg) -> np.ndarray:
    """Boxes (K, 2, 3) of the own train in the train frame at the sensor (x forward, z up).

    ``roof``: the car body below the roof, reaching ``ego_ahead_m`` ahead of the sensor, and
    roof equipment. ``front`` (a unit on the cab front): the cab from 0.3 m above rail top to
    at least 1 m above the sensor, its face ``ego_behind_m`` behind the sensor, and the two
    lamp housings beside the unit (``|y|`` from 1.1 m) that reach forward to its plane: every
    ray behind the sensor hits the cab."""
    if getattr(cfg, "mount", "roof") == "front":
        w, b = cfg.ego_half_width_m, cfg.ego_behind_m
        lo, top = 0.3 - cfg.height_m, max(4.3 - cfg.height_m, 1.0)
        body = [[-cfg.ego_length_m, -w, lo], [-b, w, top]]
        left, right = [[-b - 0.01, 1.1, lo], [0.0, w, top]], [[-b - 0.01, -w, lo], [0.0, -1.1, top]]
        return np.array([body, left, right], np.float64)
    top = -cfg.ego_mount_m
    body = [
        [-cfg.ego_length_m, -cfg.ego_half_width_m, top - 3.0],
        [cfg.ego_ahead_m, cfg.ego_half_width_m, top],
    ]
    roof_unit = [[-6.0, -0.8, top - 0.01], [-3.5, 0.8, top + 0.45]]
    return np.array([body, roof_unit], np.float64)


def ego_hits(dirs: np.ndarray, cfg) -> tuple[np.ndarray, np.ndarray]:
    """Range to the own train along each ray (train frame, :func:`synthetic.sensor_mount.to_train`;
    inf: none) and |cos| of incidence."""
    t_best = np.full(len(dirs), np.inf)
    cos = np.ones(len(dirs))
    if cfg.ego == "none":
        return t_best, cos
    inv = 1.0 / np.where(np.abs(dirs) < 1e-12, 1e-12, dirs)
    for lo, hi in ego_boxes(cfg):
        t0, t1 = lo * inv, hi * inv
        near = np.minimum(t0, t1)
        t_in, t_out = near.max(1), np.maximum(t0, t1).min(1)
        hit = (t_in <= t_out) & (t_in > 0.05) & (t_in < t_best)
        axis = near.argmax(1)
        t_best[hit] = t_in[hit]
        cos[hit] = np.abs(dirs[hit, axis[hit]])
    return t_best, cos


def choose_returns(strength: np.ndarray, rng_t: np.ndarray, dual: str, want_dual: bool):
    """Echoes to report from (E, N) strengths (0: none) and ranges: the strongest per ray and,
    in dual mode, the second strongest (``"second"``, Ouster) or the last (``"last"``,
    Velodyne; the second strongest when the last is the strongest). Returns (echo, ray)
    index pairs."""
    n = strength.shape[1]
    ray = np.arange(n)
    first = strength.argmax(0)
    has = strength[first, ray] > 0
    e_idx, r_idx = [first[has]], [ray[has]]
    if want_dual and dual:
        rest = strength.copy()
        rest[first, ray] = 0.0
        second = rest.argmax(0)
        if dual == "last":
            last = np.where(strength > 0, rng_t, -np.inf).argmax(0)
            second = np.where(last != first, last, second)
        ok = has & (second != first) & (strength[second, ray] > 0)
        e_idx.append(second[ok])
        r_idx.append(ray[ok])
    return np.concatenate(e_idx), np.concatenate(r_idx)


def merge_solid(echo: dict, rays: np.ndarray, t, code, inst, cos, refl) -> None:
    """Merge opaque hits (range ``t``, inf: none) of ``rays`` into the solid rows 1-2 of
    ``echo``, nearest hit wins: in front of the first solid echo the hit takes the whole pulse
    and hides what was behind; behind a porous first echo it takes what passed it."""
    t1, t2, share1 = echo["t"][1, rays], echo["t"][2, rays], echo["share"][1, rays]
    front = t < t1
    behind = ~front & (t < t2) & (share1 < 1.0)
    for row, sel, share in ((1, front, 1.0), (2, behind, 1.0 - share1)):
        idx = rays[sel]
        echo["t"][row, idx], echo["code"][row, idx], echo["inst"][row, idx] = (
            t[sel],
            code[sel],
            inst[sel],
        )
        echo["cos"][row, idx], echo["refl"][row, idx] = cos[sel], refl[sel]
        echo["share"][row, idx] = share if row == 1 else share[sel]
    hid = rays[front]
    echo["t"][2, hid], echo["share"][2, hid] = np.inf, 0.0
