"""Preview of a labelled tile: top view and a cross section through the track, by class."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

COLOURS = {  # LAS code -> colour
    0: "black",
    1: "#a0a0a0",
    2: "#c8b48c",
    3: "#9bd48f",
    4: "#5fb05a",
    5: "#2f7d32",
    6: "#d08060",
    7: "magenta",
    10: "#dc2828",
    13: "#8a2be2",
    14: "#fabe14",
    15: "#1eaa50",
    17: "#6080c0",
    9: "#4fa3d8",
    64: "#2878f0",
    65: "#8c564b",
    66: "#ff7f0e",
    67: "#7f7f7f",
    68: "#bcbd22",
    69: "#17becf",
    99: "#444444",
}
NAMES = {
    0: "ignore",
    1: "unclassified",
    2: "ground",
    3: "low veg",
    4: "med veg",
    5: "high veg",
    6: "building",
    7: "noise",
    10: "rail",
    13: "other wire",
    14: "contact wire",
    15: "mast",
    17: "bridge deck",
    9: "water",
    64: "catenary wire",
    65: "pole",
    66: "signal",
    67: "cabinet",
    68: "cable trough",
    69: "train",
    99: "own train",
}


def _section(xyz: np.ndarray, cls: np.ndarray, meta: dict | None):
    """Centre and direction of the track near the tile centre (from the json, else rails)."""
    if meta:
        c = np.asarray(meta["centre_local"][:2]) + np.asarray(meta["origin"][:2])
        h = meta["corridor"]["heading_rad"]
        return c, np.array([np.cos(h), np.sin(h)])
    r = xyz[cls == 10, :2] if (cls == 10).sum() > 10 else xyz[:, :2]
    c = r.mean(0)
    w, v = np.linalg.eigh(np.cov((r - c).T))
    return c, v[:, -1]


def render(tile: Path | str, out: Path | str | None = None, slab: float = 2.0) -> Path:
    """Write a PNG with the top view and a cross section of ``tile`` coloured by class."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from railseg.io.las import read_tile

    tile = Path(tile)
    t = read_tile(tile)
    xyz, cls = np.asarray(t.xyz, float), np.asarray(t.classification)
    js = tile.with_suffix(".json")
    meta = json.loads(js.read_text()) if js.exists() else None
    c, d = _section(xyz, cls, meta)
    n = np.array([-d[1], d[0]])
    rel = xyz[:, :2] - c
    along, lat = rel @ d, rel @ n
    fig, (a0, a1) = plt.subplots(1, 2, figsize=(16, 7), gridspec_kw={"width_ratios": [1, 1.3]})
    rng = np.random.default_rng(0)
    top = rng.random(len(xyz)) < min(1.0, 300_000 / max(len(xyz), 1))
    top |= ~np.isin(cls, [1, 2, 3, 4, 5, 6])
    sec = (np.abs(along) < slab / 2) & (np.abs(lat) < 25)
    o = xyz[:, :2].min(0)
    for code in sorted(np.unique(cls)):
        m = cls == code
        big = 2.0 if code in (10, 13, 14, 15, 64, 0) else 0.3
        a0.scatter(*(xyz[m & top, :2] - o).T, s=big, c=COLOURS.get(int(code), "k"), lw=0)
        a1.scatter(
            lat[m & sec],
            xyz[m & sec, 2],
            s=6,
            c=COLOURS.get(int(code), "k"),
            lw=0,
            label=f"{NAMES.get(int(code), code)} ({m.sum()})",
        )
    a0.plot(*(np.array([c - 25 * n, c + 25 * n]) - o).T, "k--", lw=0.8)
    a0.set(aspect="equal", title=f"{tile.name}: top view", xlabel="E - E0 (m)", ylabel="N - N0 (m)")
    a1.set(
        aspect="equal",
        title=f"cross section ({slab:.1f} m slab, dashed line)",
        xlabel="lateral (m)",
        ylabel="height (m)",
    )
    a1.legend(markerscale=3, fontsize=8, loc="upper right")
    fig.tight_layout()
    out = Path(out) if out else tile.with_suffix(".png")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
