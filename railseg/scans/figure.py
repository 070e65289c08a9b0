"""Pictures of a trip's labelled scans: ``railseg segment-scans --figures DIR``.

One PNG per group of ``every`` consecutive scans (``scans_000000-000049.png``): small
multiples of up to :data:`PANELS` scans of the group, evenly chosen (its first and last
included), each a top view in its own sensor frame with x forward up the page and y left to
the left, :data:`BEHIND` m behind to :data:`AHEAD` m ahead and :data:`SIDE` m to each side.
Points are coloured by the predicted class (the colours of :mod:`railseg.classes`), "other"
evenly thinned to at most :data:`OTHER_MAX` per panel; every pole instance whose centre (the
mean xy of its points) is in view is circled with its id; the panel title counts the scan's
instances. The figures are drawn from the label files already written (no second network
pass), all at once (:func:`railseg.io.atomic_dir.atomic_folder`), and are the same bytes for
the same scans and labels.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from railseg import classes
from railseg.errors import InputError, Interrupted, OutputError, Stopped
from railseg.io.atomic_dir import atomic_folder
from railseg.scans.labels import read_bin

AHEAD, BEHIND, SIDE = 80.0, 10.0, 30.0  # m: the view of a panel, in the sensor frame
PANELS = 6  # scans drawn per figure at most
COLUMNS = 3  # panels per row
OTHER_MAX = 3000  # "other" points drawn per panel at most
POLE_RADIUS = 2.0  # m, the circle about a pole's centre
#: drawing order: "other" below, masts on top
ORDER = (classes.OTHER, classes.RAIL, classes.CATENARY_WIRE, classes.CONTACT_WIRE, classes.MAST)


@dataclass(frozen=True)
class Panel:
    """What one panel shows: the scan's name, the points drawn per class name, the ids of
    the scan's pole instances and the ids circled (centre in view)."""

    scan: str
    drawn: dict[str, int]
    poles: tuple[int, ...]
    marked: tuple[int, ...]


@dataclass(frozen=True)
class Figure:
    """One PNG: where it went, the first and last scan of its group and its panels."""

    path: Path
    first: str
    last: str
    panels: tuple[Panel, ...]


def figure_name(first: str, last: str) -> str:
    """``scans_000000-000049.png`` for a group from scan ``first`` to ``last``."""
    return f"scans_{first}-{last}.png"


def chosen(n: int, panels: int = PANELS) -> list[int]:
    """Up to ``panels`` indices of ``n`` scans, evenly spread, the first and last included."""
    if n <= panels:
        return list(range(n))
    return sorted({int(round(v)) for v in np.linspace(0, n - 1, panels)})


def in_view(xy: np.ndarray) -> np.ndarray:
    """Whether each xy (sensor frame) lies in a panel's view."""
    return (xy[:, 0] >= -BEHIND) & (xy[:, 0] <= AHEAD) & (np.abs(xy[:, 1]) <= SIDE)


def panel_points(
    points: np.ndarray, labels: np.ndarray
) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
    """The xy drawn per class index (in view; "other" thinned) and each pole instance's
    centre (mean xy of its points), by id, of one scan (N, 4) and its uint32 labels."""
    xy = points[:, :2].astype(np.float64)
    idx = classes.codes_to_indices(labels & 0xFFFF)
    view = in_view(xy)
    drawn: dict[int, np.ndarray] = {}
    for c in ORDER:
        sel = np.flatnonzero(view & (idx == c))
        if c == classes.OTHER and len(sel) > OTHER_MAX:
            sel = sel[np.linspace(0, len(sel) - 1, OTHER_MAX).astype(np.int64)]
        drawn[c] = xy[sel]
    inst = (labels >> 16).astype(np.int64)
    ids = np.unique(inst[inst > 0])
    centres = {int(i): xy[inst == i].mean(axis=0) for i in ids}
    return drawn, centres


def _load(trip: Path, labels: Path, stem: str) -> tuple[np.ndarray, np.ndarray]:
    pts = read_bin(trip / "velodyne" / f"{stem}.bin")
    path = labels / f"{stem}.label"
    try:
        lab = np.fromfile(path, dtype=np.uint32)
    except OSError as exc:
        raise InputError(path, f"cannot read the labels ({exc.strerror or exc})") from None
    if len(lab) != len(pts):
        raise InputError(path, f"{len(lab)} labels for the {len(pts)} points of its scan")
    return pts, lab


def _clusters(ids: list[int], centres: dict[int, np.ndarray]) -> list[tuple[list[int], np.ndarray]]:
    """The ``ids`` in groups of circles that touch (within 2 radii of the group's first),
    each with the first one's centre: one text per group, so that ids do not overlap."""
    groups: list[tuple[list[int], np.ndarray]] = []
    for i in ids:
        for members, at in groups:
            if np.hypot(*(centres[i] - at)) < 2 * POLE_RADIUS:
                members.append(i)
                break
        else:
            groups.append(([i], centres[i]))
    return groups


