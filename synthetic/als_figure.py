"""The ALS error-model figure: rail cross sections, points per metre of rail, strip differences.

``python -m synthetic.als_figure synthetic/figures/als_error_model.png`` draws small tiles of one
seed with and without the error model (:mod:`synthetic.als_errors`) and plots

1. the rail cross section (lateral offset from the rail centre vs height above the rail top),
   ideal beside with errors, coloured by truth class;
2. rail points per metre of rail for each survey preset, ideal and with errors;
3. height differences between overlapping strips on open ground, with the AHN limits
   (5 cm systematic, 5 cm random).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

SEED = 11
SCENE = {"electrified": True, "electrified_fraction": 1.0, "overbridge": False}


def _rail_section(ideal: bool, survey: str = "helicopter", density: float = 30.0):
    """(lateral, dz, class) of points within 0.4 m of a rail, and rail points per metre."""
    from scipy.spatial import cKDTree

    from synthetic.tiles import make_tile

    pts, scene, meta = make_tile(
        SEED,
        0,
        size=80.0,
        density=density,
        n_tracks=1,
        survey=survey,
        ideal=ideal,
        scene_overrides=SCENE,
    )
    xyz = pts["xyz"] - np.asarray(meta["origin"])
    lat, dz, cls, per_m = [], [], [], []
    for r in scene.rails:
        top = r["top"]
        seg = np.linalg.norm(np.diff(top[:, :2], axis=0), axis=1)
        tree = cKDTree(top[:, :2])
        d, i = tree.query(xyz[:, :2])
        near = (d < 0.4) & (i > 0) & (i < len(top) - 1)
        t = top[np.minimum(i + 1, len(top) - 1), :2] - top[np.maximum(i - 1, 0), :2]
        n = (
            np.column_stack([-t[:, 1], t[:, 0]])
            / np.maximum(np.linalg.norm(t, axis=1), 1e-9)[:, None]
        )
        side = np.einsum("ij,ij->i", xyz[:, :2] - top[i, :2], n)
        lat.append(side[near])
        dz.append(xyz[near, 2] - top[i[near], 2])
        cls.append(pts["classification"][near])
        inside = (top[:, 0] > 0) & (top[:, 0] < 80) & (top[:, 1] > 0) & (top[:, 1] < 80)
        length = seg[inside[1:] & inside[:-1]].sum()
        per_m.append(((pts["classification"][near] == 10).sum()) / max(length, 1e-9))
    return np.concatenate(lat), np.concatenate(dz), np.concatenate(cls), float(np.mean(per_m))


def _strip_differences(ideal: bool, seed: int = 3) -> np.ndarray:
    """Mean height difference per 1 m ground cell seen by two strips (fixed-wing survey)."""
    from synthetic.tiles import make_tile

    pts, _, _ = make_tile(seed, 0, size=100.0, density=15.0, survey="fixed-wing", ideal=ideal)
    g = pts["classification"] == 2
    xyz, src = pts["xyz"][g], pts["point_source_id"][g].astype(int)
    cell = np.floor(xyz[:, :2]).astype(np.int64)
    key = (cell[:, 0] << 32) + (cell[:, 1] & 0xFFFFFFFF)
    out = []
    strips = np.unique(src)
    for a, b in zip(strips[:-1], strips[1:], strict=True):
        ka, kb = key[src == a], key[src == b]
        common = np.intersect1d(ka, kb)
        if len(common):
            out.append(
                _cell_mean(kb, xyz[src == b, 2], common) - _cell_mean(ka, xyz[src == a, 2], common)
            )
    return np.concatenate(out) if out else np.zeros(0)


def _mad(v: np.ndarray) -> float:
    """Robust standard deviation (1.4826 x median absolute deviation)."""
    return float(1.4826 * np.median(np.abs(v - np.median(v))))


def _cell_mean(key: np.ndarray, z: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Mean of ``z`` per cell of the sorted ``cells`` (every cell holds some of ``key``)."""
    m = np.isin(key, cells)
    i = np.searchsorted(cells, key[m])
    return np.bincount(i, z[m], len(cells)) / np.bincount(i, minlength=len(cells))


def render_error_figure(out: Path | str) -> Path:
    """Write the three-panel figure; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from synthetic.preview import COLOURS, NAMES

    fig, ax = plt.subplots(1, 4, figsize=(20, 4.8), gridspec_kw={"width_ratios": [1, 1, 0.8, 1]})
    for a, ideal in zip(ax[:2], (True, False), strict=True):
        lat, dz, cls, per_m = _rail_section(ideal)
        for code in (2, 0, 10):
            m = cls == code
            a.scatter(lat[m], dz[m], s=4, c=COLOURS[code], lw=0, label=f"{NAMES[code]} ({m.sum()})")
        a.set(
            xlim=(-0.4, 0.4),
            ylim=(-0.35, 0.1),
            xlabel="lateral from rail centre (m)",
            ylabel="height above rail top (m)",
            title=f"rail cross section, {'ideal' if ideal else 'error model'}: "
            f"{per_m:.1f} rail pts/m",
        )
        a.axhspan(-0.172, 0, xmin=0.455, xmax=0.545, color="k", alpha=0.08)  # the 72 mm head
        a.legend(markerscale=3, fontsize=8, loc="lower right")
    names, ideal_m, err_m = [], [], []
    for survey, dens in (("fixed-wing", 20.0), ("helicopter", 40.0), ("uav", 100.0)):
        names.append(f"{survey}\n{dens:g} pts/m²")
        ideal_m.append(_rail_section(True, survey, dens)[3])
        err_m.append(_rail_section(False, survey, dens)[3])
    x = np.arange(len(names))
    ax[2].bar(x - 0.2, ideal_m, 0.4, label="ideal")
    ax[2].bar(x + 0.2, err_m, 0.4, label="error model")
    ax[2].set(
        xticks=x,
        xticklabels=names,
        ylabel="rail-labelled points per metre of rail",
        title="points per metre of rail",
    )
    ax[2].legend(fontsize=8)
    bins = np.linspace(-20, 20, 81)
    for ideal, colour in ((True, "#909090"), (False, "#5080c0")):
        diff = _strip_differences(ideal)
        ax[3].hist(
            diff * 100,
            bins=bins,
            color=colour,
            alpha=0.7,
            label=f"{'ideal' if ideal else 'error model'}: median "
            f"{np.median(diff) * 100:.1f} cm, robust σ {_mad(diff) * 100:.1f} cm",
        )
    for v in (-5, 5):
        ax[3].axvline(v, color="r", ls="--", lw=1)
    ax[3].legend(fontsize=8)
    ax[3].set(
        xlabel="strip B - strip A, mean per 1 m ground cell (cm)",
        ylabel="cells",
        title="overlapping strips (AHN limit: 5 cm systematic)",
    )
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


if __name__ == "__main__":
    print(render_error_figure(sys.argv[1] if len(sys.argv) > 1 else "als_error_model.png"))
