"""Figures of the train-LiDAR presets next to their datasheet figures.

``python -m synthetic.sensor_figures [OUTDIR] [--scans N] [--seed S]`` casts N scans of every
preset along one synthetic trip (same scene and speed profile for all) and writes
``sensor_<name>.png`` (default folder: synthetic/figures): points per scan against the
datasheet's points per revolution, mast points (code 15) by range, rail points per metre of
track by range, and a cross section of the own track 8-20 m ahead, coloured by class. It prints
the figures as a Markdown table too.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from synthetic.lidar_scene import LidarScene
from synthetic.sensors import EGO_CODE, PRESETS

_COLOURS = {
    2: "#8c6d46",
    10: "#dc2828",
    14: "#fabe14",
    64: "#2878f0",
    15: "#1eaa50",
    EGO_CODE: "#b040c0",
    0: "#000000",
}
BINS = np.arange(0.0, 210.0, 10.0)


def measure(name: str, world, scans: int, seed: int = 0) -> dict:
    """Cast ``scans`` scans of preset ``name`` along ``world``'s trajectory (motion distortion,
    deskewed to the sweep end so that ranges are true) and collect the figures."""
    from synthetic.sensor_config import lidar_config

    cfg, _ = lidar_config(np.random.default_rng(seed), name, deskewed=True)
    lidar = LidarScene.from_scene(world.scene, cfg)
    period = 1.0 / cfg.rate_hz
    out = {"points": [], "ego": [], "mast_r": [], "rail_x": [], "section": []}
    for k in range(scans):
        t_end = (k + 1) * period
        poses = world.traj.poses(t_end - period + lidar.col_frac * period)
        pts, lab = lidar.scan(poses, np.random.default_rng([seed, k]), ref=poses[-1])
        code = lab & 0xFFFF
        rng_ = np.linalg.norm(pts[:, :3], axis=1)
        out["points"].append(len(pts))
        out["ego"].append(int((code == EGO_CODE).sum()))
        out["mast_r"].append(rng_[code == 15])
        rail = (code == 10) & (np.abs(pts[:, 1]) < 6) & (pts[:, 0] > 0)
        out["rail_x"].append(pts[rail, 0])
        low = pts[:, 2] < -cfg.height_m + 0.6  # track bed to just above the rail head
        near = (pts[:, 0] > 8) & (pts[:, 0] < 20) & (np.abs(pts[:, 1]) < 1.6) & low
        out["section"].append(np.c_[pts[near, 1:3], code[near]])
    p = PRESETS[name]
    return {
        "name": name,
        "cfg": cfg,
        "datasheet": p.datasheet,
        "rev_points": len(cfg.elevations_deg or ()) * cfg.columns,
        "sheet_rate": p.points_per_s,
        "points": float(np.mean(out["points"])),
        "ego": float(np.mean(out["ego"])),
        "scans": scans,
        "mast_r": np.concatenate(out["mast_r"]),
        "rail_x": np.concatenate(out["rail_x"]),
        "section": np.concatenate(out["section"]),
    }


def plot(m: dict, path: Path) -> Path:
    """Write the figure of one preset."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 4, figsize=(17, 3.8))
    cfg = m["cfg"]
    rate = cfg.rate_hz / 1e6
    bars = {
        "datasheet\n(top mode)": m["sheet_rate"] / 1e6,
        "cast rays\n(this mode)": m["rev_points"] * rate,
        "returns": m["points"] * rate,
        "own train": m["ego"] * rate,
    }
    ax[0].bar(
        list(bars), list(bars.values()), color=["#777", "#aaa", "#2878f0", _COLOURS[EGO_CODE]]
    )
    ax[0].set_ylabel("M points per second")
    ax[0].set_title(f"{m['name']}: {cfg.channels} x {cfg.columns} @ {cfg.rate_hz:g} Hz")
    n = max(m["scans"], 1)
    ax[1].hist(m["mast_r"], BINS, weights=np.full(len(m["mast_r"]), 1 / n), color="#1eaa50")
    ax[1].set_xlabel("range (m)")
    ax[1].set_ylabel("mast points per scan")
    ax[1].set_title("mast points (code 15) by range")
    h, _ = np.histogram(m["rail_x"], BINS)
    ax[2].step(BINS[:-1], h / n / np.diff(BINS), where="post", color="#dc2828")
    ax[2].set_yscale("log")
    ax[2].set_xlabel("distance ahead (m)")
    ax[2].set_ylabel("rail points per metre per scan")
    ax[2].set_title("rail points (all rails within 6 m)")
    s = m["section"]
    for c, col in _COLOURS.items():
        k = s[:, 2] == c
        ax[3].scatter(s[k, 0], s[k, 1], s=2, c=col, label=str(c) if k.any() else None)
    other = ~np.isin(s[:, 2], list(_COLOURS))
    ax[3].scatter(s[other, 0], s[other, 1], s=2, c="#aaaaaa")
    ax[3].set_xlabel("lateral (m)")
    ax[3].set_ylabel("height, sensor frame (m)")
    ax[3].set_title("own track 8-20 m ahead")
    ax[3].legend(markerscale=4, fontsize=7, loc="upper right", ncol=3)
    fig.suptitle(
        f"{m['datasheet']}: {m['sheet_rate'] / 1e6:.2f} M points/s on the datasheet", fontsize=10
    )
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> None:
    """Write the figures and print the table."""
    import argparse

    from synthetic.trip import prepare_world

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", nargs="?", default=str(Path(__file__).parent / "figures"))
    ap.add_argument("--scans", type=int, default=10)
    ap.add_argument("--seed", type=int, default=3)
    args = ap.parse_args(argv)
    world = prepare_world(args.seed, 10.0, "many")
    print(
        "| sensor | datasheet points/s (top mode) | mode | rays per scan | returns per "
        "scan (own train) | mast points per scan | rail points per m at 10-20 / 50-60 m |"
    )
    print("|---|---|---|---|---|---|---|")
    for name in PRESETS:
        m = measure(name, world, args.scans, args.seed)
        plot(m, Path(args.outdir) / f"sensor_{name}.png")
        h, _ = np.histogram(m["rail_x"], BINS)
        per_m, c = h / m["scans"] / 10.0, m["cfg"]
        mode = f"{c.channels} x {c.columns} @ {c.rate_hz:g} Hz"
        print(
            f"| {name} | {m['sheet_rate'] / 1e6:.2f} M | {mode} | {m['rev_points']:,}"
            f" | {m['points']:,.0f} ({m['ego']:,.0f}) | {len(m['mast_r']) / m['scans']:.0f} "
            f"| {per_m[1]:.1f} / {per_m[5]:.1f} |"
        )


if __name__ == "__main__":
    main(sys.argv[1:])
