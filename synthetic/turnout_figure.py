"""Figure: an ALS close-up of a turnout, coloured by class (``synthetic/figures/turnout.png``).

Draws tiles with one turnout until its crossing lies inside the tile, crops 40 m around the
crossing, writes the crop with a json whose section centre is the nose and renders it with
:func:`synthetic.preview.render` (top view and a cross section through the nose)::

    python -m synthetic.turnout_figure --seed 11 --density 60
"""

from __future__ import annotations

import argparse
import json
import tempfile
from pathlib import Path

import numpy as np

OUT = Path(__file__).resolve().parent / "figures" / "turnout.png"


def make(seed: int = 11, density: float = 60.0, out: Path = OUT, half: float = 20.0) -> dict:
    """Write the figure; return what it shows (tile, turnout record, rail points)."""
    from railseg.io.las import write_points
    from synthetic.preview import render
    from synthetic.tiles import make_tile

    only = {"turnouts": 1, "parked_trains": 0, "railway_bridge": False, "tunnel": False}
    for index in range(50):
        pts, scene, meta = make_tile(seed, index, density=density, scene_overrides=only)
        tos = [t for t in scene.truth["turnouts"] if t["dirn"] != 0]
        inside = [t for t in tos if all(30 < q < meta["size_m"] - 30 for q in t["frog_xy"])]
        if inside:
            break
    else:
        raise RuntimeError("no turnout inside the first 50 tiles")
    t = inside[0]
    origin = np.asarray(meta["origin"])
    ax = scene.axes[t["main"]]
    nose = ax.xyz[t["v"], :2] + (t["u_nose"] + 1.0) * t["dirn"] * ax.tangents()[t["v"]]
    keep = np.all(np.abs(pts["xyz"][:, :2] - origin[:2] - nose) < half, axis=1)
    heading = float(np.arctan2(*ax.tangents()[t["v"]][::-1]))
    with tempfile.TemporaryDirectory() as tmp:
        crop = Path(tmp) / f"turnout_seed{seed}_tile{index:03d}.las"
        write_points(crop, pts["xyz"][keep], classification=pts["classification"][keep])
        small = {
            "origin": meta["origin"],
            "centre_local": [*nose, 0.0],
            "corridor": {"heading_rad": heading},
        }
        crop.with_suffix(".json").write_text(json.dumps(small))
        out.parent.mkdir(parents=True, exist_ok=True)
        render(crop, out, slab=0.6)
    cls = pts["classification"][keep]
    n_rail, n_ignore = int((cls == 10).sum()), int((cls == 0).sum())
    return {
        "seed": seed,
        "tile": index,
        "turnout": t,
        "points": int(keep.sum()),
        "rail_points": n_rail,
        "ignore_points": n_ignore,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--density", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=OUT)
    a = ap.parse_args()
    info = make(a.seed, a.density, a.out)
    t = info["turnout"]
    print(
        f"{a.out}: seed {a.seed} tile {info['tile']}, R {t['radius_m']:.0f} m, "
        f"1:{t['ratio']:.1f}, {info['points']} points, {info['rail_points']} rail"
    )


if __name__ == "__main__":
    main()
