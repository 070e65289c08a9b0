"""Synthetic truth that ``railseg adapt`` mixes into a user's tiles: the anchor set.

Self-training on a survey's own tiles learns what the teacher and the student agree on; a
share of crops with exact truth keeps the classes the teacher is unsure of from drifting. The
core package never imports the generators, so the truth ships as data:
``railseg/models/als_anchor.npz``, railway-centred crops of synthetic tiles from several
survey families (made by ``python -m bench.experiments.make_anchor``, which lists its tiles).

Format (numpy ``.npz``, one row per point, crops concatenated): ``xyz_cm`` int16 (N, 3),
centimetres from the crop's centre; ``intensity`` uint16 (LAS counts); ``return_number`` and
``number_of_returns`` uint8; ``labels`` uint8 training indices (255: ignore); ``sizes`` int64
(C,), the points of each crop; ``names``, the tile each crop came from.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railseg.errors import InputError
from railseg.net.sources import Cloud

#: The shipped anchor set.
ANCHOR = Path(__file__).resolve().parents[1] / "models" / "als_anchor.npz"
_KEYS = ("xyz_cm", "intensity", "return_number", "number_of_returns", "labels", "sizes", "names")


def crop_cloud(cloud: Cloud, centre: np.ndarray, half: float, most: int, seed: int) -> Cloud:
    """The points of ``cloud`` within ``half`` m of ``centre`` (xy), at most ``most`` of them
    (a seeded subsample in input order), moved to the centre."""
    d = np.abs(cloud.xyz[:, :2] - centre[None, :2])
    idx = np.flatnonzero((d[:, 0] < half) & (d[:, 1] < half))
    if len(idx) > most:
        idx = np.sort(np.random.default_rng(seed).choice(idx, most, replace=False))
    out = cloud.take(idx)
    out.xyz = (out.xyz - centre[None, :].astype(np.float32)).astype(np.float32)
    return out


def save_anchor(crops: list[Cloud], path: Path | str) -> None:
    """Write crops (centred, within +-327 m) as an anchor set."""
    cat = {
        "xyz_cm": np.concatenate([np.round(c.xyz * 100) for c in crops]).astype(np.int16),
        "intensity": np.concatenate(
            [np.round(np.clip(c.intensity, 0, 1) * 65535) for c in crops]
        ).astype(np.uint16),
        "return_number": np.concatenate([_col(c.return_number, len(c)) for c in crops]),
        "number_of_returns": np.concatenate([_col(c.number_of_returns, len(c)) for c in crops]),
        "labels": np.concatenate([c.labels for c in crops]).astype(np.uint8),
        "sizes": np.array([len(c) for c in crops], np.int64),
        "names": np.array([c.name for c in crops]),
    }
    with open(path, "wb") as f:
        np.savez_compressed(f, **cat)


def _col(values: np.ndarray | None, n: int) -> np.ndarray:
    return np.zeros(n, np.uint8) if values is None else np.asarray(values, np.uint8)


def load_anchor(path: Path | str = ANCHOR) -> list[Cloud]:
    """The crops of an anchor set as training clouds (weights 1)."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in _KEYS}
    except (OSError, ValueError, KeyError) as exc:
        raise InputError(path, f"not a railseg anchor set ({type(exc).__name__})") from None
    ends = np.cumsum(data["sizes"])
    if len(ends) == 0 or ends[-1] != len(data["labels"]):
        raise InputError(path, "not a railseg anchor set (crop sizes do not add up)")
    out = []
    for k, (a, b) in enumerate(zip(np.r_[0, ends[:-1]], ends, strict=True)):
        out.append(
            Cloud(
                str(data["names"][k]),
                data["xyz_cm"][a:b].astype(np.float32) / np.float32(100.0),
                data["intensity"][a:b].astype(np.float32) / np.float32(65535.0),
                data["return_number"][a:b].copy(),
                data["number_of_returns"][a:b].copy(),
                data["labels"][a:b].copy(),
                np.ones(b - a, np.float32),
            )
        )
    return out
