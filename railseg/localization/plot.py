"""The replay figure: map, truth and estimate from above; error and particle spread over time."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railseg.localization.trajectory import track_errors


def plot_replay(
    path: Path, rmap: object, res: object, truth: tuple[np.ndarray, np.ndarray, str]
) -> Path:
    """Write ``path`` (PNG): top view (rails, map poles, truth, estimate) and, below, the
    along/cross-track error and the particle spread per scan."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(2, 1, figsize=(10, 10), gridspec_kw={"height_ratios": [2, 1]})
    for e in rmap.edges:
        ax.plot(e.xy[:, 0], e.xy[:, 1], color="0.6", lw=1)
    if len(rmap.poles):
        ax.plot(rmap.poles[:, 0], rmap.poles[:, 1], "k.", ms=3, label="map poles")
    ax.plot(truth[0][:, 0], truth[0][:, 1], "g-", lw=2, label=f"truth ({truth[2]})")
    ax.plot(res.xyz[:, 0], res.xyz[:, 1], "r--", lw=1, label="estimate")
    lo, hi = res.xyz[:, :2].min(0) - 50, res.xyz[:, :2].max(0) + 50
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=8)
    ax.set_xlabel("x local (m)")
    ax.set_ylabel("y local (m)")
    t = res.times - res.times[0]
    along, cross, _ = track_errors(res.xyz[:, :2], truth[0][:, :2], truth[1])
    bx.plot(t, along, label="along-track error")
    bx.plot(t, cross, label="cross-track error")
    bx.plot(t, res.spread, label="particle spread (std)", color="0.4")
    deg = np.asarray(res.degenerate, bool)
    if deg.any():
        bx.fill_between(
            t,
            0,
            1,
            where=deg,
            transform=bx.get_xaxis_transform(),
            color="orange",
            alpha=0.15,
            label="degenerate odometry",
        )
    bx.set_xlabel("time (s)")
    bx.set_ylabel("m")
    bx.legend(loc="best", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path