def draw_figure(
    path: Path, scans: list[tuple[str, np.ndarray, np.ndarray]], title: str
) -> list[Panel]:
    """Write the PNG ``path`` of ``scans`` ((name, points (N, 4), uint32 labels) each, one
    panel each) and return their :class:`Panel`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    cols = min(COLUMNS, len(scans))
    rows = math.ceil(len(scans) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.4 * cols, 3.3 * rows + 0.6), squeeze=False)
    colour = {c.index: np.array(c.colour) / 255.0 for c in classes.CLASSES}
    panels = []
    for ax, (name, pts, lab) in zip(axes.flat, scans, strict=False):
        drawn, centres = panel_points(pts, lab)
        for c in ORDER:
            xy = drawn[c]
            size = 0.6 if c == classes.OTHER else 4.0 if c == classes.MAST else 1.5
            ax.scatter(xy[:, 1], xy[:, 0], s=size, color=colour[c], linewidths=0, marker=".")
        marked = [i for i, v in centres.items() if in_view(v[None])[0]]
        for ids, (cx, _) in _clusters(marked, centres):
            for i in ids:
                ax.add_patch(Circle(centres[i][::-1], POLE_RADIUS, fill=False, ec="k", lw=0.6))
            right = min(centres[i][1] for i in ids) - POLE_RADIUS - 0.5  # y left: page right
            ax.text(right, cx, ",".join(map(str, ids)), fontsize=5, va="center", clip_on=True)
        ax.plot([0], [0], marker="^", color="k", ms=4)
        ax.set_xlim(SIDE, -SIDE)  # y left: to the left of the page
        ax.set_ylim(-BEHIND, AHEAD)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=6)
        out = f", {len(centres) - len(marked)} out of view" if len(marked) < len(centres) else ""
        ax.set_title(f"scan {name}: {len(centres)} poles{out}", fontsize=7)
        panels.append(
            Panel(
                name,
                {classes.NAMES[c]: len(drawn[c]) for c in ORDER},
                tuple(centres),
                tuple(marked),
            )
        )
    for ax in axes.flat[len(scans) :]:
        ax.set_visible(False)
    for ax in axes[:, 0]:
        ax.set_ylabel("x forward (m)", fontsize=7)
    for ax in axes[-1, :]:
        ax.set_xlabel("y left (m)", fontsize=7)
    keys = [
        Line2D([], [], ls="", marker="o", color=colour[c], label=classes.NAMES[c]) for c in ORDER
    ]
    keys.append(Line2D([], [], ls="", marker="o", mfc="none", color="k", label="pole (id)"))
    fig.legend(handles=keys, loc="lower center", ncol=len(keys), fontsize=6, frameon=False)
    fig.suptitle(title, fontsize=8)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, format="png", dpi=90, metadata={"Software": None})
    plt.close(fig)
    return panels


def scan_figures(
    trip: Path, labels: Path, out: Path, every: int = 50, panels: int = PANELS
) -> list[Figure]:
    """One PNG in ``out`` per ``every`` consecutive scans of ``trip``, from the label files in
    ``labels`` (module docstring); all are written at once, or none."""
    if every < 1:
        raise InputError(every, "the scans per figure must be at least 1")
    stems = sorted(p.stem for p in (trip / "velodyne").glob("*.bin"))
    groups = [stems[k : k + every] for k in range(0, len(stems), every)]
    figures: list[Figure] = []
    with atomic_folder(out) as tmp:
        for group in groups:
            pick = [group[k] for k in chosen(len(group), panels)]
            scans = [(s, *_load(trip, labels, s)) for s in pick]
            name = figure_name(group[0], group[-1])
            title = f"scans {group[0]}-{group[-1]}: {len(pick)} of {len(group)} drawn"
            drawn = draw_figure(tmp / name, scans, title)
            figures.append(Figure(out / name, group[0], group[-1], tuple(drawn)))
    return figures


def write_figures(trip: Path, labels: Path, out: Path, every: int, written: str) -> list[Figure]:
    """:func:`scan_figures` for a command that has already written its labels (``written``
    says so): an error or an interrupt says the labels are in place and the figures are not."""
    try:
        return scan_figures(trip, labels, out, every)
    except InputError as exc:
        raise InputError(exc.path, f"{exc.problem}; {written}; no figure written") from None
    except OutputError as exc:
        raise OutputError(f"{exc}; {written}; no figure written") from None
    except Interrupted as exc:
        said = "the figures too" if exc.after_commit else f"no figure written to {out}"
        raise Stopped(exc, f"{written}; {said}") from None
