"""Make ``railseg/models/als_anchor.npz``, the synthetic truth ``railseg adapt`` mixes in.

    python -m bench.experiments.make_anchor --out railseg/models/als_anchor.npz \
        --size 30 --points 30000 \
        bench/data/gen/s7100 bench/data/gen/s7103r bench/data/gen/s7105r bench/data/gen/s7104i

From each folder, ``--per-folder`` truth tiles (the first ones, by name); from each tile one
crop of ``--size`` m around a seeded railway point that has a contact wire within 8 m where one
exists (the wires are the classes a teacher is least sure of), of at most ``--points`` points.
Never the files under ``shared/external``: the shipped anchor set is the generator's only.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from railseg.classes import CONTACT_WIRE, RAILWAY_INDICES
from railseg.net.anchor import crop_cloud, save_anchor
from railseg.net.sources import list_tiles, read_als_truth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--per-folder", type=int, default=4)
    ap.add_argument("--size", type=float, default=40.0)
    ap.add_argument("--points", type=int, default=20_000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    crops = []
    for f, folder in enumerate(a.folders):
        for t, path in enumerate(list_tiles(folder, truth=True)[: a.per_folder]):
            cloud = read_als_truth(path)
            rng = np.random.default_rng([a.seed, f, t])
            railway = np.flatnonzero(np.isin(cloud.labels, RAILWAY_INDICES))
            if not len(railway):
                continue
            wire = np.flatnonzero(cloud.labels == CONTACT_WIRE)
            pool = wire if len(wire) else railway
            centre = cloud.xyz[pool[rng.integers(len(pool))]].astype(np.float64)
            crop = crop_cloud(cloud, centre, a.size / 2, a.points, int(rng.integers(2**31)))
            crop.name = f"{folder.name}/{path.name}"
            crops.append(crop)
            print(f"{crop.name}: {len(crop):,} points")
    save_anchor(crops, a.out)
    print(f"{a.out}: {len(crops)} crops, {sum(len(c) for c in crops):,} points")


if __name__ == "__main__":
    main()
