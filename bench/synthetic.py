"""Time the synthetic generators: one 200 m ALS tile at 30 pts/m2 (target <= 5 s on 2 cores).

Prints the stages side by side (scene, ray casting, LAZ writes) and appends to
``bench/results_synthetic.txt``. The train-LiDAR scan timing comes from
``synthetic.lidar.bench_scan`` when that exists.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

# run as a script, this file would shadow the ``synthetic`` package: import from the repo root
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import numpy as np  # noqa: E402


def bench_als(size: float = 200.0, density: float = 30.0, seed: int = 0, index: int = 0) -> dict:
    """Seconds per stage for one tile, plus its point count."""
    import open3d  # noqa: F401  (import time is not part of a tile)

    from synthetic import tiles
    from synthetic.alignment import draw_corridor
    from synthetic.als import ALSParams, sample_als
    from synthetic.scene import SceneParams, build_scene

    ss = np.random.SeedSequence([seed, index]).spawn(3)
    r_cor, r_scene, r_als = (np.random.default_rng(s) for s in ss)
    t0 = time.perf_counter()
    cor = draw_corridor(r_cor, size * np.sqrt(2) + 120, centre=(size / 2, size / 2, 5.0))
    scene = build_scene(cor.axes, SceneParams.draw(r_scene), r_scene,
                        extent=(-15.0, -15.0, size + 15, size + 15))  # fmt: skip
    t1 = time.perf_counter()
    pts = sample_als(scene, ALSParams.draw(r_als, density=density), r_als, (0, 0, size, size))
    t2 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        t3 = time.perf_counter()
        tiles.write_tile(tmp, seed, index, size=size, density=density)
        t4 = time.perf_counter()
        n_files = len(list(Path(tmp).iterdir()))
    return {
        "scene_s": t1 - t0, "als_s": t2 - t1, "points": len(pts["xyz"]),
        "triangles": len(scene.meshes.triangles), "tile_total_s": t4 - t3, "files": n_files,
    }  # fmt: skip


def main() -> None:
    r = bench_als()
    lines = [
        f"ALS 200 m tile @30 pts/m2: scene {r['scene_s']:.2f} s + ray casting {r['als_s']:.2f} s"
        f" ({r['points'] / 1e6:.2f} M points, {r['triangles'] / 1e3:.0f} k triangles)",
        f"ALS full tile incl. 2 LAZ + json ({r['files']} files): {r['tile_total_s']:.2f} s"
        f" (target <= 5 s)",
    ]
    try:
        from synthetic.lidar import bench_scan
    except ImportError:
        lines.append("scan: not available")
    else:
        lines.append(f"scan: {bench_scan()}")
    text = "\n".join(lines)
    print(text)
    out = Path(__file__).with_name("results_synthetic.txt")
    with out.open("a") as f:
        f.write(time.strftime("%Y-%m-%d %H:%M ") + text.replace("\n", "\n  ") + "\n")


if __name__ == "__main__":
    main()
