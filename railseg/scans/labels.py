"""Segment every scan of a trip folder: ``OUT/NNNNNN.label`` for ``TRIP/velodyne/NNNNNN.bin``.

Labels are SemanticKITTI uint32: the LAS code in the low 16 bits (15 for a mast or pole,
1 for everything else the methods do not name) and the pole instance id in the high 16 bits.
The classical method is :func:`railseg.classical.poles.detect_poles`; the network labels
points and its mast points are grouped into instances by connected 0.5 m cells. With
``min_confidence`` > 0 (``railseg segment-scans --min-pole-confidence``), an instance whose
mean mast probability is below it is taken back (:func:`drop_unsure_poles`: lamp, lighting
and telegraph posts are the network's usual false masts, and it is less sure of them). With a
verifier (``segment-scans`` default, :mod:`railseg.scans.pole_verify`), each instance is judged
by its geometry and wires instead (and by its width: :mod:`railseg.scans.pole_width`), and
portal legs are joined
(:mod:`railseg.scans.pole_portals`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy import ndimage

from railseg import classes
from railseg.errors import InputError, Interrupted, Stopped
from railseg.io.atomic_dir import atomic_folder, check_outside
from railseg.scans.pole_portals import merge_portals
from railseg.scans.pole_verify import (
    MAST_FLOOR,
    Verifier,
    give_back,
    verify_poles,
    widen,
)
from railseg.scans.pole_width import WidthBounds

CELL = 0.5  # m, grid of the instance grouping of network mast points


def read_bin(path: Path) -> np.ndarray:
    """A ``velodyne/*.bin`` scan (float32 x, y, z, intensity), checked."""
    try:
        size = path.stat().st_size
        raw = np.fromfile(path, dtype=np.float32)
    except OSError as exc:
        raise InputError(path, f"cannot read the scan ({exc.strerror or exc})") from None
    if size % 16:
        raise InputError(path, f"size {size} bytes is not a multiple of 16 (x, y, z, i float32)")
    pts = raw.reshape(-1, 4)
    if not np.isfinite(pts[:, :3]).all():
        raise InputError(path, "scan has NaN or infinite coordinates")
    return pts


def group_instances(xyz: np.ndarray, mask: np.ndarray, cell: float = CELL) -> np.ndarray:
    """uint32 instance ids (1..K) of the ``mask`` points, by 8-connected occupied xy cells."""
    inst = np.zeros(len(xyz), np.uint32)
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return inst
    ij = np.floor(xyz[idx, :2] / cell).astype(np.int64)
    ij -= ij.min(0)
    if (ij.max(0) + 1).prod() > 50_000_000:  # far-flung points: bound the grid
        return inst
    occ = np.zeros(tuple(ij.max(0) + 1), bool)
    occ[ij[:, 0], ij[:, 1]] = True
    lab, _ = ndimage.label(occ, structure=np.ones((3, 3)))
    inst[idx] = lab[ij[:, 0], ij[:, 1]].astype(np.uint32)
    return inst


def drop_unsure_poles(
    idx: np.ndarray,
    probs: np.ndarray,
    inst: np.ndarray,
    least: float,
    counted: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and instance ids with every instance whose mean mast probability is below
    ``least`` given back: its points take their most probable other class, and id 0. The mean
    is over the points of ``counted`` (default: all; an instance with none counted is unsure)."""
    on = inst > 0
    if not on.any():
        return idx, inst
    n = int(inst.max()) + 1
    use = on if counted is None else on & counted
    cnt = np.bincount(inst[use], minlength=n)
    mean = np.bincount(inst[use], probs[use, classes.MAST], n) / np.maximum(cnt, 1)
    return give_back(idx, probs, inst, on & (mean[inst] < least))


def net_instances(
    xyz: np.ndarray,
    idx: np.ndarray,
    probs: np.ndarray,
    min_confidence: float = 0.0,
    verifier: Verifier | None = None,
    portals: bool = False,
    floor: float = MAST_FLOOR,
    widths: WidthBounds = WidthBounds(),
) -> tuple[np.ndarray, np.ndarray]:
    """Labels and pole instance ids from the network's ``idx`` and ``probs`` of one scan: its mast
    points grouped (with a verifier, those of a mast probability >= ``floor`` too:
    :func:`railseg.scans.pole_verify.widen`), then :func:`drop_unsure_poles`
    (``min_confidence`` > 0),
    the verifier (:func:`railseg.scans.pole_verify.verify_poles`) and the portal merge
    (:func:`railseg.scans.pole_portals.merge_portals`, with ``portals``). The confidence of
    ``min_confidence`` is the mean over the network's own mast points, so widening does not
    change it. With the verifier, instances too small to judge (fewer than
    ``pole_verify.MIN_POINTS`` points) are given back too: a few mast points are no pole (on
    development trips 7705-7709 this halved the instances a scan and raised the mast IoU from
    0.856 to 0.858)."""
    own = idx == classes.MAST
    if verifier is not None:
        idx = widen(idx, probs, floor)
    inst = group_instances(xyz, idx == classes.MAST)
    if min_confidence > 0:
        idx, inst = drop_unsure_poles(idx, probs, inst, min_confidence, counted=own)
    if verifier is not None:
        idx, inst = verify_poles(xyz, idx, probs, inst, verifier, widths)
    if portals:
        idx, inst = merge_portals(xyz, idx, inst)
    return idx, inst


def label_scan(
    points: np.ndarray,
    method: str,
    segmenter: object | None = None,
    min_confidence: float = 0.0,
    verifier: Verifier | None = None,
    portals: bool = False,
    widths: WidthBounds = WidthBounds(),
) -> np.ndarray:
    """uint32 SemanticKITTI labels of one scan (N, 4) (the options: :func:`net_instances`)."""
    if len(points) == 0:
        return np.zeros(0, np.uint32)
    if method == "net":
        idx, probs = segmenter.predict(points[:, :3], points[:, 3])
        xyz = points[:, :3]
        idx, inst = net_instances(xyz, idx, probs, min_confidence, verifier, portals, widths=widths)
    else:
        from railseg.classical.poles import detect_poles

        poles = detect_poles(points)
        idx, inst = poles.labels, poles.instance
    return encode(idx, inst)


def encode(idx: np.ndarray, inst: np.ndarray) -> np.ndarray:
    """uint32 SemanticKITTI labels of training indices and instance ids."""
    codes = classes.indices_to_codes(idx, np.ones(len(idx), np.uint8)).astype(np.uint32)
    return codes | (inst.astype(np.uint32) << 16)


def trip_inputs(trip: Path, *extra: Path | None) -> list[Path]:
    """What a command on a trip reads and no output may replace or lie inside: its scans, its
    truth labels, its files (``times.txt``, ``poses.txt``, ``gnss.csv``, the map, ...) and
    the ``extra`` paths given (a map or a model elsewhere; None is skipped)."""
    parts = [trip / "velodyne", trip / "labels"]
    try:
        parts += sorted(p for p in trip.iterdir() if p.is_file())
    except OSError:
        pass
    return parts + [p for p in extra if p is not None]


def segment_scans(
    trip: Path,
    out: Path,
    label: Callable[[np.ndarray], np.ndarray],
    reads_intensity: bool = False,
    notes: list[str] | None = None,
) -> tuple[int, int]:
    """Label every scan of ``trip`` into ``out`` with ``label`` (a scan (N, 4) to its uint32
    labels: :meth:`railseg.api.poles.PoleLabeller.label`); returns (scans, pole instances).

    All or nothing: the labels are written into a temporary folder and moved into ``out``
    when every scan is done (:func:`railseg.io.atomic_dir.atomic_folder`), so a bad scan or a
    signal leaves ``out`` as it was, and the error or the interrupt says so. ``out`` may not
    be, or lie inside, the trip's scans, labels or files (checked before a scan is read).
    With ``reads_intensity`` (the network), scans without a positive intensity are counted
    into one line of ``notes`` (the scan network reads intensity; README, "Scan intensity
    scale")."""
    check_outside(out, trip_inputs(trip), "label folder", root=trip)
    scans = sorted((trip / "velodyne").glob("*.bin"))
    if not scans:
        raise InputError(trip / "velodyne", "no scans (*.bin) in the trip folder")
    poles = dark = done = 0
    from rich.progress import track

    nothing = f"no label file written to {out}"
    try:
        with atomic_folder(out) as tmp:
            for scan in track(scans, description="scan segmentation", transient=True):
                pts = read_bin(scan)
                dark += int(reads_intensity and len(pts) > 0 and not (pts[:, 3] > 0).any())
                labels = label(pts)
                poles += len(np.unique(labels >> 16)) - (1 if (labels >> 16 == 0).any() else 0)
                labels.tofile(tmp / f"{scan.stem}.label")
                done += 1
    except InputError as exc:
        raise InputError(exc.path, f"{exc.problem}; {nothing}") from None
    except Interrupted as exc:
        if exc.after_commit:
            said = f"all {len(scans)} label files were written to {out} before it took effect"
        else:
            said = f"labelled {done} of {len(scans)} scans; {nothing}; run the command again"
        raise Stopped(exc, said) from None
    if dark and notes is not None:
        notes.append(
            f"{dark} of {len(scans)} scan(s) have no intensities; the scan network "
            "reads them and misses poles without (--method classical does not)"
        )
    return len(scans), poles
